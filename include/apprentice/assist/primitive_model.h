// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section III-B: one behaviour primitive (a segment, or a node of
/// the primitive tree) encoded as a left-to-right HMM with time statistics,
/// and the generalized output that section IV aligns the incoming motion
/// against. The shared currency of the online learner: segmentation produces
/// the frames, the primitive tree (primitive_tree.h) encodes and clusters
/// them, the window HMM (prediction.h) concatenates three of them.
///
/// One Gaussian per state, as the seed (section VII.B: 15 states, 1 Gaussian
/// each); the covariances are diagonal: a segment of 12-D frames gives a
/// state only a handful of frames, far too few for the 78 parameters of a
/// full 12 x 12 covariance (docs/assist.md).

#include <cstdint>
#include <span>
#include <vector>

#include "apprentice/core/time_series.h"
#include "apprentice/generate/gmr.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"

namespace apprentice::assist {

/// A primitive: its HMM, the per-state joint (time, frame) Gaussians of
/// section III-B on the frame time axis (dimension 0 the frame index t from
/// the segment's start, dimensions 1..D the frame), and the generalized
/// output of section III-C.
struct PrimitiveModel {
  /// Left-to-right, one diagonal Gaussian per state.
  models::Hmm<models::GaussianDiagEmission> hmm;
  /// N components over (t, x): generate::JointTimeMixture with
  /// TimeAxis::kFrames, so GaussianMixtureRegression(joint, {0}, {1..D})
  /// gives seed 004's expectation with the time-output covariance.
  generate::GaussianMixture joint;
  /// The mean length of the training sequences in frames (>= 1).
  double duration = 1.0;
  /// The generalized output: the GMR mean at t = 0, 1, ..., round(duration) - 1
  /// (rows), D columns.
  FrameMatrix generalized;
};

/// Options of EncodePrimitive (seed 004 section VII.B: 15 states, one
/// Gaussian per state).
struct EncodeOptions {
  /// States of the left-to-right chain, in [1, 1000]. A sequence shorter than this
  /// gives the model as many states as its shortest sequence has frames
  /// (every state of the uniform start needs a frame; docs/assist.md).
  int states = 15;
  int iterations = 50;      ///< Baum-Welch updates at most, >= 1.
  double tolerance = 1e-4;  ///< Relative log-likelihood gain that stops training, >= 0.
  /// The variance floor is relative_variance_floor times the mean per-channel
  /// variance of all frames (a scale-free floor: KL rates do not depend on
  /// units), and never below absolute_variance_floor (constant data).
  double relative_variance_floor = 1e-2;
  double absolute_variance_floor = 1e-6;
  /// The floor of the time variances of the joint (t, x) mixture, in frames
  /// squared (gmr.h: about 0.25 on the frame axis).
  double time_variance_floor = 0.25;
  uint64_t seed = 0;  ///< The start model's seed (train::StartOptions).
  /// Per-channel units (D values > 0), or empty. When set, the HMM is trained
  /// on the frames divided by them and mapped back, so the variance floor
  /// above is relative to every channel's own unit rather than dominated by
  /// the channel of the largest numbers (forces in N against positions in m).
  /// The online learner sets its LearnerOptions::scale here.
  Eigen::VectorXd channel_scale;
};

/// Seed 004 section III-B/C: a left-to-right diagonal-Gaussian HMM trained by
/// Baum-Welch on `sequences` (train::FitWithRestarts, uniform segmentation
/// start), its joint (t, x) mixture on the frame axis, the mean length as
/// duration and the GMR mean over t = 0 .. round(duration) - 1.
/// Deterministic for a seed.
/// @throws InvalidArgument naming the member ("sequences[k]: ...",
///   "options.states: ...") for no sequence, an empty sequence, sequences of
///   different dimensions, a non-finite value, or options out of range.
PrimitiveModel EncodePrimitive(std::span<const ConstFramesView> sequences,
                               const EncodeOptions& options = {});

/// Options of SymmetricKl.
struct KlOptions {
  int samples = 8;  ///< Sequences drawn from each model, >= 1.
  /// Frames per drawn sequence; 0 = round(duration) of the model drawn from.
  int64_t length = 0;
  /// Sample k from either model uses seed train::RestartSeed(seed, k).
  uint64_t seed = 0;
};

/// The symmetric Kullback-Leibler rate between two primitives' HMMs by Monte
/// Carlo (Juang & Rabiner 1985): D(a, b) = mean over samples O ~ a of
/// (1/T) [log P(O | a) - log P(O | b)] (scaled forward log-likelihoods), and
/// the result (D(a, b) + D(b, a)) / 2 in nats per frame. Exactly 0 when a
/// and b are the same model and exactly symmetric (both directions draw the
/// same seeds whatever the argument order).
/// @throws InvalidArgument for models of different dimensions or options out
///   of range, naming the member.
double SymmetricKl(const PrimitiveModel& a, const PrimitiveModel& b, const KlOptions& options = {});

}  // namespace apprentice::assist
