// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 section VII in simulation: a human and the robot carry a 1.9 kg,
/// 1.2 m object (grasp points 1.1 m apart) from a common start to a common
/// goal along one of three semantically different planar paths. A scripted
/// partner pulls its end of the object towards the point of the path it
/// intends; the robot renders the admittance of eq. 3 at 1 kHz and, when an
/// Assistant (the online learner) predicts the motion at 20 Hz, adds the
/// assistive force of eq. 4. The assistant sees only the seed's 12-D frame,
/// never the intended path. This stands in for the seed's user study
/// (docs/assist.md, "Simulated co-manipulation").
///
/// @code
///   auto trials = assist::MakeTrials(9, 3, 42);
///   assist::TrialResult passive = assist::SimulateTrial(trials[0], nullptr, {});
///   MyAssistant learner;  // implements assist::Assistant
///   assist::TrialResult assisted = assist::SimulateTrial(trials[0], &learner, {});
/// @endcode

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/assist/admittance.h"

namespace apprentice::assist {

/// The number of built-in paths (PathName).
inline constexpr int kPathCount = 3;
/// The dimension of the seed's input frame (section VII.B): position 3,
/// angular velocity 3, wrench 6.
inline constexpr int kFrameDim = 12;

/// "left of the car", "between the car and the trolley", "right of the
/// trolley". @throws InvalidArgument if path is not in [0, kPathCount).
std::string PathName(int path);

/// One trial of the partner: the path it intends, its timing and its own
/// smooth lateral deviation, and the seed of its force and sensor noise.
struct TrialScript {
  int trial = 0;                     ///< index in the session
  int path = 0;                      ///< the path intended from the start
  int switch_path = -1;              ///< the path intended after switch_time_s; -1: no switch
  double switch_time_s = 0.0;        ///< when the partner changes its mind (blended over 1 s)
  double duration_s = 14.0;          ///< the minimum-jerk motion's duration
  double start_delay_s = 0.5;        ///< the partner waits this long before moving
  double lateral_amplitude_m = 0.0;  ///< the smooth lateral deviation's amplitude
  double lateral_cycles = 1.0;       ///< its sine cycles over the path
  double lateral_phase_rad = 0.0;    ///< its phase
  uint64_t noise_seed = 0;           ///< the force and sensor noise streams

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// The ranges MakeTrials draws from (uniform), and which trials switch.
struct TrialVariation {
  double min_duration_s = 12.0, max_duration_s = 16.0;
  double min_start_delay_s = 0.2, max_start_delay_s = 1.0;
  double max_lateral_amplitude_m = 0.06;
  double min_lateral_cycles = 0.5, max_lateral_cycles = 2.0;
  /// Trials (0-based) where the partner switches from its path p to path
  /// (p + 1) mod paths; default: the fifth, in the second round.
  std::vector<int> switch_trials = {4};
  /// The switch time as a fraction of the motion's duration after the start
  /// delay: at 0.38 the partner is at x = 1.13 m, entering the furcation
  /// (x = 1 m), where the paths have barely split.
  double switch_fraction = 0.38;

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// `trials` scripts over `paths` paths in rounds: trial i intends path
/// i mod paths (3 rounds of the 3 paths for the seed's 9 trials). Timing and
/// lateral deviation drawn from `variation` with a stream derived from
/// `seed` and the trial index. @throws InvalidArgument if trials < 1, paths
/// not in [1, kPathCount] or the variation is invalid.
std::vector<TrialScript> MakeTrials(int trials, int paths, uint64_t seed,
                                    const TrialVariation& variation = {});

/// The state (pose, velocity) of path `path` under the script's timing and
/// lateral deviation at time_s: before the start delay the start, after the
/// motion the goal. Yaw is the heading of the path's tangent.
/// @throws InvalidArgument if the script is invalid, path is not in
/// [0, kPathCount) or time_s is not finite.
AdmittanceState PathState(const TrialScript& script, int path, double time_s);

/// The state the partner intends at time_s: its path, blended into
/// switch_path over one second from switch_time_s. @throws like PathState.
AdmittanceState IntendedState(const TrialScript& script, double time_s);

/// The common start and goal pose (x m, y m, yaw rad).
Vector PathStart();
Vector PathGoal();

/// What the assistant returns at each 20 Hz update; held until the next.
struct AssistOutput {
  /// False: no prediction, u_r = 0 (the passive follower).
  bool active = false;
  /// x_pred, xdot_pred of eq. 4: the motion predicted for the horizon ahead.
  AdmittanceState predicted;
  /// Stream events (queries, recognitions) for the report.
  std::vector<std::string> events;
};

/// The online learner as the control loop sees it.
class Assistant {
 public:
  virtual ~Assistant();
  /// Called every 50 control steps (20 Hz) with the 12-D frame
  /// (x, y, z, wx, wy, wz, Fx, Fy, Fz, Tx, Ty, Tz) in inertial coordinates at
  /// the robot's contact point, and the simulation time.
  virtual AssistOutput Update(const Eigen::VectorXd& frame, double time_s) = 0;
};

/// The scripted partner's arm: a PD law on its grasp point towards the
/// intended one, a PD law on yaw for its wrist torque, saturation, and
/// low-pass force noise.
struct PartnerParameters {
  double kp_n_per_m = 150.0;           ///< grasp-point stiffness
  double kd_n_s_per_m = 60.0;          ///< grasp-point damping
  double kp_nm_per_rad = 10.0;         ///< wrist stiffness about the vertical
  double kd_nm_s_per_rad = 2.0;        ///< wrist damping
  double max_force_n = 80.0;           ///< |F| saturation
  double max_torque_nm = 10.0;         ///< |wrist torque| saturation
  double force_noise_n = 1.0;          ///< stationary standard deviation per axis
  double torque_noise_nm = 0.1;        ///< stationary standard deviation
  double noise_time_constant_s = 0.1;  ///< first-order low-pass of the noise

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// Standard deviations of the sensor noise added to the frame, and the
/// carrying height.
struct SensorNoise {
  double height_m = 0.9;      ///< the constant z of the frame
  double position_m = 0.001;  ///< x, y, z
  double angular_velocity_rad_s = 0.01;
  double force_n = 0.2;
  double torque_nm = 0.02;

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// Everything SimulateTrial needs besides the script. Defaults: the seed's
/// gains (admittance.h), its object, 1 kHz control, 20 Hz updates, 0.3 s
/// horizon.
struct SimulationOptions {
  AdmittanceParameters admittance;  ///< M_r, D_r, dt (the object is added)
  AssistiveLaw law;                 ///< Kp = 0, Kd = diag(30, 30, 0.1)
  PartnerParameters partner;
  SensorNoise sensor;
  double object_mass_kg = 1.9;
  double object_length_m = 1.2;
  double grasp_distance_m = 1.1;      ///< robot to human grasp point
  int control_steps_per_update = 50;  ///< 1 kHz / 20 Hz
  double prediction_horizon_s = 0.3;  ///< the time x_pred refers to, for its error
  double settle_s = 2.0;              ///< simulated after the intended motion ends
  double goal_tolerance_m = 0.05;     ///< for TrialMetrics::duration_s

  /// @throws InvalidArgument naming the member.
  void Validate() const;
};

/// The measurements of one trial.
struct TrialMetrics {
  /// Integral of the Euclidean norm of the human's force (F_x, F_y), N s.
  double effort_n_s = 0.0;
  /// Integral of |torque| of u_h at the robot's contact point, N m s.
  double torque_effort_nm_s = 0.0;
  double peak_force_n = 0.0;  ///< max |(F_x, F_y)|
  /// From the start until the object stays within goal_tolerance_m of the
  /// goal; the whole simulated time if it never settles.
  double duration_s = 0.0;
  bool reached_goal = false;        ///< within tolerance at the end
  double final_goal_error_m = 0.0;  ///< |position - goal| at the end
  /// Position distance to the intended point at the same time (m).
  double tracking_rms_m = 0.0, tracking_max_m = 0.0;
  /// Mean |x_pred(t) - x(t + horizon)| over the active updates whose horizon
  /// lies within the trial, position only (m); 0 when there are none.
  double prediction_error_m = 0.0;
  int predictions = 0;  ///< active updates counted in prediction_error_m
  int events = 0;       ///< events the assistant returned
};

/// An event of the assistant with its update time.
struct TimedEvent {
  double time_s = 0.0;
  std::string text;
};

/// The outcome of SimulateTrial.
struct TrialResult {
  /// The 12-D frames passed (or, unassisted, that would be passed) to the
  /// assistant, one row per 20 Hz update, and their times.
  Eigen::MatrixXd frames;
  std::vector<double> frame_times_s;
  /// The robot's contact point after every control step (1 kHz), from t = dt.
  std::vector<AdmittanceState> trajectory;
  /// u_h at the robot's contact point applied over each control step.
  std::vector<Vector> human_wrench;
  /// u_r applied over each control step (0 when inactive).
  std::vector<Vector> robot_wrench;
  /// The prediction held at each update (inactive ones included).
  std::vector<AssistOutput> outputs;
  std::vector<TimedEvent> events;
  TrialMetrics metrics;
};

/// Simulates one trial from rest at the start until the intended motion
/// ends plus settle_s. `assistant` null: the passive follower (u_r = 0).
/// @throws InvalidArgument if the script or the options are invalid, or the
/// assistant returns a non-finite prediction.
TrialResult SimulateTrial(const TrialScript& script, Assistant* assistant,
                          const SimulationOptions& options);

}  // namespace apprentice::assist
