// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Orientations and poses of the hand and the object (seed 000 section 6, Table 2:
/// "hnd Mot" 3, "hnd Ori" 4 (quaternion), "objMot" 3, "objOri" 4), on top of
/// Eigen's Geometry module (Eigen::Quaterniond, AngleAxisd, Isometry3d).
///
/// Conventions, used throughout:
/// - **Quaternion channels are (w, x, y, z)**, scalar first, in four
///   consecutive columns starting at `first_column`. Note that scipy's
///   Rotation.as_quat() is scalar *last* (x, y, z, w) and that Eigen's
///   Quaterniond(w, x, y, z) constructor is scalar first while its coeffs()
///   storage is (x, y, z, w); use QuaternionAt / SetQuaternion to convert.
/// - Rotations are **active** and map body coordinates to world (parent)
///   coordinates: p_world = R*p_body + t. A quaternion q and its matrix R =
///   q.toRotationMatrix() describe the same rotation; q and -q are the same
///   rotation (the double cover).
/// - **Roll-pitch-yaw** (r, p, y) means R = Rz(y)*Ry(p)*Rx(r): rotate about
///   the fixed x axis by roll, then the fixed y axis by pitch, then the fixed
///   z axis by yaw (extrinsic x-y-z, equal to intrinsic z-y'-x''). This is
///   scipy's Rotation.from_euler("xyz", [r, p, y]) (lower-case = extrinsic),
///   checked by the fixtures. Angles in radians; roll, yaw  in  [-pi, pi], pitch  in
///   [-pi/2, pi/2].
/// - **Invalid quaternions** (a non-finite component or zero norm) become NaN
///   in every output that depends on them; they never throw and never crash,
///   since NaN is how a series marks missing data (a tracker losing the hand).
/// - Composition order is Eigen's and scipy's: a*b applies b first.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apprentice/core/time_series.h"

namespace apprentice::signal {

// ---------------------------------------------------------------------------
// Quaternion channels

/// The quaternion in columns first_column ... first_column + 3 (w, x, y, z) of
/// row `row`, as stored (not normalised).
/// @throws InvalidArgument when the columns or the row are out of range.
Eigen::Quaterniond QuaternionAt(const Eigen::Ref<const FrameMatrix>& frames, Eigen::Index row,
                                Eigen::Index first_column);
/// Writes `q` as (w, x, y, z) into columns first_column ... first_column + 3 of `row`.
/// @throws InvalidArgument when the columns or the row are out of range.
void SetQuaternion(Eigen::Ref<FrameMatrix> frames, Eigen::Index row, Eigen::Index first_column,
                   const Eigen::Quaterniond& q);

/// True when every component is finite and the norm is positive.
bool IsValidQuaternion(const Eigen::Quaterniond& q);

/// The unit quaternion of the same rotation with w >= 0, and when w = 0 the
/// first non-zero of x, y, z positive (scipy's as_quat(canonical=True)).
/// NaN for an invalid quaternion.
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q);

/// Divides each frame's quaternion (columns first_column ... + 3) by its norm,
/// in place; an invalid quaternion becomes NaN in those four columns.
/// @throws InvalidArgument when the four columns do not fit.
void NormalizeQuaternions(Eigen::Ref<FrameMatrix> frames, Eigen::Index first_column);
/// The same on a copy of a series (same channels and time axis).
TimeSeries NormalizeQuaternions(const TimeSeries& series, Eigen::Index first_column);

/// Sign continuity: q and -q are the same rotation, but a tracker may flip
/// between them, which is a jump of the quaternion channels that a Gaussian
/// emission model (seed 000 section 4.5) would read as motion. Each frame's
/// quaternion is negated when its dot product with the previous valid
/// (output) quaternion is negative, so consecutive outputs are in the same
/// hemisphere. The first valid quaternion is kept as is. Invalid quaternions
/// become NaN and do not become the reference. Values are not normalised.
/// @throws InvalidArgument when the four columns do not fit.
void MakeQuaternionsContinuous(Eigen::Ref<FrameMatrix> frames, Eigen::Index first_column);
/// The same on a copy of a series.
TimeSeries MakeQuaternionsContinuous(const TimeSeries& series, Eigen::Index first_column);

/// MakeQuaternionsContinuous one frame at a time, with no latency and no
/// allocation after construction; bit-identical to the batch form.
class StreamingQuaternionContinuity {
 public:
  /// @throws InvalidArgument when num_channels < 4 or the four columns at
  ///   first_column do not fit in num_channels.
  StreamingQuaternionContinuity(Eigen::Index num_channels, Eigen::Index first_column);

  /// Returns the frame with its quaternion made continuous (other channels
  /// copied), valid until the next call.
  /// @throws InvalidArgument for a frame of the wrong size.
  ConstFramesView Push(std::span<const double> frame);
  /// Forgets the reference quaternion.
  void Reset();

  Eigen::Index num_channels() const { return static_cast<Eigen::Index>(out_.size()); }
  static constexpr Eigen::Index latency() { return 0; }

 private:
  Eigen::Index first_column_;
  bool has_reference_ = false;
  Eigen::Vector4d reference_ = Eigen::Vector4d::Zero();
  std::vector<double> out_;
};

// ---------------------------------------------------------------------------
// Conversions between rotation matrices, quaternions and roll-pitch-yaw

/// The canonical (CanonicalQuaternion) unit quaternion of a rotation matrix
/// (Eigen's Quaterniond(Matrix3d), Shepperd's method). The matrix is not
/// checked; see TransformFromMatrix for a checked form.
Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation);
/// The rotation matrix of q / |q| (NaN for an invalid quaternion).
Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q);

/// R = Rz(yaw)*Ry(pitch)*Rx(roll), see the file comment.
Eigen::Matrix3d MatrixFromRollPitchYaw(double roll, double pitch, double yaw);
/// The canonical quaternion of MatrixFromRollPitchYaw (from AngleAxisd products).
Eigen::Quaterniond QuaternionFromRollPitchYaw(double roll, double pitch, double yaw);

/// (roll, pitch, yaw) of the rotation q / |q|, computed from the quaternion by
/// the direct method of Bernardes & Viollet (PLoS ONE 17(11), 2022), which is
/// accurate near gimbal lock (a rotation-matrix formula loses half the digits
/// of pitch there). Gimbal lock, deterministic: when pitch is within
/// sqrt2*1e-12 rad of +/-pi/2 only roll - yaw (pitch = +pi/2) or roll + yaw
/// (pitch = -pi/2) is defined, and yaw is set to 0 (as scipy, which "sets the third angle to
/// zero"); the rotation is still reproduced to ~1e-12. NaN for an invalid
/// quaternion.
Eigen::Vector3d RollPitchYawFromQuaternion(const Eigen::Quaterniond& q);
/// RollPitchYawFromQuaternion(QuaternionFromMatrix(rotation)).
Eigen::Vector3d RollPitchYawFromMatrix(const Eigen::Matrix3d& rotation);

/// T x 3 (roll, pitch, yaw) of the quaternion columns of each frame.
/// @throws InvalidArgument when the four columns do not fit.
FrameMatrix RollPitchYawFromQuaternions(const Eigen::Ref<const FrameMatrix>& frames,
                                        Eigen::Index first_column);
/// T x 4 canonical quaternions (w, x, y, z) of the roll, pitch, yaw columns
/// first_column ... first_column + 2 of each frame (NaN if any angle is not finite).
/// @throws InvalidArgument when the three columns do not fit.
FrameMatrix QuaternionsFromRollPitchYaw(const Eigen::Ref<const FrameMatrix>& frames,
                                        Eigen::Index first_column);

// ---------------------------------------------------------------------------
// Relative rotation and angular velocity

/// q_rel = q_a^-^1*q_b (both normalised): b's orientation expressed in a's
/// frame, R_rel = R_a^T*R_b, so q_b = q_a*q_rel. RelativeRotation(a, a) is the
/// identity. NaN when either is invalid.
Eigen::Quaterniond RelativeRotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

/// In which frame AngularVelocity expresses omega.
enum class AngularVelocityFrame {
  kBody,   ///< Body (moving) frame: R_{t+1} ~ R_t*exp([omega]x Deltat).
  kWorld,  ///< World (fixed) frame: R_{t+1} ~ exp([omega]x Deltat)*R_t; omega_world =
           ///< R_t*omega_body.
};

/// Options of AngularVelocity.
struct AngularVelocityOptions {
  AngularVelocityFrame frame = AngularVelocityFrame::kBody;
};

/// T x 3 angular velocity (rad/s) of the quaternion columns, by central
/// differences of the log map: for 0 < t < T - 1,
///   body:  omega_t = 2*log(q_{t-1}^-^1*q_{t+1}) / (t_{t+1} - t_{t-1}),
///   world: omega_t = 2*log(q_{t+1}*q_{t-1}^-^1) / (t_{t+1} - t_{t-1}),
/// and one-sided differences of neighbours at t = 0 and T - 1 (as
/// numpy.gradient's edge_order=1), where 2*log(q) is the rotation vector
/// (AngleAxisd angle*axis, the shorter way round: angle <= pi, so the sign of
/// the quaternions does not matter). Exact for a constant angular velocity
/// whose rotation per step is below pi. A frame whose difference involves an
/// invalid quaternion is NaN. Times are the series' (irregular timestamps
/// handled).
/// @throws InvalidArgument when T < 2 or the four columns do not fit.
FrameMatrix AngularVelocity(const TimeSeries& series, Eigen::Index first_column,
                            const AngularVelocityOptions& options = {});
/// The same with explicit times (one per frame, strictly increasing).
/// @throws InvalidArgument also when the times do not match the frames or are
///   not finite and strictly increasing.
FrameMatrix AngularVelocity(const Eigen::Ref<const FrameMatrix>& frames,
                            std::span<const double> times, Eigen::Index first_column,
                            const AngularVelocityOptions& options = {});

// ---------------------------------------------------------------------------
// Homogeneous transforms (poses)
//
// A pose is an Eigen::Isometry3d (R, t): p_parent = R*p + t. Compose with `a * b`
// (b first), invert with `a.inverse()` (exact for an isometry), apply to a
// point with `a * p`, and get the 4x4 homogeneous matrix [R t; 0 0 0 1] with
// `a.matrix()`; the functions below add construction, checking and batches.

/// The pose with translation `position` and rotation q / |q|.
/// @throws InvalidArgument when q is invalid or position is not finite.
Eigen::Isometry3d MakePose(const Eigen::Vector3d& position, const Eigen::Quaterniond& q);
/// The pose of a 4x4 homogeneous matrix.
/// @throws InvalidArgument unless the last row is (0 0 0 1), the entries are
///   finite and the 3x3 block is a rotation (|R^TR - I| <= tolerance entrywise,
///   det R > 0).
Eigen::Isometry3d TransformFromMatrix(const Eigen::Matrix4d& matrix, double tolerance = 1e-9);
/// Each row (x, y, z) of an N x 3 matrix mapped by `pose`.
/// @throws InvalidArgument unless `points` has 3 columns.
FrameMatrix TransformPoints(const Eigen::Isometry3d& pose,
                            const Eigen::Ref<const FrameMatrix>& points);

/// Where a pose stream's channels are: position (x, y, z) in columns
/// position ... position + 2, quaternion (w, x, y, z) in quaternion ... quaternion + 3.
struct PoseChannels {
  Eigen::Index position = 0;
  Eigen::Index quaternion = 3;
};

/// Options of RelativePose.
struct RelativePoseOptions {
  PoseChannels hand;
  PoseChannels object;
  /// Output channel names: prefix + "x", "y", "z", "qw", "qx", "qy", "qz".
  std::string prefix = "rel_";
};

/// The hand pose in the object frame (seed 000 section 6, Table 2: the features
/// describe "the interaction between the hand and object"): per frame,
///   position    p_rel = R_o^T*(p_h - p_o),
///   orientation q_rel = q_o^-^1*q_h (normalised, RelativeRotation),
/// i.e. T_rel = T_o^-^1*T_h. Output T x 7: (x, y, z, qw, qx, qy, qz). q_rel is
/// a pointwise product, not canonicalised, so sign-continuous inputs give a
/// sign-continuous output. A frame with an invalid quaternion or a NaN
/// position is NaN in the columns that depend on it (position needs both
/// positions and q_o; orientation needs both quaternions).
/// @throws InvalidArgument when the row counts differ or the columns do not fit.
FrameMatrix RelativePose(const Eigen::Ref<const FrameMatrix>& hand,
                         const Eigen::Ref<const FrameMatrix>& object,
                         const RelativePoseOptions& options = {});
/// The same on series with the same time axis (same rate and start, or the
/// same timestamps); the result has that time axis and the 7 channels named
/// by options.prefix (position units from the hand's x channel).
/// @throws InvalidArgument also when the time axes differ.
TimeSeries RelativePose(const TimeSeries& hand, const TimeSeries& object,
                        const RelativePoseOptions& options = {});

}  // namespace apprentice::signal
