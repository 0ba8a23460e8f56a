// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// What makes one demonstrator's recordings differ from another's: hand size
/// (the flexion at which the fingers first touch a handle), grip strength,
/// speed, style, physiological tremor and postural sway; and what makes one
/// trial differ from the next (durations, amplitudes, where the object lands
/// inside an area). The profiles themselves are SubjectProfile (config.h).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/random.h"

namespace apprentice::demonstrator {

/// The glove flexion (degrees, per finger) at which a hand of
/// `hand_length_m` first touches a cylinder of `diameter_m` in a wrap grasp:
/// the wrap angle l_i / (d/2 + half thickness) of finger i (l_i its length,
/// finger_length_fraction*hand length), times wrap_gain, softly limited by
/// the fist flexion: theta = max*tanh(raw / max). Bigger objects and smaller
/// hands touch earlier (at less flexion).
/// @throws InvalidArgument for a non-positive length or diameter.
Fingers ContactFlexion(const HandConfig& hand, double hand_length_m, double diameter_m);

/// The normal force (N, per finger) of a firm grip on `object` by `subject`:
/// the total max(min_grip_force_n, grip_safety*m*g / (2mu)) -- the two-sided
/// friction grip that holds the weight with a safety margin -- times the
/// subject's strength, shared by force_share.
Fingers GripForces(const HandConfig& hand, const SubjectProfile& subject,
                   const ObjectProfile& object);

/// A phase duration for this subject and trial: base_s x U(1 - d, 1 + d) /
/// subject.speed (d = variation.duration).
double TrialDuration(double base_s, const SubjectProfile& subject, const VariationConfig& variation,
                     Rng& rng);
/// An amplitude for this trial: base x U(1 - a, 1 + a).
double TrialAmplitude(double base, const VariationConfig& variation, Rng& rng);
/// A point uniformly distributed in the disc of `radius` around the origin.
Eigen::Vector2d PointInDisc(double radius, Rng& rng);

/// The subject's involuntary hand motion at `frames` frames of `rate_hz`, to
/// add to the wrist position (metres): physiological tremor (two sinusoids
/// per axis at tremor_hz -/+ 1 Hz, +/- 0.25 Hz, random phases, RMS tremor_mm per
/// axis) plus postural sway (two sinusoids per axis at 0.3-1.5 Hz, RMS
/// sway_mm per axis).
std::vector<Eigen::Vector3d> InvoluntaryMotion(int64_t frames, double rate_hz,
                                               const SubjectProfile& subject, Rng& rng);

}  // namespace apprentice::demonstrator
