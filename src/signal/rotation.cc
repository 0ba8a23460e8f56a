// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/rotation.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::signal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The smaller half-angle pair of Bernardes & Viollet below which the rotation
// is treated as gimbal-locked (pitch within sqrt2*1e-12 rad of +/-pi/2).
constexpr double kGimbalLock = 1e-12;

Eigen::Quaterniond NaNQuaternion() { return Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN); }

void CheckColumns(const char* what, Eigen::Index columns, Eigen::Index first, Eigen::Index width) {
  if (first < 0 || first + width > columns) {
    throw InvalidArgument(fmt::format(
        "{}: expected {} columns starting at column {} within the {} columns of the frames, "
        "found first column {}",
        what, width, first, columns, first));
  }
}

// log of a unit quaternion as a rotation vector (angle*axis, angle <= pi).
Eigen::Vector3d RotationVector(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);  // Eigen: angle = 2*atan2(|v|, |w|), axis flipped for w < 0.
  return aa.angle() * aa.axis();
}

// (w, x, y, z) of a row (no checks).
template <class Row>
Eigen::Quaterniond ReadQuaternion(const Row& row, Eigen::Index c) {
  return Eigen::Quaterniond(row(c), row(c + 1), row(c + 2), row(c + 3));
}

template <class Row>
void WriteQuaternion(Row&& row, Eigen::Index c, const Eigen::Quaterniond& q) {
  row(c) = q.w();
  row(c + 1) = q.x();
  row(c + 2) = q.y();
  row(c + 3) = q.z();
}

// Writes v into columns first ... first + 2 of `row` element by element: an
// Eigen assignment of a fixed-size 3-vector into a dynamic row trips GCC 12's
// -Warray-bounds with AVX-512 (a false positive on a packet load it never runs).
void SetRow3(FrameMatrix& m, Eigen::Index row, Eigen::Index first, const Eigen::Vector3d& v) {
  m(row, first) = v(0);
  m(row, first + 1) = v(1);
  m(row, first + 2) = v(2);
}

// The continuity step shared by the batch and the streaming form, so that
// both run the same arithmetic: q4 = (w, x, y, z) is negated in place when its
// dot product with the reference is negative, then becomes the reference.
void ContinuityStep(double* q4, bool& has_reference, Eigen::Vector4d& reference) {
  Eigen::Map<Eigen::Vector4d> q(q4);
  if (!IsValidQuaternion(Eigen::Quaterniond(q4[0], q4[1], q4[2], q4[3]))) {
    q.setConstant(kNaN);
    return;
  }
  if (has_reference && q.dot(reference) < 0) q = -q;
  reference = q;
  has_reference = true;
}

}  // namespace

// ---------------------------------------------------------------------------
// Quaternion channels

Eigen::Quaterniond QuaternionAt(const Eigen::Ref<const FrameMatrix>& frames, Eigen::Index row,
                                Eigen::Index first_column) {
  CheckColumns("quaternion", frames.cols(), first_column, 4);
  if (row < 0 || row >= frames.rows()) {
    throw InvalidArgument(
        fmt::format("quaternion: expected a row in [0, {}), found {}", frames.rows(), row));
  }
  return ReadQuaternion(frames.row(row), first_column);
}

void SetQuaternion(Eigen::Ref<FrameMatrix> frames, Eigen::Index row, Eigen::Index first_column,
                   const Eigen::Quaterniond& q) {
  CheckColumns("quaternion", frames.cols(), first_column, 4);
  if (row < 0 || row >= frames.rows()) {
    throw InvalidArgument(
        fmt::format("quaternion: expected a row in [0, {}), found {}", frames.rows(), row));
  }
  WriteQuaternion(frames.row(row), first_column, q);
}

bool IsValidQuaternion(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && q.squaredNorm() > 0;
}

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q) {
  if (!IsValidQuaternion(q)) return NaNQuaternion();
  Eigen::Quaterniond u = q.normalized();
  // scipy's canonical form: w > 0, or w = 0 and the first non-zero of x, y, z > 0.
  bool flip = u.w() < 0;
  if (u.w() == 0) {
    if (u.x() != 0) {
      flip = u.x() < 0;
    } else if (u.y() != 0) {
      flip = u.y() < 0;
    } else {
      flip = u.z() < 0;
    }
  }
  if (flip) u.coeffs() = -u.coeffs();
  return u;
}

void NormalizeQuaternions(Eigen::Ref<FrameMatrix> frames, Eigen::Index first_column) {
  CheckColumns("NormalizeQuaternions", frames.cols(), first_column, 4);
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    const Eigen::Quaterniond q = ReadQuaternion(frames.row(t), first_column);
    WriteQuaternion(frames.row(t), first_column,
                    IsValidQuaternion(q) ? q.normalized() : NaNQuaternion());
  }
}

TimeSeries NormalizeQuaternions(const TimeSeries& series, Eigen::Index first_column) {
  FrameMatrix frames = series.frames();
  NormalizeQuaternions(frames, first_column);
  if (series.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), series.channels(), *series.rate_hz(),
                                series.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), series.channels(), series.timestamps());
}

void MakeQuaternionsContinuous(Eigen::Ref<FrameMatrix> frames, Eigen::Index first_column) {
  CheckColumns("MakeQuaternionsContinuous", frames.cols(), first_column, 4);
  bool has_reference = false;
  Eigen::Vector4d reference = Eigen::Vector4d::Zero();
  Eigen::Vector4d q;
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    for (int i = 0; i < 4; ++i) q(i) = frames(t, first_column + i);
    ContinuityStep(q.data(), has_reference, reference);
    for (int i = 0; i < 4; ++i) frames(t, first_column + i) = q(i);
  }
}

TimeSeries MakeQuaternionsContinuous(const TimeSeries& series, Eigen::Index first_column) {
  FrameMatrix frames = series.frames();
  MakeQuaternionsContinuous(frames, first_column);
  if (series.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), series.channels(), *series.rate_hz(),
                                series.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), series.channels(), series.timestamps());
}

StreamingQuaternionContinuity::StreamingQuaternionContinuity(Eigen::Index num_channels,
                                                             Eigen::Index first_column)
    : first_column_(first_column) {
  CheckColumns("StreamingQuaternionContinuity", num_channels, first_column, 4);
  out_.assign(static_cast<size_t>(num_channels), 0.0);
}

ConstFramesView StreamingQuaternionContinuity::Push(std::span<const double> frame) {
  if (static_cast<Eigen::Index>(frame.size()) != num_channels()) {
    throw InvalidArgument(
        fmt::format("StreamingQuaternionContinuity: expected a frame of {} "
                    "channels, found {}",
                    num_channels(), frame.size()));
  }
  std::copy(frame.begin(), frame.end(), out_.begin());
  ContinuityStep(out_.data() + first_column_, has_reference_, reference_);
  return ConstFramesView(out_.data(), 1, num_channels());
}

void StreamingQuaternionContinuity::Reset() {
  has_reference_ = false;
  reference_.setZero();
}

// ---------------------------------------------------------------------------
// Conversions

Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation) {
  if (!rotation.allFinite()) return NaNQuaternion();
  return CanonicalQuaternion(Eigen::Quaterniond(rotation));
}

Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q) {
  if (!IsValidQuaternion(q)) return Eigen::Matrix3d::Constant(kNaN);
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d MatrixFromRollPitchYaw(double roll, double pitch, double yaw) {
  return QuaternionFromRollPitchYaw(roll, pitch, yaw).toRotationMatrix();
}

Eigen::Quaterniond QuaternionFromRollPitchYaw(double roll, double pitch, double yaw) {
  if (!(std::isfinite(roll) && std::isfinite(pitch) && std::isfinite(yaw))) return NaNQuaternion();
  // R = Rz(yaw)*Ry(pitch)*Rx(roll): roll is applied first (extrinsic x-y-z).
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  return CanonicalQuaternion(q);
}

Eigen::Vector3d RollPitchYawFromQuaternion(const Eigen::Quaterniond& q) {
  if (!IsValidQuaternion(q)) return Eigen::Vector3d::Constant(kNaN);
  const Eigen::Quaterniond u = q.normalized();
  // Bernardes & Viollet 2022, Algorithm 1 for the extrinsic Tait-Bryan
  // sequence x-y-z (i, j, k) = (x, y, z), an even permutation (sign +1):
  // a = w - q_j, b = q_i + q_k, c = q_j + w, d = q_k - q_i.
  const double a = u.w() - u.y(), b = u.x() + u.z(), c = u.y() + u.w(), d = u.z() - u.x();
  const double hab = std::hypot(a, b), hcd = std::hypot(c, d);
  constexpr double kPi = std::numbers::pi;
  // Step 2: the middle angle, shifted by -pi/2 for a Tait-Bryan sequence.
  const double pitch = 2 * std::atan2(hcd, hab) - kPi / 2;
  // Step 3: theta+ = atan2(b, a) and theta- = atan2(d, c) give roll = theta+ - theta-,
  // yaw = theta+ + theta-. At pitch = +pi/2 (hab = 0) theta+ is undefined and only
  // roll - yaw = -2theta- is; at -pi/2 (hcd = 0) only roll + yaw = 2theta+ is. Yaw is
  // then 0, as scipy ("setting third angle to zero").
  double roll, yaw;
  if (hab <= kGimbalLock) {
    roll = -2 * std::atan2(d, c);
    yaw = 0;
  } else if (hcd <= kGimbalLock) {
    roll = 2 * std::atan2(b, a);
    yaw = 0;
  } else {
    const double plus = std::atan2(b, a), minus = std::atan2(d, c);
    roll = plus - minus;
    yaw = plus + minus;
  }
  // Wrap into [-pi, pi] (theta+/-  in  [-pi, pi], so one turn suffices).
  auto wrap = [&](double v) { return v > kPi ? v - 2 * kPi : (v < -kPi ? v + 2 * kPi : v); };
  return Eigen::Vector3d(wrap(roll), pitch, wrap(yaw));
}

Eigen::Vector3d RollPitchYawFromMatrix(const Eigen::Matrix3d& rotation) {
  return RollPitchYawFromQuaternion(QuaternionFromMatrix(rotation));
}

FrameMatrix RollPitchYawFromQuaternions(const Eigen::Ref<const FrameMatrix>& frames,
                                        Eigen::Index first_column) {
  CheckColumns("RollPitchYawFromQuaternions", frames.cols(), first_column, 4);
  FrameMatrix out(frames.rows(), 3);
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    SetRow3(out, t, 0, RollPitchYawFromQuaternion(ReadQuaternion(frames.row(t), first_column)));
  }
  return out;
}

FrameMatrix QuaternionsFromRollPitchYaw(const Eigen::Ref<const FrameMatrix>& frames,
                                        Eigen::Index first_column) {
  CheckColumns("QuaternionsFromRollPitchYaw", frames.cols(), first_column, 3);
  FrameMatrix out(frames.rows(), 4);
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    WriteQuaternion(out.row(t), 0,
                    QuaternionFromRollPitchYaw(frames(t, first_column), frames(t, first_column + 1),
                                               frames(t, first_column + 2)));
  }
  return out;
}

// ---------------------------------------------------------------------------
// Relative rotation and angular velocity

Eigen::Quaterniond RelativeRotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  if (!IsValidQuaternion(a) || !IsValidQuaternion(b)) return NaNQuaternion();
  // For unit quaternions the inverse is the conjugate.
  return (a.normalized().conjugate() * b.normalized()).normalized();
}

FrameMatrix AngularVelocity(const Eigen::Ref<const FrameMatrix>& frames,
                            std::span<const double> times, Eigen::Index first_column,
                            const AngularVelocityOptions& options) {
  CheckColumns("AngularVelocity", frames.cols(), first_column, 4);
  const Eigen::Index n = frames.rows();
  if (n < 2) {
    throw InvalidArgument(fmt::format("AngularVelocity: expected at least 2 frames, found {}", n));
  }
  if (static_cast<Eigen::Index>(times.size()) != n) {
    throw InvalidArgument(fmt::format("AngularVelocity: expected one time per frame ({}), found {}",
                                      n, times.size()));
  }
  for (size_t t = 0; t < times.size(); ++t) {
    if (!std::isfinite(times[t]) || (t > 0 && !(times[t] > times[t - 1]))) {
      throw InvalidArgument(fmt::format(
          "AngularVelocity: expected finite, strictly increasing times, found {} at frame {}",
          times[t], t));
    }
  }
  FrameMatrix out(n, 3);
  for (Eigen::Index t = 0; t < n; ++t) {
    // Central difference inside, one-sided at the ends (numpy.gradient edge_order=1).
    const Eigen::Index lo = t == 0 ? 0 : t - 1, hi = t == n - 1 ? n - 1 : t + 1;
    const Eigen::Quaterniond qa = ReadQuaternion(frames.row(lo), first_column);
    const Eigen::Quaterniond qb = ReadQuaternion(frames.row(hi), first_column);
    if (!IsValidQuaternion(qa) || !IsValidQuaternion(qb)) {
      out.row(t).setConstant(kNaN);
      continue;
    }
    const Eigen::Quaterniond ua = qa.normalized(), ub = qb.normalized();
    // Body: q_b = q_a*exp(omega Deltat / 2) => omega = 2*log(q_a^-^1 q_b)/Deltat. World: q_b =
    // exp(omega Deltat / 2)*q_a.
    const Eigen::Quaterniond delta =
        options.frame == AngularVelocityFrame::kBody ? ua.conjugate() * ub : ub * ua.conjugate();
    const double dt = times[static_cast<size_t>(hi)] - times[static_cast<size_t>(lo)];
    SetRow3(out, t, 0, RotationVector(delta.normalized()) / dt);
  }
  return out;
}

FrameMatrix AngularVelocity(const TimeSeries& series, Eigen::Index first_column,
                            const AngularVelocityOptions& options) {
  std::vector<double> times(static_cast<size_t>(series.num_frames()));
  for (int64_t t = 0; t < series.num_frames(); ++t) times[static_cast<size_t>(t)] = series.Time(t);
  return AngularVelocity(series.frames(), times, first_column, options);
}

// ---------------------------------------------------------------------------
// Poses

Eigen::Isometry3d MakePose(const Eigen::Vector3d& position, const Eigen::Quaterniond& q) {
  if (!IsValidQuaternion(q)) {
    throw InvalidArgument(
        fmt::format("pose: expected a finite quaternion of positive norm, found ({}, {}, {}, {})",
                    q.w(), q.x(), q.y(), q.z()));
  }
  if (!position.allFinite()) {
    throw InvalidArgument(fmt::format("pose: expected a finite position, found ({}, {}, {})",
                                      position.x(), position.y(), position.z()));
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = position;
  return pose;
}

Eigen::Isometry3d TransformFromMatrix(const Eigen::Matrix4d& matrix, double tolerance) {
  if (!matrix.allFinite()) {
    throw InvalidArgument("homogeneous transform: expected finite entries, found a non-finite one");
  }
  if (matrix(3, 0) != 0 || matrix(3, 1) != 0 || matrix(3, 2) != 0 || matrix(3, 3) != 1) {
    throw InvalidArgument(
        fmt::format("homogeneous transform: expected the last row (0 0 0 1), found ({} {} {} {})",
                    matrix(3, 0), matrix(3, 1), matrix(3, 2), matrix(3, 3)));
  }
  const Eigen::Matrix3d r = matrix.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = r.determinant();
  if (!(off <= tolerance) || !(det > 0)) {
    throw InvalidArgument(fmt::format(
        "homogeneous transform: expected a rotation block (|RᵀR − I| ≤ {}, det R > 0), found "
        "|RᵀR − I| = {:.3g}, det R = {:.6g}",
        tolerance, off, det));
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.matrix() = matrix;
  return pose;
}

FrameMatrix TransformPoints(const Eigen::Isometry3d& pose,
                            const Eigen::Ref<const FrameMatrix>& points) {
  if (points.cols() != 3) {
    throw InvalidArgument(
        fmt::format("TransformPoints: expected 3 columns (x, y, z), found {}", points.cols()));
  }
  FrameMatrix out(points.rows(), 3);
  for (Eigen::Index t = 0; t < points.rows(); ++t) {
    const Eigen::Vector3d p = points.row(t).transpose();
    SetRow3(out, t, 0, pose * p);
  }
  return out;
}

FrameMatrix RelativePose(const Eigen::Ref<const FrameMatrix>& hand,
                         const Eigen::Ref<const FrameMatrix>& object,
                         const RelativePoseOptions& options) {
  CheckColumns("RelativePose hand position", hand.cols(), options.hand.position, 3);
  CheckColumns("RelativePose hand quaternion", hand.cols(), options.hand.quaternion, 4);
  CheckColumns("RelativePose object position", object.cols(), options.object.position, 3);
  CheckColumns("RelativePose object quaternion", object.cols(), options.object.quaternion, 4);
  if (hand.rows() != object.rows()) {
    throw InvalidArgument(
        fmt::format("RelativePose: expected as many object frames as hand frames ({}), found {}",
                    hand.rows(), object.rows()));
  }
  FrameMatrix out(hand.rows(), 7);
  for (Eigen::Index t = 0; t < hand.rows(); ++t) {
    const Eigen::Vector3d ph = hand.row(t).segment<3>(options.hand.position).transpose();
    const Eigen::Vector3d po = object.row(t).segment<3>(options.object.position).transpose();
    const Eigen::Quaterniond qh = ReadQuaternion(hand.row(t), options.hand.quaternion);
    const Eigen::Quaterniond qo = ReadQuaternion(object.row(t), options.object.quaternion);
    // T_rel = T_o^-^1*T_h: p_rel = R_o^T (p_h - p_o), q_rel = q_o^-^1 q_h.
    if (IsValidQuaternion(qo)) {
      const Eigen::Quaterniond uo = qo.normalized();
      SetRow3(out, t, 0, uo.conjugate() * (ph - po));
    } else {
      out.row(t).head<3>().setConstant(kNaN);
    }
    WriteQuaternion(out.row(t), 3, RelativeRotation(qo, qh));
  }
  return out;
}

TimeSeries RelativePose(const TimeSeries& hand, const TimeSeries& object,
                        const RelativePoseOptions& options) {
  const bool same_axis =
      hand.num_frames() == object.num_frames() &&
      (hand.rate_hz()
           ? (object.rate_hz() == hand.rate_hz() && object.start_time() == hand.start_time())
           : (object.has_timestamps() && object.timestamps() == hand.timestamps()));
  if (!same_axis) {
    auto axis = [](const TimeSeries& s) {
      return s.rate_hz() ? fmt::format("{} frames at {} Hz from {} s", s.num_frames(), *s.rate_hz(),
                                       s.start_time())
                         : fmt::format("{} timestamped frames from {} s", s.num_frames(),
                                       s.num_frames() > 0 ? s.start_time() : 0.0);
    };
    throw InvalidArgument(
        fmt::format("RelativePose: expected the object on the hand's time axis ({}), found {}",
                    axis(hand), axis(object)));
  }
  FrameMatrix frames = RelativePose(hand.frames(), object.frames(), options);
  const std::string unit = options.hand.position < hand.num_channels()
                               ? hand.channels()[static_cast<size_t>(options.hand.position)].unit
                               : std::string();
  std::vector<Channel> channels;
  for (const char* name : {"x", "y", "z"}) channels.push_back({options.prefix + name, unit});
  for (const char* name : {"qw", "qx", "qy", "qz"}) channels.push_back({options.prefix + name, ""});
  if (hand.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), std::move(channels), *hand.rate_hz(),
                                hand.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), std::move(channels), hand.timestamps());
}

}  // namespace apprentice::signal
