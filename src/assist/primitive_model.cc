// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/primitive_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "apprentice/core/error.h"
#include "apprentice/models/online.h"
#include "apprentice/train/restarts.h"

namespace apprentice::assist {
namespace {

void CheckOptions(const EncodeOptions& o) {
  if (o.states < 1 || o.states > 1000) {
    throw InvalidArgument(
        fmt::format("options.states: expected an integer in [1, 1000], found {}", o.states));
  }
  if (o.iterations < 1) {
    throw InvalidArgument(
        fmt::format("options.iterations: expected an integer >= 1, found {}", o.iterations));
  }
  if (!(o.tolerance >= 0) || !std::isfinite(o.tolerance)) {
    throw InvalidArgument(
        fmt::format("options.tolerance: expected a finite value >= 0, found {}", o.tolerance));
  }
  const auto positive = [](const char* name, double v) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw InvalidArgument(
          fmt::format("options.{}: expected a finite value > 0, found {}", name, v));
    }
  };
  positive("absolute_variance_floor", o.absolute_variance_floor);
  positive("time_variance_floor", o.time_variance_floor);
  if (!(o.relative_variance_floor >= 0) || !std::isfinite(o.relative_variance_floor)) {
    throw InvalidArgument(
        fmt::format("options.relative_variance_floor: expected a finite value >= 0, found {}",
                    o.relative_variance_floor));
  }
  for (Eigen::Index d = 0; d < o.channel_scale.size(); ++d) {
    if (!(o.channel_scale(d) > 0) || !std::isfinite(o.channel_scale(d))) {
      throw InvalidArgument(
          fmt::format("options.channel_scale({}): expected a finite value > 0, found {}", d,
                      o.channel_scale(d)));
    }
  }
}

// The mean over channels of each channel's variance over all frames.
double MeanChannelVariance(std::span<const ConstFramesView> sequences) {
  const Eigen::Index d = sequences.front().cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), sum_squares = Eigen::VectorXd::Zero(d);
  double count = 0;
  for (const auto& x : sequences) {
    sum += x.colwise().sum().transpose();
    sum_squares += x.array().square().colwise().sum().matrix().transpose();
    count += static_cast<double>(x.rows());
  }
  const Eigen::VectorXd mean = sum / count;
  const Eigen::VectorXd variance = (sum_squares / count - mean.cwiseProduct(mean)).cwiseMax(0.0);
  return variance.mean();
}

// D(a, b) of SymmetricKl: samples drawn from `a`.
double DirectedKlRate(const PrimitiveModel& a, const PrimitiveModel& b, const KlOptions& o) {
  const int64_t length = o.length > 0 ? o.length : std::max<int64_t>(1, std::llround(a.duration));
  double sum = 0;
  for (int k = 0; k < o.samples; ++k) {
    const models::SampledSequence s = models::Sample(a.hmm, length, train::RestartSeed(o.seed, k));
    const ConstFramesView view(s.frames.data(), s.frames.rows(), s.frames.cols());
    const double frames = static_cast<double>(s.frames.rows());
    sum += (a.hmm.LogLikelihood(view) - b.hmm.LogLikelihood(view)) / frames;
  }
  return sum / o.samples;
}

}  // namespace

PrimitiveModel EncodePrimitive(std::span<const ConstFramesView> sequences,
                               const EncodeOptions& options) {
  CheckOptions(options);
  if (sequences.empty()) throw InvalidArgument("sequences: expected at least one, found none");
  const Eigen::Index d = sequences.front().cols();
  Eigen::Index shortest = sequences.front().rows();
  for (size_t k = 0; k < sequences.size(); ++k) {
    const auto& x = sequences[k];
    if (x.rows() < 1 || x.cols() < 1) {
      throw InvalidArgument(
          fmt::format("sequences[{}]: expected at least one frame of at least "
                      "one value, found {} x {}",
                      k, x.rows(), x.cols()));
    }
    if (x.cols() != d) {
      throw InvalidArgument(
          fmt::format("sequences[{}]: expected {} values per frame (as "
                      "sequences[0]), found {}",
                      k, d, x.cols()));
    }
    if (!x.allFinite()) {
      throw InvalidArgument(
          fmt::format("sequences[{}]: expected finite values, found a NaN or infinity", k));
    }
    shortest = std::min(shortest, x.rows());
  }
  // A short segment gets fewer states rather than an error: online
  // segmentation may cut a segment shorter than 15 frames, and every state of
  // the uniform start needs a frame.
  const Eigen::Index states = std::min<Eigen::Index>(options.states, shortest);
  const Eigen::VectorXd& scale = options.channel_scale;
  if (scale.size() != 0 && scale.size() != d) {
    throw InvalidArgument(fmt::format(
        "options.channel_scale: expected {} values (one per channel), found {}", d, scale.size()));
  }
  // With channel units the HMM is trained in them (one floor for all
  // channels is then fair to each) and mapped back below; the joint mixture
  // and the generalized output are formed on the frames as given.
  std::vector<FrameMatrix> scaled;
  std::vector<ConstFramesView> scaled_views;
  if (scale.size() != 0) {
    const Eigen::RowVectorXd inverse = scale.cwiseInverse().transpose();
    for (const auto& x : sequences) {
      scaled.push_back(x.array().rowwise() * inverse.array());
    }
    for (const auto& x : scaled) scaled_views.emplace_back(x.data(), x.rows(), x.cols());
  }
  const std::span<const ConstFramesView> fit_on =
      scale.size() != 0 ? std::span<const ConstFramesView>(scaled_views) : sequences;
  const double floor = std::max(options.absolute_variance_floor,
                                options.relative_variance_floor * MeanChannelVariance(fit_on));
  train::RestartOptions fit;
  fit.start.topology = train::Topology::kLeftToRight;
  fit.start.init.seed = options.seed;
  fit.start.init.variance_floor = floor;
  fit.training.max_iterations = options.iterations;
  fit.training.tolerance = options.tolerance;
  fit.training.emission.variance_floor = floor;
  auto trained = train::FitWithRestarts<models::GaussianDiagEmission>(fit_on, states, fit);

  PrimitiveModel out{.hmm = std::move(trained.best.model)};
  if (scale.size() != 0) {
    const Eigen::RowVectorXd s = scale.transpose();
    const auto& e = out.hmm.emission();
    models::GaussianDiagEmission unscaled(e.means().array().rowwise() * s.array(),
                                          e.variances().array().rowwise() * s.array().square());
    out.hmm = models::Hmm<models::GaussianDiagEmission>(out.hmm.chain(), std::move(unscaled));
  }
  out.joint = generate::JointTimeMixture(
      out.hmm, sequences,
      {.axis = generate::TimeAxis::kFrames, .variance_floor = options.time_variance_floor});
  double frames = 0;
  for (const auto& x : sequences) frames += static_cast<double>(x.rows());
  out.duration = frames / static_cast<double>(sequences.size());
  std::vector<Eigen::Index> outputs(static_cast<size_t>(d));
  std::iota(outputs.begin(), outputs.end(), Eigen::Index{1});
  const generate::GaussianMixtureRegression gmr(out.joint, {0}, outputs);
  const auto length = std::max<int64_t>(1, std::llround(out.duration));
  std::vector<double> times(static_cast<size_t>(length));
  std::iota(times.begin(), times.end(), 0.0);
  out.generalized = gmr.PredictEach(times).mean;
  return out;
}

double SymmetricKl(const PrimitiveModel& a, const PrimitiveModel& b, const KlOptions& options) {
  if (options.samples < 1) {
    throw InvalidArgument(
        fmt::format("options.samples: expected an integer >= 1, found {}", options.samples));
  }
  if (options.length < 0) {
    throw InvalidArgument(
        fmt::format("options.length: expected 0 (the durations) or a frame count >= 1, found {}",
                    options.length));
  }
  const Eigen::Index da = a.hmm.emission().num_dimensions();
  const Eigen::Index db = b.hmm.emission().num_dimensions();
  if (da != db) {
    throw InvalidArgument(
        fmt::format("b: expected a model of {} dimensions (as a), found {}", da, db));
  }
  return (DirectedKlRate(a, b, options) + DirectedKlRate(b, a, options)) / 2;
}

}  // namespace apprentice::assist
