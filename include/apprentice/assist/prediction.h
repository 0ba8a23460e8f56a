// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section IV: the window HMM over the previous, current and next
/// primitive, the online estimate of the current state (Viterbi over the last
/// 90 samples, section VII.B), the duration alignment against the window's
/// generalized output, the velocity factor and the prediction of eq. 2 by GMR
/// (section III-C) with its covariance. docs/assist.md, "Prediction".

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apprentice/assist/primitive_model.h"
#include "apprentice/core/time_series.h"
#include "apprentice/generate/gmr.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/online_viterbi.h"

namespace apprentice::assist {

/// Which states of the neighbours the window HMM keeps. Seed 004 section
/// VII.B uses a 30-state window over 15-state primitives, which is not
/// 3 x 15; docs/assist.md measures the three readings.
enum class WindowPolicy {
  /// The last floor(N/2) states of the previous primitive, all of the
  /// current, the first ceil(N/2) of the next: 7 + 15 + 8 = 30 with 15-state
  /// primitives. The default.
  kHalves,
  /// All states of all three (45).
  kFull,
  /// The current and the next primitive (15 + 15); the previous is ignored.
  kCurrentAndNext,
};

struct WindowOptions {
  WindowPolicy policy = WindowPolicy::kHalves;
};

/// The window HMM lambda_W of section IV on one time axis (frames, 0 at the
/// first frame of the window's generalized output).
struct WindowModel {
  /// The kept states of each part in order, left-to-right chains joined last
  /// state -> first state (docs/assist.md: the joining probability).
  models::Hmm<models::GaussianDiagEmission> hmm;
  /// One component per window state, (t, x) with t on the window axis: each
  /// part's components shifted by the frames of the parts before it.
  generate::GaussianMixture joint;
  /// The parts' generalized outputs (their kept frames) one after another:
  /// row t is the output at window time t.
  FrameMatrix generalized;
  /// Viterbi path of `generalized` under `hmm` (one state per row).
  std::vector<int32_t> generalized_states;
  /// Per window state: 0 previous, 1 current, 2 next.
  std::vector<int32_t> state_part;
  /// Per part (previous, current, next): the first window state and the
  /// number of states kept (0 for a missing or dropped part).
  std::array<int32_t, 3> part_first_state{};
  std::array<int32_t, 3> part_states{};
  /// Per part: the first window frame and the number of frames kept.
  std::array<int64_t, 3> part_first_frame{};
  std::array<int64_t, 3> part_frames{};
};

/// Builds lambda_W from the current primitive and its neighbours (either may
/// be null: the first primitive of a stream, or no successor known).
/// @throws InvalidArgument for a primitive whose parts disagree (joint
///   components other than one per state, joint dimension other than D + 1,
///   generalized output empty or of other than D columns, non-finite values)
///   or neighbours of another frame dimension than the current.
WindowModel BuildWindowModel(const PrimitiveModel* previous, const PrimitiveModel& current,
                             const PrimitiveModel* next, const WindowOptions& options = {});

/// How the observed and the generalized twist are formed.
enum class TwistSource {
  /// The twist dimensions are positions: the twist is their backward
  /// difference over `velocity_frames` frames.
  kDifferenced,
  /// The twist dimensions are velocities (e.g. seed 004's angular velocity):
  /// the twist is their mean over the last `velocity_frames` frames.
  kDirect,
};

/// Where the prediction stands (docs/assist.md, "Prediction": the anchor).
enum class PredictionAnchor {
  /// Seed 004's eq. 2 as written: the GMR mean of the window's generalized
  /// output at t_o(t_c + L), wherever the observed frame is. The value of
  /// model files written before the option.
  kModel,
  /// The observed frame x_t plus the displacement of the generalized output
  /// over the horizon, mu(t_o(t_c + L)) - mu(t_o(t_c)) (both GMR means, eq. 2's
  /// time alignment): the model says where the motion goes, the frame where it
  /// is. Equals kModel when x_t = mu(t_o(t_c)). The default.
  kObserved,
  /// Per dimension k, kModel + (1 - w_k) (x_t - mu_k(t_c)) with w_k =
  /// exp(-(x_tk - mu_k(t_c))^2 / (2 Sigma_kk(t_c))): the model's own output
  /// while the frame lies within its spread at t_c, the anchored one as it
  /// leaves it (no parameter).
  kBlend,
};

/// The anchors' names in the model file and on the command line.
inline constexpr std::pair<std::string_view, PredictionAnchor> kPredictionAnchorNames[] = {
    {"model", PredictionAnchor::kModel},
    {"observed", PredictionAnchor::kObserved},
    {"blend", PredictionAnchor::kBlend}};

/// The name of `anchor` in kPredictionAnchorNames ("" for a value outside it).
std::string_view PredictionAnchorName(PredictionAnchor anchor);

/// Options of the predictor (docs/assist.md lists the defaults).
struct PredictOptions {
  /// Frames of the windowed Viterbi (section VII.B: 90 samples).
  int64_t window = 90;
  /// The horizon L in frames (section VII.B: 0.3 s at 20 Hz = 6).
  double horizon = 6.0;
  /// Frame dimensions forming the twist of the velocity factor, by
  /// `twist_source`; empty: all, unless `direct_twist_dimensions` is set.
  std::vector<Eigen::Index> twist_dimensions;
  TwistSource twist_source = TwistSource::kDifferenced;
  /// Frame dimensions that are velocities already, joined to the twist as
  /// their mean (kDirect) times `direct_twist_scale`: seed 004's twist is the
  /// linear velocity (positions differenced) and the angular velocity (given).
  std::vector<Eigen::Index> direct_twist_dimensions;
  /// Brings the direct dimensions to the differenced ones' units per frame
  /// (1 / rate_hz for a velocity per second); finite, > 0.
  double direct_twist_scale = 1.0;
  /// Frames the twist is differenced or averaged over (>= 1).
  int64_t velocity_frames = 3;
  /// v_f is clamped to [min, max] (0 < min <= 1 <= max).
  double min_velocity_factor = 0.25;
  double max_velocity_factor = 4.0;
  /// Below this observed or generalized twist norm (frame units per frame)
  /// v_f keeps its previous value (1 at the start): a pause says nothing about
  /// the pace.
  double min_twist = 1e-9;
  /// Where the prediction is anchored: eq. 2's model output or the observed
  /// frame plus the model's displacement (docs/results.md sections 4e, 6b).
  PredictionAnchor anchor = PredictionAnchor::kObserved;
};

/// One prediction (eq. 2).
struct Prediction {
  /// s_c: the last state of the window's Viterbi path.
  int32_t state = 0;
  /// t_c = t_sc + n_sc / v_f on the window axis (frames).
  double t_c = 0;
  /// t_o(t_c + L) = (L + n_sc) / v_f + t_sc, clamped to the window's frames.
  double t_o = 0;
  /// v_f = |xdot_l| / |xdot_c|, clamped.
  double velocity_factor = 1;
  /// o^(t_c + L): the GMR mean at t_o (D values), anchored as
  /// PredictOptions::anchor says, and the GMR's D x D covariance at t_o (the
  /// spread of the learned outputs there, whatever the anchor).
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
  /// d mean / d sample at t_o: the GMR slope d mean / dt divided by v_f
  /// (the window axis advances 1 / v_f per observed frame).
  Eigen::VectorXd rate;
  /// The part s_c is in: 0 previous, 1 current, 2 next.
  int32_t primitive = 1;
  /// x_t - mu(t_o(t_c)): how far the observed frame is from the generalized
  /// output at the current time index (D values, whatever the anchor).
  Eigen::VectorXd offset;
};

/// The anchored mean of PredictOptions::anchor from the model's mean at the
/// horizon, its mean and covariance at the current time index and the
/// observed frame (closed forms; docs/assist.md, "Prediction").
Eigen::VectorXd AnchoredMean(PredictionAnchor anchor, const Eigen::VectorXd& model_mean,
                             const Eigen::VectorXd& now_mean, const Eigen::MatrixXd& now_covariance,
                             const Eigen::VectorXd& frame);

/// Online state estimation and prediction over one window model.
class MotionPredictor {
 public:
  /// Keeps a reference: `model` must outlive the predictor.
  /// @throws InvalidArgument for window < 1, a horizon negative or not
  ///   finite, velocity_frames < 1, factors outside 0 < min <= 1 <= max,
  ///   min_twist negative, or a twist dimension outside [0, D).
  MotionPredictor(const WindowModel& model, const PredictOptions& options = {});

  /// Adds one frame of D values and predicts L frames ahead.
  /// @throws InvalidArgument for a frame of another size or not finite, or
  ///   one no path of the window reaches (the predictor is then unchanged).
  Prediction Push(const Eigen::Ref<const Eigen::VectorXd>& frame);
  /// Push without the prediction: the state estimate and v_f advance exactly
  /// as Push advances them (the GMR is not evaluated), for a caller that
  /// replays frames whose predictions it does not need.
  /// @throws InvalidArgument as Push.
  void Observe(const Eigen::Ref<const Eigen::VectorXd>& frame);

  int64_t frames() const { return viterbi_.frames(); }
  void Reset();

 private:
  // What one frame leaves for eq. 2: s_c, t_sc and n_sc.
  struct Step {
    int32_t state = 0;
    double t_sc = 0, n_sc = 0;
  };
  // The frame's state estimate, the recent frames and v_f (Push and Observe).
  Step Advance(const Eigen::Ref<const Eigen::VectorXd>& frame);
  Eigen::VectorXd Twist(const FrameMatrix& rows, double end) const;
  Eigen::VectorXd GeneralizedAt(double t) const;

  const WindowModel* model_;
  PredictOptions options_;
  generate::GaussianMixtureRegression gmr_;
  models::WindowedViterbi viterbi_;
  std::vector<int64_t> state_start_;  // t_sc per window state.
  FrameMatrix recent_;                // The last velocity_frames + 1 frames, oldest first.
  int64_t recent_count_ = 0;
  models::LogLikelihoodMatrix loglik_;
  double velocity_factor_ = 1.0;
};

/// Push of every row of `frames` through a fresh MotionPredictor.
std::vector<Prediction> PredictSequence(const WindowModel& model, ConstFramesView frames,
                                        const PredictOptions& options = {});

}  // namespace apprentice::assist
