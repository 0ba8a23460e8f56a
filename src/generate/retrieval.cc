// SPDX-License-Identifier: Apache-2.0
#include "apprentice/generate/retrieval.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::generate {
namespace {

// Frame j of `count` in time-normalised coordinates: j/(count - 1), 0 for one.
double Normalised(Eigen::Index j, Eigen::Index count) {
  return count > 1 ? static_cast<double>(j) / static_cast<double>(count - 1) : 0.0;
}

void AddKeypoint(Keypoints& k, double frame, double time, int32_t state) {
  k.frames.push_back(frame);
  k.times.push_back(time);
  k.states.push_back(state);
}

}  // namespace

Keypoints ExtractKeypoints(std::span<const int32_t> path,
                           const Eigen::Ref<const Eigen::MatrixXd>& means, KeypointEnds ends) {
  if (path.empty()) {
    throw InvalidArgument("keypoint retrieval: expected a state path of at least 1 frame, found 0");
  }
  if (means.rows() < 1 || means.cols() < 1) {
    throw InvalidArgument(fmt::format(
        "keypoint retrieval: expected state means of at least 1 state x 1 dimension, found {} x {}",
        means.rows(), means.cols()));
  }
  if (!means.allFinite()) {
    throw InvalidArgument("keypoint retrieval: expected finite state means, found a NaN or inf");
  }
  const auto n = static_cast<Eigen::Index>(path.size());
  for (Eigen::Index t = 0; t < n; ++t) {
    const int32_t q = path[static_cast<size_t>(t)];
    if (q < 0 || q >= means.rows()) {
      throw InvalidArgument(fmt::format(
          "keypoint retrieval: expected states in [0, {}) at frame {} of the path, found {}",
          means.rows(), t, q));
    }
  }
  Keypoints k;
  // seed 002 section 3.4: one keypoint per stay, at the middle (t1 + t2)/2 of
  // its frames t1 ... t2.
  for (Eigen::Index t1 = 0; t1 < n;) {
    const int32_t q = path[static_cast<size_t>(t1)];
    Eigen::Index t2 = t1;
    while (t2 + 1 < n && path[static_cast<size_t>(t2 + 1)] == q) ++t2;
    const Eigen::Index twice = t1 + t2;
    // An odd sum is a half frame: its normalised time is computed from the
    // doubled frame, so that frame k of a retrieval at T frames hits it.
    const double frame = static_cast<double>(twice) / 2.0;
    const double time = n > 1 ? static_cast<double>(twice) / static_cast<double>(2 * (n - 1)) : 0.0;
    if (ends == KeypointEnds::kAnchor && k.frames.empty() && twice > 0) {
      AddKeypoint(k, 0.0, 0.0, q);  // The start of the signal (Fig. 6).
    }
    AddKeypoint(k, frame, time, q);
    t1 = t2 + 1;
  }
  if (ends == KeypointEnds::kAnchor && k.frames.back() < static_cast<double>(n - 1)) {
    AddKeypoint(k, static_cast<double>(n - 1), 1.0, k.states.back());  // The end.
  }
  k.values.resize(static_cast<Eigen::Index>(k.states.size()), means.cols());
  for (size_t i = 0; i < k.states.size(); ++i) {
    k.values.row(static_cast<Eigen::Index>(i)) = means.row(k.states[i]);
  }
  return k;
}

void Validate(const RetrievalOptions& options) {
  if (options.num_frames < 0) {
    throw InvalidArgument(
        fmt::format("retrieval num_frames: expected 0 (the path's length) or more, found {}",
                    options.num_frames));
  }
  if (options.method != signal::Interpolation::kCubic &&
      options.method != signal::Interpolation::kLinear) {
    throw InvalidArgument(
        fmt::format("retrieval method: expected \"cubic\" or \"linear\", found \"{}\"",
                    signal::ToString(options.method)));
  }
}

FrameMatrix InterpolateKeypoints(std::span<const double> times,
                                 const Eigen::Ref<const Eigen::MatrixXd>& values,
                                 std::span<const double> queries, const RetrievalOptions& options) {
  Validate(options);
  const auto count = static_cast<Eigen::Index>(times.size());
  if (count < 1 || values.rows() != count) {
    throw InvalidArgument(fmt::format(
        "keypoint interpolation: expected at least 1 keypoint and one value row per keypoint, "
        "found {} keypoints and {} rows",
        count, values.rows()));
  }
  for (Eigen::Index k = 0; k < count; ++k) {
    const double t = times[static_cast<size_t>(k)];
    if (!std::isfinite(t) || (k > 0 && !(t > times[static_cast<size_t>(k - 1)]))) {
      throw InvalidArgument(fmt::format(
          "keypoint interpolation: expected finite, strictly increasing keypoint times, found {} "
          "at keypoint {}",
          t, k));
    }
  }
  for (size_t j = 0; j < queries.size(); ++j) {
    if (!std::isfinite(queries[j])) {
      throw InvalidArgument(fmt::format(
          "keypoint interpolation: expected finite times, found {} at time {}", queries[j], j));
    }
  }
  const auto frames = static_cast<Eigen::Index>(queries.size());
  FrameMatrix series(frames, values.cols());
  if (count == 1) {
    series.rowwise() = values.row(0);
    return series;
  }
  // Outside the keypoints, their end values (kHold; with kAnchor the
  // keypoints span [0, 1] and this clamp acts only on times outside it).
  std::vector<double> u(queries.begin(), queries.end());
  for (double& v : u) v = std::clamp(v, times.front(), times.back());
  if (options.method == signal::Interpolation::kCubic) {
    const signal::CubicSpline spline(std::vector<double>(times.begin(), times.end()), values,
                                     options.boundary);
    return spline.Evaluate(u);
  }
  // Linear: the straight line between the two keypoints around each time
  // (a time on a keypoint takes its value exactly), found by bisection since
  // the times may come in any order.
  for (Eigen::Index j = 0; j < frames; ++j) {
    const double t = u[static_cast<size_t>(j)];
    const auto upper = std::upper_bound(times.begin(), times.end(), t);
    const Eigen::Index piece = std::clamp<Eigen::Index>(
        static_cast<Eigen::Index>(upper - times.begin()) - 1, 0, count - 2);
    const double ta = times[static_cast<size_t>(piece)];
    const double tb = times[static_cast<size_t>(piece + 1)];
    if (t == tb) {
      series.row(j) = values.row(piece + 1);
    } else {
      const double f = (t - ta) / (tb - ta);
      series.row(j) = values.row(piece) + f * (values.row(piece + 1) - values.row(piece));
    }
  }
  return series;
}

Retrieval RetrieveTrajectory(std::span<const int32_t> path,
                             const Eigen::Ref<const Eigen::MatrixXd>& means,
                             const RetrievalOptions& options) {
  Validate(options);
  Retrieval r;
  r.keypoints = ExtractKeypoints(path, means, options.ends);
  const Eigen::Index frames =
      options.num_frames > 0 ? options.num_frames : static_cast<Eigen::Index>(path.size());
  r.times.resize(static_cast<size_t>(frames));
  for (Eigen::Index j = 0; j < frames; ++j) r.times[static_cast<size_t>(j)] = Normalised(j, frames);
  r.series = InterpolateKeypoints(r.keypoints.times, r.keypoints.values, r.times, options);
  return r;
}

Retrieval RetrieveTrajectory(const models::Hmm<models::GaussianDiagEmission>& hmm,
                             ConstFramesView observation, const RetrievalOptions& options) {
  Validate(options);
  if (observation.rows() < 1) {
    throw InvalidArgument(
        "keypoint retrieval: expected an observation of at least 1 frame, found 0");
  }
  const models::ViterbiPath path = hmm.Decode(observation);
  if (!std::isfinite(path.log_probability) || path.states.empty()) {
    throw InvalidArgument(
        "keypoint retrieval: expected an observation with a state path of non-zero probability "
        "under the model, found none");
  }
  return RetrieveTrajectory(path.states, hmm.emission().means(), options);
}

}  // namespace apprentice::generate
