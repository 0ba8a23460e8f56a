// SPDX-License-Identifier: Apache-2.0
#include "apprentice/generate/gmr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::generate {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kLog2Pi = std::log(2.0 * std::numbers::pi);
// The ridge JointTimeMixture adds to the output dimensions: the default
// variance floor of models training (EmissionTrainingOptions).
constexpr double kOutputRidge = 1e-6;

// exp(log_w - max) / sum, in place: the log-sum-exp normalisation of weights.
// A row whose every entry is -inf has no weight to give.
void NormaliseLogWeights(Eigen::Ref<Eigen::VectorXd> w, const char* what) {
  const double top = w.maxCoeff();
  if (!std::isfinite(top)) {
    throw InvalidArgument(
        fmt::format("{}: expected a query with a finite log density under some component, found "
                    "none (the query or the model overflows)",
                    what));
  }
  w = (w.array() - top).exp();
  w /= w.sum();
}

Eigen::MatrixXd Select(const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& rows,
                       const std::vector<Eigen::Index>& cols) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()),
                      static_cast<Eigen::Index>(cols.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < cols.size(); ++c) {
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = m(rows[r], cols[c]);
    }
  }
  return out;
}

Eigen::VectorXd Select(const Eigen::VectorXd& v, const std::vector<Eigen::Index>& rows) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(rows.size()));
  for (size_t r = 0; r < rows.size(); ++r) out(static_cast<Eigen::Index>(r)) = v(rows[r]);
  return out;
}

void CheckDims(const char* what, const std::vector<Eigen::Index>& dims, Eigen::Index d,
               std::set<Eigen::Index>& seen) {
  if (dims.empty()) {
    throw InvalidArgument(
        fmt::format("GaussianMixtureRegression: expected at least 1 {} dimension, found 0", what));
  }
  for (Eigen::Index i : dims) {
    if (i < 0 || i >= d) {
      throw InvalidArgument(fmt::format(
          "GaussianMixtureRegression: expected {} dimensions in [0, {}), found {}", what, d, i));
    }
    if (!seen.insert(i).second) {
      throw InvalidArgument(fmt::format(
          "GaussianMixtureRegression: expected each dimension once among the inputs and "
          "outputs, found {} twice",
          i));
    }
  }
}

// The mixture moments of weighted Gaussians: sum_k w_k m_k and
// sum_k w_k (S_k + (m_k - mean)(m_k - mean)^T).
template <class MeanOf, class CovarianceOf>
void MixtureMoments(const Eigen::VectorXd& w, MeanOf&& mean_of, CovarianceOf&& covariance_of,
                    Eigen::VectorXd& mean, Eigen::MatrixXd& covariance) {
  mean.setZero();
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    if (w(k) > 0) mean += w(k) * mean_of(k);
  }
  covariance.setZero();
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    if (!(w(k) > 0)) continue;
    const Eigen::VectorXd d = mean_of(k) - mean;
    covariance += w(k) * d * d.transpose();
    covariance_of(k, w(k), covariance);
  }
  covariance = 0.5 * (covariance + covariance.transpose()).eval();
}

}  // namespace

// ---------------------------------------------------------------------------
// GaussianMixtureRegression

GaussianMixtureRegression::GaussianMixtureRegression(GaussianMixture mixture,
                                                     std::vector<Eigen::Index> inputs,
                                                     std::vector<Eigen::Index> outputs)
    : inputs_(std::move(inputs)), outputs_(std::move(outputs)) {
  const Eigen::Index k = mixture.priors.size();
  if (k < 1) {
    throw InvalidArgument("GaussianMixtureRegression: expected at least 1 component, found 0");
  }
  if (static_cast<Eigen::Index>(mixture.means.size()) != k ||
      static_cast<Eigen::Index>(mixture.covariances.size()) != k) {
    throw InvalidArgument(fmt::format(
        "GaussianMixtureRegression: expected {} means and covariances (one per prior), found {} "
        "and {}",
        k, mixture.means.size(), mixture.covariances.size()));
  }
  const Eigen::Index d = mixture.means[0].size();
  std::set<Eigen::Index> seen;
  CheckDims("input", inputs_, d, seen);
  CheckDims("output", outputs_, d, seen);
  if (!mixture.priors.allFinite() || (mixture.priors.array() < 0).any() ||
      !(mixture.priors.sum() > 0)) {
    throw InvalidArgument(
        "GaussianMixtureRegression: expected finite priors >= 0 with a positive sum");
  }
  const double total = mixture.priors.sum();
  for (Eigen::Index c = 0; c < k; ++c) {
    const Eigen::VectorXd& mu = mixture.means[static_cast<size_t>(c)];
    const Eigen::MatrixXd& s = mixture.covariances[static_cast<size_t>(c)];
    if (mu.size() != d || s.rows() != d || s.cols() != d) {
      throw InvalidArgument(
          fmt::format("GaussianMixtureRegression component {}: expected a mean of {} and a {} x {} "
                      "covariance, found {} and {} x {}",
                      c, d, d, d, mu.size(), s.rows(), s.cols()));
    }
    if (!mu.allFinite() || !s.allFinite()) {
      throw InvalidArgument(fmt::format(
          "GaussianMixtureRegression component {}: expected a finite mean and covariance", c));
    }
    const double scale = s.cwiseAbs().maxCoeff();
    if (!((s - s.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale)) {
      throw InvalidArgument(fmt::format(
          "GaussianMixtureRegression component {}: expected a symmetric covariance, found "
          "entries differing by {:.3g}",
          c, (s - s.transpose()).cwiseAbs().maxCoeff()));
    }
    if (Eigen::LLT<Eigen::MatrixXd>(s).info() != Eigen::Success) {
      throw InvalidArgument(fmt::format(
          "GaussianMixtureRegression component {}: expected a positive definite covariance, "
          "found one whose Cholesky factorisation fails",
          c));
    }
    Component comp;
    const double prior = mixture.priors(c) / total;
    comp.log_prior = prior > 0 ? std::log(prior) : -kInf;
    comp.input_mean = Select(mu, inputs_);
    comp.output_mean = Select(mu, outputs_);
    comp.input_llt.compute(Select(s, inputs_, inputs_));
    const Eigen::MatrixXd soi = Select(s, outputs_, inputs_);
    // Sigma^{oi} (Sigma^{ii})^{-1} = (Sigma^{ii} \ Sigma^{io})^T, Sigma^{ii} symmetric.
    comp.regression = comp.input_llt.solve(soi.transpose()).transpose();
    comp.conditional_covariance = Select(s, outputs_, outputs_) - comp.regression * soi.transpose();
    comp.conditional_covariance =
        0.5 * (comp.conditional_covariance + comp.conditional_covariance.transpose()).eval();
    const auto diag = comp.input_llt.matrixLLT().diagonal();
    comp.log_norm = -0.5 * static_cast<double>(inputs_.size()) * kLog2Pi - diag.array().log().sum();
    components_.push_back(std::move(comp));
  }
}

GmrPrediction GaussianMixtureRegression::Predict(
    const Eigen::Ref<const Eigen::VectorXd>& input) const {
  if (input.size() != num_inputs()) {
    throw InvalidArgument(
        fmt::format("GMR: expected an input of {} values, found {}", num_inputs(), input.size()));
  }
  if (!input.allFinite()) throw InvalidArgument("GMR: expected a finite input, found a NaN or inf");
  const Eigen::Index k = num_components();
  GmrPrediction p;
  p.responsibilities.resize(k);
  std::vector<Eigen::VectorXd> means(static_cast<size_t>(k));
  for (Eigen::Index c = 0; c < k; ++c) {
    const Component& comp = components_[static_cast<size_t>(c)];
    const Eigen::VectorXd diff = input - comp.input_mean;
    const Eigen::VectorXd z = comp.input_llt.matrixL().solve(diff);
    p.responsibilities(c) = comp.log_prior + comp.log_norm - 0.5 * z.squaredNorm();
    means[static_cast<size_t>(c)] = comp.output_mean + comp.regression * diff;
  }
  NormaliseLogWeights(p.responsibilities, "GMR");
  p.mean.resize(num_outputs());
  p.covariance.resize(num_outputs(), num_outputs());
  MixtureMoments(
      p.responsibilities,
      [&](Eigen::Index c) -> const Eigen::VectorXd& { return means[static_cast<size_t>(c)]; },
      [&](Eigen::Index c, double w, Eigen::MatrixXd& cov) {
        cov += w * components_[static_cast<size_t>(c)].conditional_covariance;
      },
      p.mean, p.covariance);
  return p;
}

GmrTrajectory GaussianMixtureRegression::PredictEach(
    const Eigen::Ref<const FrameMatrix>& inputs) const {
  GmrTrajectory out;
  out.mean.resize(inputs.rows(), num_outputs());
  out.responsibilities.resize(inputs.rows(), num_components());
  out.covariances.reserve(static_cast<size_t>(inputs.rows()));
  for (Eigen::Index t = 0; t < inputs.rows(); ++t) {
    GmrPrediction p = Predict(Eigen::VectorXd(inputs.row(t).transpose()));
    out.mean.row(t) = p.mean.transpose();
    out.responsibilities.row(t) = p.responsibilities.transpose();
    out.covariances.push_back(std::move(p.covariance));
  }
  return out;
}

GmrTrajectory GaussianMixtureRegression::PredictEach(std::span<const double> inputs) const {
  const ConstFramesView column(inputs.data(), static_cast<Eigen::Index>(inputs.size()), 1);
  return PredictEach(FrameMatrix(column));
}

// ---------------------------------------------------------------------------
// Time statistics (seed 004 section III-B/C)

namespace {

void CheckFloor(const TimeStatisticsOptions& options) {
  if (!(std::isfinite(options.variance_floor) && options.variance_floor > 0)) {
    throw InvalidArgument(
        fmt::format("time statistics variance_floor: expected a positive finite value, found {}",
                    options.variance_floor));
  }
}

// The time of frame t of a sequence of `frames` on `axis`.
double TimeOf(Eigen::Index t, Eigen::Index frames, TimeAxis axis) {
  if (axis == TimeAxis::kFrames) return static_cast<double>(t);
  return frames > 1 ? static_cast<double>(t) / static_cast<double>(frames - 1) : 0.0;
}

void CheckGammas(std::span<const models::LogLikelihoodMatrix> gammas) {
  if (gammas.empty()) {
    throw InvalidArgument("time statistics: expected at least 1 sequence of posteriors, found 0");
  }
  const Eigen::Index n = gammas[0].cols();
  for (size_t s = 0; s < gammas.size(); ++s) {
    if (gammas[s].cols() != n || n < 1) {
      throw InvalidArgument(fmt::format(
          "time statistics: expected posteriors of {} states in every sequence, found {} in "
          "sequence {}",
          n, gammas[s].cols(), s));
    }
    if (!gammas[s].allFinite() || (gammas[s].array() < 0).any()) {
      throw InvalidArgument(fmt::format(
          "time statistics: expected finite posteriors >= 0, found another value in sequence {}",
          s));
    }
  }
}

}  // namespace

TimeStatistics EstimateTimeStatistics(std::span<const models::LogLikelihoodMatrix> gammas,
                                      const TimeStatisticsOptions& options) {
  CheckFloor(options);
  CheckGammas(gammas);
  const Eigen::Index n = gammas[0].cols();
  TimeStatistics ts;
  ts.axis = options.axis;
  ts.occupancy = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  for (const auto& g : gammas) {
    for (Eigen::Index t = 0; t < g.rows(); ++t) {
      ts.occupancy += g.row(t).transpose();
      sum += TimeOf(t, g.rows(), options.axis) * g.row(t).transpose();
    }
  }
  if (!(ts.occupancy.sum() > 0)) {
    throw InvalidArgument(
        "time statistics: expected posteriors that occupy some state, found none");
  }
  ts.means = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (ts.occupancy(i) > 0) ts.means(i) = sum(i) / ts.occupancy(i);
  }
  // Second pass about the means (no cancellation of E[t^2] - E[t]^2).
  Eigen::VectorXd squares = Eigen::VectorXd::Zero(n);
  for (const auto& g : gammas) {
    for (Eigen::Index t = 0; t < g.rows(); ++t) {
      const double time = TimeOf(t, g.rows(), options.axis);
      squares += (g.row(t).transpose().array() * (time - ts.means.array()).square()).matrix();
    }
  }
  ts.variances.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = ts.occupancy(i) > 0 ? squares(i) / ts.occupancy(i) : 0.0;
    ts.variances(i) = std::max(v, options.variance_floor);
  }
  return ts;
}

namespace {

std::vector<models::LogLikelihoodMatrix> PosteriorsOf(
    const models::Hmm<models::GaussianDiagEmission>& hmm,
    std::span<const ConstFramesView> observations) {
  std::vector<models::LogLikelihoodMatrix> gammas;
  gammas.reserve(observations.size());
  for (const ConstFramesView& x : observations) gammas.push_back(hmm.Posterior(x).gamma);
  return gammas;
}

}  // namespace

TimeStatistics EstimateTimeStatistics(const models::Hmm<models::GaussianDiagEmission>& hmm,
                                      std::span<const ConstFramesView> observations,
                                      const TimeStatisticsOptions& options) {
  CheckFloor(options);
  const auto gammas = PosteriorsOf(hmm, observations);
  return EstimateTimeStatistics(gammas, options);
}

std::vector<double> UniformTimes(Eigen::Index count, double first, double last) {
  if (count < 1) {
    throw InvalidArgument(fmt::format("UniformTimes: expected at least 1 time, found {}", count));
  }
  if (!std::isfinite(first) || !std::isfinite(last)) {
    throw InvalidArgument(
        fmt::format("UniformTimes: expected finite ends, found {} and {}", first, last));
  }
  std::vector<double> t(static_cast<size_t>(count));
  const double step = count > 1 ? (last - first) / static_cast<double>(count - 1) : 0.0;
  for (Eigen::Index j = 0; j < count; ++j) {
    t[static_cast<size_t>(j)] =
        j == count - 1 && count > 1 ? last : first + static_cast<double>(j) * step;
  }
  return t;
}

namespace {

void CheckStatistics(const TimeStatistics& s) {
  const Eigen::Index n = s.means.size();
  if (n < 1 || s.variances.size() != n || s.occupancy.size() != n) {
    throw InvalidArgument(fmt::format(
        "time statistics: expected means, variances and occupancy of the same N >= 1 states, "
        "found {}, {} and {}",
        n, s.variances.size(), s.occupancy.size()));
  }
  if (!s.means.allFinite() || !s.variances.allFinite() || (s.variances.array() <= 0).any() ||
      !s.occupancy.allFinite() || (s.occupancy.array() < 0).any() || !(s.occupancy.sum() > 0)) {
    throw InvalidArgument(
        "time statistics: expected finite means, variances > 0 and occupancies >= 0 of which "
        "some are positive");
  }
}

}  // namespace

FrameMatrix TimeResponsibilities(const TimeStatistics& statistics, std::span<const double> times) {
  CheckStatistics(statistics);
  const Eigen::Index n = statistics.means.size();
  FrameMatrix h(static_cast<Eigen::Index>(times.size()), n);
  Eigen::VectorXd w(n);
  for (Eigen::Index j = 0; j < h.rows(); ++j) {
    const double t = times[static_cast<size_t>(j)];
    if (!std::isfinite(t)) {
      throw InvalidArgument(
          fmt::format("time responsibilities: expected finite times, found {} at {}", t, j));
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const double v = statistics.variances(i), d = t - statistics.means(i);
      // A state never occupied takes no weight.
      w(i) = statistics.occupancy(i) > 0 ? -0.5 * (kLog2Pi + std::log(v) + d * d / v) : -kInf;
    }
    NormaliseLogWeights(w, "time responsibilities");
    h.row(j) = w.transpose();
  }
  return h;
}

GmrTrajectory RegressOverTime(const TimeStatistics& statistics,
                              const Eigen::Ref<const Eigen::MatrixXd>& means,
                              const Eigen::Ref<const Eigen::MatrixXd>& variances,
                              std::span<const double> times) {
  CheckStatistics(statistics);
  const Eigen::Index n = statistics.means.size();
  if (means.rows() != n || variances.rows() != n || variances.cols() != means.cols() ||
      means.cols() < 1) {
    throw InvalidArgument(fmt::format(
        "GMR over time: expected state means and variances of {} states x D >= 1 (the time "
        "statistics' states), found {} x {} and {} x {}",
        n, means.rows(), means.cols(), variances.rows(), variances.cols()));
  }
  if (!means.allFinite() || !variances.allFinite() || (variances.array() <= 0).any()) {
    throw InvalidArgument("GMR over time: expected finite means and variances > 0");
  }
  GmrTrajectory out;
  out.responsibilities = TimeResponsibilities(statistics, times);
  const Eigen::Index d = means.cols();
  out.mean.resize(out.responsibilities.rows(), d);
  out.covariances.reserve(static_cast<size_t>(out.responsibilities.rows()));
  Eigen::VectorXd mean(d);
  Eigen::MatrixXd cov(d, d);
  for (Eigen::Index j = 0; j < out.responsibilities.rows(); ++j) {
    const Eigen::VectorXd h = out.responsibilities.row(j).transpose();
    MixtureMoments(
        h, [&](Eigen::Index i) -> Eigen::VectorXd { return means.row(i).transpose(); },
        [&](Eigen::Index i, double w, Eigen::MatrixXd& c) {
          c.diagonal() += w * variances.row(i).transpose();
        },
        mean, cov);
    out.mean.row(j) = mean.transpose();
    out.covariances.push_back(cov);
  }
  return out;
}

GmrTrajectory RegressOverTime(const TimeStatistics& statistics,
                              const models::GaussianDiagEmission& emission,
                              std::span<const double> times) {
  return RegressOverTime(statistics, emission.means(), emission.variances(), times);
}

GaussianMixture JointTimeMixture(const models::Hmm<models::GaussianDiagEmission>& hmm,
                                 std::span<const ConstFramesView> observations,
                                 const TimeStatisticsOptions& options) {
  CheckFloor(options);
  const Eigen::Index d = hmm.emission().num_dimensions();
  for (size_t s = 0; s < observations.size(); ++s) {
    if (observations[s].cols() != d) {
      throw InvalidArgument(fmt::format(
          "joint time mixture: expected observations of {} dimensions (the model's), found {} in "
          "observation {}",
          d, observations[s].cols(), s));
    }
    if (!observations[s].allFinite()) {
      throw InvalidArgument(fmt::format(
          "joint time mixture: expected observations without missing values, found a NaN or inf "
          "in observation {}",
          s));
    }
  }
  const auto gammas = PosteriorsOf(hmm, observations);
  const TimeStatistics ts = EstimateTimeStatistics(gammas, options);
  const Eigen::Index n = hmm.num_states();
  GaussianMixture m;
  m.priors.resize(n);
  Eigen::VectorXd z(d + 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = ts.occupancy(i);
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(d + 1);
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d + 1, d + 1);
    if (w > 0) {
      for (size_t s = 0; s < observations.size(); ++s) {
        const ConstFramesView& x = observations[s];
        for (Eigen::Index t = 0; t < x.rows(); ++t) {
          z(0) = TimeOf(t, x.rows(), options.axis);
          z.tail(d) = x.row(t).transpose();
          mean += gammas[s](t, i) * z;
        }
      }
      mean /= w;
      for (size_t s = 0; s < observations.size(); ++s) {
        const ConstFramesView& x = observations[s];
        for (Eigen::Index t = 0; t < x.rows(); ++t) {
          z(0) = TimeOf(t, x.rows(), options.axis);
          z.tail(d) = x.row(t).transpose();
          z -= mean;
          cov += gammas[s](t, i) * z * z.transpose();
        }
      }
      cov /= w;
    }
    cov(0, 0) += options.variance_floor;
    cov.diagonal().tail(d).array() += kOutputRidge;
    m.priors(i) = w > 0 ? 1.0 : 0.0;  // Equal priors, as seed 004 eq. 1.
    m.means.push_back(std::move(mean));
    m.covariances.push_back(std::move(cov));
  }
  return m;
}

}  // namespace apprentice::generate
