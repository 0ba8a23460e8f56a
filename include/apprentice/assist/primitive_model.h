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

}  // namespace apprentice::assist
