// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The primitive configuration file (every discretiser's thresholds, the
/// channel map and the stream options) as JSON, and calibration of the
/// thresholds from recordings (seed 003 section 3.3: "Threshold values were
/// empirically defined"; the Interface & Calibration module calibrates the
/// sensors before recording).
///
/// File format (all members optional except format and version; a missing
/// member keeps its default; unknown members are errors):
/// @code
///   {
///     "format": "apprentice-primitive-config", "version": 1,
///     "thresholds": {
///       "bending":     {"open_max": [30,30,30,30,30], "closed_min": [60,60,60,60,60]},
///       "pressure":    {"contact_min": [0.5,...], "strong_min": [5,...]},
///       "gesture":     {"threshold": 10},
///       "rotation":    {"threshold": 0.0873, "fast_threshold": 0.2618},
///       "orientation": {"threshold": 0.866},
///       "motion":      {"threshold": 0.01, "level2_factor": 1.5, "level3_factor": 1.75,
///                       "fast_factor": 5}
///     },
///     "channels": {"bend": [5 names], "pressure": [5 names], "position": [3 names],
///                  "quaternion": [4 names, w x y z]},
///     "streams": {"step_s": 0.15, "long_motion_steps": 4,
///                 "demo_long_variables": ["hand_xyz", ...],
///                 "sensors": ["glove", "orientation"]}
///   }
/// @endcode
/// `streams.sensors` (StreamOptions::sensors, streams.h) lists the sensor
/// groups of the set-up; absent = all three, and ConfigToJson writes it only
/// when a group is missing (a full set-up's file is unchanged).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/demonstration.h"
#include "apprentice/core/reporter.h"
#include "apprentice/io/json.h"
#include "apprentice/primitives/discretisers.h"
#include "apprentice/primitives/streams.h"

namespace apprentice::primitives {

inline constexpr std::string_view kConfigFormat = "apprentice-primitive-config";
inline constexpr int kConfigVersion = 1;

/// Everything `primitives extract` needs besides the data.
struct PrimitiveConfig {
  Thresholds thresholds;
  StreamOptions streams;  ///< stream_files is not part of the file.
};

/// The configuration as JSON (every member written, in the order above).
/// @throws InvalidArgument for invalid thresholds or options.
io::Json ConfigToJson(const PrimitiveConfig& config);
/// Parses and validates a configuration document.
/// @throws InputError at file:line:column for syntax errors and at the JSON
///   pointer of a bad, unknown or inconsistent value.
PrimitiveConfig ParseConfig(std::string_view text, std::string file);
/// Reads a configuration file (plain or gzip). @throws InputError.
PrimitiveConfig ReadConfig(const std::string& path);
/// Writes `config` to `path` atomically. @throws IoError, InvalidArgument.
void WriteConfig(const std::string& path, const PrimitiveConfig& config);

/// Options of Calibrate.
///
/// Protocol of a calibration recording: the first `rest_s` seconds the hand
/// is still, open and touches nothing; then the user closes and opens the
/// hand fully a few times (any motion allowed). Every recording given is used
/// whole for the bending range and its first rest_s seconds as rest.
struct CalibrationOptions {
  double rest_s = 2.0;  ///< Length of the rest phase at the start, seconds, > 0.
  /// Bending range per finger: [percentile low, percentile high] of the
  /// flexion over all recordings, in percent (robust to glitches).
  double range_low_percentile = 5.0;
  double range_high_percentile = 95.0;
  /// Open up to this fraction of the range, closed beyond closed_fraction.
  double open_fraction = 1.0 / 3.0;
  double closed_fraction = 2.0 / 3.0;
  /// Noise level = this percentile of the rest phase's values, in percent.
  double noise_percentile = 99.0;
  /// Thresholds are noise level x margin (and never below the floors).
  double margin = 2.0;
  double min_contact_n = 0.1;        ///< Floor of pressure.contact_min, N.
  double min_motion_m = 0.002;       ///< Floor of motion.threshold, m per step.
  double min_rotation_rad = 0.0175;  ///< Floor of rotation.threshold (1 deg).
  double min_gesture_deg = 2.0;      ///< Floor of gesture.threshold.
  /// Strong contact from data: strong_min = this percentile (the median by
  /// default) of the pressure samples above the calibrated contact_min over
  /// the whole recordings, never below 2 x contact_min ...
  double strong_percentile = 50.0;
  /// ... when at least this many such samples exist (fewer say too little
  /// about grips: the rest rule of Calibrate applies).
  int64_t min_strong_samples = 20;
  Reporter* reporter = nullptr;  ///< Progress "calibrating", one unit per recording.
};

/// @throws InvalidArgument for out-of-range options.
void Validate(const CalibrationOptions& options);

/// Which channel of a finger a finding is about.
enum class CalibratedChannel { kBending, kPressure };
/// Why a channel was not calibrated.
enum class ChannelFault {
  /// Never changes over all recordings: max - min <= kDeadTolerance x
  /// max(1, max |value|) (a relative tolerance, so that a sensor stuck at
  /// 999 raw counts is as dead as one stuck at 0).
  kDead,
  /// Not dead but takes at most kQuantisedMaxLevels distinct values over all
  /// recordings. A bending channel that sweeps the hand's range through so
  /// few levels reports steps, not flexion, and its percentiles would fall
  /// on those levels; so does a pressure channel whose few levels span more
  /// than min_contact_n (e.g. {0, 512, 1023}). A pressure channel whose few
  /// levels stay within min_contact_n is a live sensor's rest noise at its
  /// resolution (the protocol touches nothing) and is calibrated.
  kQuantised,
};
inline constexpr double kDeadTolerance = 1e-9;
inline constexpr size_t kQuantisedMaxLevels = 4;

/// A bending or pressure channel that Calibrate detected and did not
/// calibrate: its thresholds keep their configured values.
struct ChannelFinding {
  CalibratedChannel channel = CalibratedChannel::kBending;
  size_t finger = 0;  ///< Index into FingerNames().
  ChannelFault fault = ChannelFault::kDead;
  /// The distinct values seen, ascending (one for a dead channel).
  std::vector<double> values;
};

/// One line describing a finding, e.g. "the pressure channel of finger
/// index (column press_index) is dead (always 999): its thresholds are kept
/// (contact_min 0.5, strong_min 5)".
std::string Describe(const ChannelFinding& finding, const PrimitiveConfig& config);

/// What CalibrateChannels returns.
struct CalibrationResult {
  PrimitiveConfig config;                ///< The calibrated configuration.
  std::vector<ChannelFinding> findings;  ///< By finger, bending before pressure.
};

/// Calibrates `config.thresholds` from recordings (sampled with
/// config.streams), deterministically (percentiles by linear interpolation
/// between order statistics, numpy's default). Per finger i:
/// - bending: lo, hi = range percentiles of the flexion; open_max = lo +
///   open_fraction*(hi - lo), closed_min = lo + closed_fraction*(hi - lo);
/// - pressure: contact_min = max(min_contact_n, margin * noise percentile of
///   the rest pressure); strong_min = max(2*contact_min, strong_percentile
///   of the pressure samples above contact_min over the whole recordings)
///   when there are at least min_strong_samples of them (the recordings
///   include grips); otherwise strong_min keeps its value unless that is not
///   above contact_min, then 2*contact_min (a rest recording says nothing
///   about strong grips).
/// A dead or quantised bending or pressure channel (ChannelFault) is not
/// calibrated: it keeps its configured thresholds and is reported in
/// `findings`.
/// From the rest phase's steps (the hand held still):
/// - motion: phi_m = max(min_motion_m, margin * max_n q_n / c_n) over the n-step
///   differences n = 1, 2, 3 (c = 1, level2_factor, level3_factor), q_n the
///   noise percentile of |P_t - P_{t-n}| over all axes, world and hand frame
///   -- still-hand noise then stays below every level of Table 1's rule;
/// - rotation: phi_r = max(min_rotation_rad, margin * noise percentile of the
///   per-step |roll|, |pitch|, |yaw|); fast_threshold keeps its ratio to phi_r;
/// - gesture: th = max(min_gesture_deg, margin * noise percentile of the
///   |mean 3-step flexion change|).
/// Orientation and the motion factors are geometric and stay as given. The
/// thresholds of a sensor group absent from config.streams.sensors stay as
/// given too (glove: bending, pressure, gesture; orientation: rotation;
/// position: motion), and its channels are neither read nor reported.
/// @throws InvalidArgument for no recordings, a recording whose rest phase
///   has fewer than 4 steps, every bending and pressure channel dead, or a
///   live finger with no bending range (hi <= lo); and as SampleHand.
CalibrationResult CalibrateChannels(std::span<const Demonstration* const> recordings,
                                    const PrimitiveConfig& config,
                                    const CalibrationOptions& options = {});

/// CalibrateChannels(...).config (the findings dropped).
PrimitiveConfig Calibrate(std::span<const Demonstration* const> recordings,
                          const PrimitiveConfig& config, const CalibrationOptions& options = {});

/// The p-th percentile (0 <= p <= 100) of `values` with linear interpolation
/// between closest ranks (numpy.percentile's default "linear" method).
/// @throws InvalidArgument for no values or p outside [0, 100].
double Percentile(std::span<const double> values, double p);

}  // namespace apprentice::primitives
