// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The sensor models: what a CaptoGlove (five flex sensors, five fingertip
/// pressure sensors, an IMU orientation) and a VIVE Tracker 2.0 on the wrist
/// would report for a true hand trajectory. Every error term is in
/// SensorConfig (config.h) and documented with its source in
/// docs/demonstrator.md.
///
/// Per recording (one glove session): flex gain and offset errors, the glove's
/// misalignment on the hand, the IMU's heading drift rate and the tracker's
/// offset are drawn once. Per frame: white and correlated noise, crosstalk,
/// the pressure sensors' 100 g floor and 10 kg saturation, and dropped frames
/// (rows of NaN, in bursts) per device.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apprentice/core/time_series.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/random.h"

namespace apprentice::demonstrator {

/// The true (noise-free) hand at one instant.
struct HandState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< Wrist, workbench frame, m.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< Hand -> world.
  Fingers flexion{};                                                ///< Degrees, 0 = straight.
  Fingers pressure{};                                               ///< Fingertip normal force, N.
};

/// A first-order Gauss-Markov (Ornstein-Uhlenbeck) process sampled at dt:
/// stationary standard deviation `sd`, correlation time `tau`. It starts in
/// its stationary distribution, so statistics do not depend on the position
/// in the recording. @pre sd >= 0, tau > 0, dt > 0.
class GaussMarkov {
 public:
  GaussMarkov(double sd, double tau, double dt, Rng& rng);
  double value() const { return x_; }
  void Step(Rng& rng) { x_ = a_ * x_ + b_ * rng.Normal(); }

 private:
  double a_, b_, x_;
};

/// The rotation by the rotation vector's length about its direction.
Eigen::Quaterniond SmallRotation(const Eigen::Vector3d& rotation_vector);

/// Flips `q` to the sign nearer `previous` (q and -q are the same rotation),
/// or to w >= 0 when there is no previous frame: quaternion channels then
/// have no jumps of sign.
void ContinueSign(Eigen::Quaterniond& q, const Eigen::Quaterniond* previous);

/// The "glove" stream's channels: bend_thumb ... bend_little (deg),
/// press_thumb ... press_little (N), quat_w, quat_x, quat_y, quat_z.
const std::vector<Channel>& GloveChannels();
/// The "tracker" stream's channels: pos_x, pos_y, pos_z (m).
const std::vector<Channel>& TrackerChannels();

/// Which of `frames` frames a device drops: a two-state Markov chain (good ->
/// dropping with probability p, dropping -> good with probability 1/burst),
/// p chosen so that the long-run dropped fraction is `rate`; it starts good.
std::vector<bool> DropMask(int64_t frames, const DropoutConfig& dropout, Rng& rng);

/// The readings of both devices, one row per frame.
struct SensorFrames {
  FrameMatrix glove;    ///< frames x 14, GloveChannels() order.
  FrameMatrix tracker;  ///< frames x 3.
  int64_t glove_dropped = 0;
  int64_t tracker_dropped = 0;
};

/// Sensor readings of `truth` (one state per frame at `rate_hz`). The
/// quaternion signs are continuous from frame to frame (w >= 0 at the first).
/// @throws InvalidArgument for a rate <= 0.
SensorFrames MeasureHand(std::span<const HandState> truth, double rate_hz,
                         const SensorConfig& sensors, Rng& rng);

}  // namespace apprentice::demonstrator
