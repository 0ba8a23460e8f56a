// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Reproduction from an imitation model (seed 002 sections 3.4, 3.5 and 5;
/// docs/imitation.md sections 8-10):
///
/// - Reproduce: a demonstration observed through a subset of the modalities
///   is decoded by Viterbi on the gesture's marginal HMM (imitation.h
///   MarginalHmm); keypoints sit at (t1 + t2)/2 of each stay
///   (generate::ExtractKeypoints, the ends anchored) and carry the states'
///   means of EVERY modality (the shared states hold the unobserved
///   modality's means: cross-modal retrieval, section 5); each modality's
///   keypoints are back-projected through its PCA (Fig. 6) and the shift is
///   undone, then a cubic spline in time-normalised coordinates gives the
///   trajectory at that modality's own times.
/// - Generate: the gesture's generalised trajectory without an observation,
///   by GMR over time on its HMM (seed 004 section III-C) with the time
///   statistics stored in the model, with the covariance envelope
///   back-projected through the linear PCA map (V^T S V).
/// - ReproduceArm: a hand path (3 channels, metres) and four joint angles
///   (degrees or radians) reproduced together by kinematics::SolveWeighted,
///   frame by frame, minimising w_x |FK(theta) - x'|^2 + w_theta |theta -
///   theta'|^2 with the eq. 6 weights of the two modalities (section 3.5:
///   "extend the inverse kinematics solution to encapsulate constraints on
///   the joint angles").
///
/// @code
///   const Subset hand = SubsetOf(model, std::vector<std::string>{"hand"});
///   Recognition r = Recognize(model, Prepare(model, demo, hand), hand);
///   Reproduction p = Reproduce(model, demo, r.best, hand);
///   // p.modalities[m].values: modality m at p.modalities[m].times (s)
///   Generation g = Generate(model, r.best, 200);
///   // g.modalities[m].mean / .stddev: 200 x channels
/// @endcode

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/dataset.h"
#include "apprentice/core/time_series.h"
#include "apprentice/generate/gmr.h"
#include "apprentice/generate/retrieval.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/kinematics/arm.h"
#include "apprentice/kinematics/ik.h"

namespace apprentice::imitation {

// --- reproduction from an observation ------------------------------------------------

/// Options of Reproduce.
struct ReproduceOptions {
  /// The interpolation through the keypoints: method (cubic by default, seed
  /// 002 section 3.4), spline boundary and ends (anchored: the trajectory
  /// covers the whole duration). num_frames: the frames of a modality whose
  /// stream the demonstration lacks; 0 = the model's frames.
  generate::RetrievalOptions retrieval;
};

/// One modality's reproduced trajectory.
struct ReproducedModality {
  /// Whether this modality was observed (in the subset decoded).
  bool observed = false;
  /// Seconds of each frame. The modality's own stream's times when the
  /// demonstration holds it (its rate and duration, observed or not), else
  /// num_frames (or the model's frames) uniform times over the first
  /// observed modality's stream.
  std::vector<double> times;
  /// frames x channels, in the channels' unit.
  FrameMatrix values;
  /// What was added back to undo the shift (1 x channels; 0 without
  /// shift_start): the demonstration's first frame for an observed modality,
  /// the gesture's training mean start (GestureModel::start) for one that
  /// was not observed (its first frame, even when present, is what is
  /// being predicted).
  Eigen::RowVectorXd offset;
  /// K x channels: the keypoints back-projected (offset included).
  FrameMatrix keypoints;
};

/// A reproduction of one demonstration by one gesture model.
struct Reproduction {
  size_t gesture = 0;
  Subset observed = 0;
  /// The Viterbi path of the observed subset (model.frames states).
  std::vector<int32_t> path;
  /// The keypoints in the HMM's score space: frames and normalised times on
  /// the model's frames, states, and values (K x every modality's
  /// components, as GestureModel::hmm).
  generate::Keypoints keypoints;
  /// The time axis: the first observed modality's stream's first time and
  /// duration (s); normalised time u is start + u * duration seconds.
  double start_seconds = 0, duration_seconds = 0;
  /// The keypoints' times in seconds on that axis.
  std::vector<double> keypoint_seconds;
  /// One per modality of the model, in its order.
  std::vector<ReproducedModality> modalities;
};

/// Reproduce `demo` by gesture g from the modalities of `observed` (the
/// others need not be in the demonstration).
/// @throws InvalidArgument for a gesture index out of range, an empty or
///   unknown subset, from Prepare (naming the demonstration), invalid
///   retrieval options, and when the observation has no state path of
///   non-zero probability under the gesture.
Reproduction Reproduce(const ImitationModel& model, const Demonstration& demo, size_t g,
                       Subset observed, const ReproduceOptions& options = {});

/// Modality m of a reproduction at other times (seconds on the axis of
/// Reproduction::start_seconds): the same spline through its keypoints.
/// @throws InvalidArgument for m out of range or non-finite times.
FrameMatrix EvaluateModality(const Reproduction& reproduction, size_t m,
                             std::span<const double> seconds, const ReproduceOptions& options = {});

/// Eq. 6 per modality of the model along a reproduction's state path: w_m
/// is the mean over the modality's PCA dimensions of f(mean over the path
/// of the state's standard deviation), with the modality's sigma_min and
/// sigma_max (as ComputeCost's w).
std::vector<double> ModalityWeights(const ImitationModel& model, const Reproduction& reproduction);

/// The reproduced trajectories as a demonstration: one stream per modality
/// (named and with the channels of the model's modality, at the modality's
/// times), id and metadata of `like`, so that ComputeCost and the CSV
/// writers take it as any recording.
Demonstration AsDemonstration(const ImitationModel& model, const Reproduction& reproduction,
                              const Demonstration& like);

// --- the generalised trajectory ---------------------------------------------------------

/// One modality's generated trajectory.
struct GeneratedModality {
  FrameMatrix mean;    ///< frames x channels, in the channels' unit.
  FrameMatrix stddev;  ///< frames x channels: sqrt of the envelope's diagonal.
  /// Per frame, channels x channels: V^T S V with S the GMR covariance of the
  /// modality's PCA scores and V its components (K x channels). The PCA's
  /// discarded directions carry no variance here.
  std::vector<Eigen::MatrixXd> covariances;
};

/// A gesture's generalised trajectory.
struct Generation {
  size_t gesture = 0;
  /// Normalised times j/(frames - 1) in [0, 1] (0 for one frame).
  std::vector<double> times;
  /// The GMR in the HMM's score space (every modality's components).
  generate::GmrTrajectory scores;
  /// One per modality of the model, in its order; the mean adds the
  /// gesture's training mean start when the model shifts.
  std::vector<GeneratedModality> modalities;
};

/// GMR over time on gesture g's HMM with its time statistics
/// (GestureModel::time_means, time_variances): mean(t) = sum_i h_i(t) mu_i
/// and its covariance (generate::RegressOverTime), then per modality the
/// PCA back-projection. @throws InvalidArgument for g out of range or
/// frames < 1.
Generation Generate(const ImitationModel& model, size_t g, Eigen::Index frames);

// --- reproduction by the arm -------------------------------------------------------------

/// Which modalities are the arm's, and their units.
struct ArmModalities {
  size_t hand = 0;             ///< A modality of 3 channels: x, y, z in the shoulder frame.
  size_t joints = 0;           ///< A modality of 4 channels in kinematics::JointVector order.
  double hand_to_m = 1.0;      ///< Multiplies the hand's values into metres.
  double joints_to_rad = 1.0;  ///< Multiplies the joints' values into radians.
};

/// The arm modalities of a model from its modalities' channel counts (the
/// only 3-channel and the only 4-channel one) and the units of `streams`'
/// channels (hand: m, cm or mm; joints: deg or rad).
/// @throws InvalidArgument naming what is missing or ambiguous, or an
///   unknown unit.
ArmModalities FindArmModalities(const ImitationModel& model,
                                std::span<const StreamDefinition> streams);

/// Options of ReproduceArm.
struct ArmReproductionOptions {
  kinematics::ArmParameters arm;
  kinematics::IkOptions ik;
};

/// The arm's reproduction of one demonstration.
struct ArmReproduction {
  /// w_x and w_theta of eq. 6 (ModalityWeights), before the unit scaling.
  double w_hand = 0, w_joints = 0;
  /// What SolveWeighted minimises: w_x / sigma_max,x^2 (per m^2) and
  /// w_theta / sigma_max,theta^2 (per rad^2), each modality's sigma_max in
  /// SI units, so the two squared errors are compared in units of their
  /// modality's spread, as f() does in eq. 2.
  kinematics::IkWeights weights;
  /// The solved joints (frames x 4, the dataset's unit) and their forward
  /// kinematics (frames x 3, the dataset's unit), at `times` (the joints
  /// modality's reproduced times).
  std::vector<double> times;
  FrameMatrix joints, hand;
  int not_converged = 0;           ///< Frames whose solve did not converge.
  double max_hand_residual_m = 0;  ///< Largest |FK(theta) - x'| over the frames.
  /// The cost of the result under the gesture (hand and joints observed).
  Cost cost;
};

/// Per frame of the joints modality's reproduced times, SolveWeighted with
/// the hand modality's reproduction (EvaluateModality at those times) and
/// the joints modality's as targets, warm-started from the previous frame
/// (the first from its joint target, clamped into the limits).
/// @throws InvalidArgument for invalid arm or IK options, modalities of the
///   wrong size, or equal modalities.
ArmReproduction ReproduceArm(const ImitationModel& model, const Reproduction& reproduction,
                             const Demonstration& like, const ArmModalities& modalities,
                             const ArmReproductionOptions& options = {});

}  // namespace apprentice::imitation
