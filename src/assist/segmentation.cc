// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/segmentation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr int64_t kMaxRunLengthLimit = 1000000;
constexpr double kMaxScaledValue = 1e100;

double LogSumExp(const std::vector<double>& values) {
  const double top = *std::max_element(values.begin(), values.end());
  double sum = 0;
  for (const double v : values) sum += std::exp(v - top);
  return top + std::log(sum);
}

void RequirePositive(double value, const char* member) {
  if (!std::isfinite(value) || value <= 0) {
    throw InvalidArgument(fmt::format(
        "ChangePointOptions::{}: expected a finite value > 0, found {}", member, value));
  }
}

}  // namespace

void ChangePointOptions::Validate(Eigen::Index dimensions) const {
  if (dimensions < 1) {
    throw InvalidArgument(fmt::format(
        "OnlineChangePointDetector: expected at least 1 dimension, found {}", dimensions));
  }
  if (!std::isfinite(expected_run_length) || expected_run_length <= 1) {
    throw InvalidArgument(fmt::format(
        "ChangePointOptions::expected_run_length: expected a finite value > 1 frame, found {}",
        expected_run_length));
  }
  if (scale.size() != 0) {
    if (scale.size() != dimensions) {
      throw InvalidArgument(
          fmt::format("ChangePointOptions::scale: expected {} values (or none), found {}",
                      dimensions, scale.size()));
    }
    for (Eigen::Index d = 0; d < scale.size(); ++d) {
      if (!std::isfinite(scale(d)) || scale(d) <= 0) {
        throw InvalidArgument(fmt::format(
            "ChangePointOptions::scale({}): expected a finite value > 0, found {}", d, scale(d)));
      }
    }
  }
  RequirePositive(kappa0, "kappa0");
  RequirePositive(alpha0, "alpha0");
  RequirePositive(beta0, "beta0");
  if (!(prune_below >= 0 && prune_below <= 0.01)) {
    throw InvalidArgument(fmt::format(
        "ChangePointOptions::prune_below: expected a value in [0, 0.01], found {}", prune_below));
  }
  if (max_run_length < 1 || max_run_length > kMaxRunLengthLimit) {
    throw InvalidArgument(fmt::format(
        "ChangePointOptions::max_run_length: expected a value in [1, {}] frames, found {}",
        kMaxRunLengthLimit, max_run_length));
  }
  if (min_segment_frames < 1) {
    throw InvalidArgument(
        fmt::format("ChangePointOptions::min_segment_frames: expected at least 1 frame, found {}",
                    min_segment_frames));
  }
  if (!(confirm_probability > 0 && confirm_probability < 1)) {
    throw InvalidArgument(
        fmt::format("ChangePointOptions::confirm_probability: expected a value in (0, 1), found {}",
                    confirm_probability));
  }
  if (confirm_frames < 1) {
    throw InvalidArgument(fmt::format(
        "ChangePointOptions::confirm_frames: expected at least 1 frame, found {}", confirm_frames));
  }
}

OnlineChangePointDetector::OnlineChangePointDetector(Eigen::Index dimensions,
                                                     ChangePointOptions options)
    : dims_(dimensions), options_(std::move(options)) {
  options_.Validate(dimensions);
  inv_scale_ = options_.scale.size() == 0 ? Eigen::VectorXd::Ones(dims_)
                                          : options_.scale.cwiseInverse().eval();
  log_hazard_ = -std::log(options_.expected_run_length);
  log_survival_ = std::log1p(-1.0 / options_.expected_run_length);
  Reset();
}

void OnlineChangePointDetector::Reset() {
  // mu0_ is set by the next frame, the first.
  frames_ = last_start_ = streak_ = 0;
  run_.clear();
  n_.clear();
  log_post_.clear();
  stats_.clear();
}

std::optional<int64_t> OnlineChangePointDetector::Push(
    const Eigen::Ref<const Eigen::VectorXd>& frame) {
  if (frame.size() != dims_) {
    throw InvalidArgument(
        fmt::format("OnlineChangePointDetector::Push: frame {}: expected {} values, found {}",
                    frames_, dims_, frame.size()));
  }
  const Eigen::VectorXd y = frame.cwiseProduct(inv_scale_);
  for (Eigen::Index d = 0; d < dims_; ++d) {
    // Squared differences of scaled values must stay finite in the updates.
    if (!(std::abs(y(d)) <= kMaxScaledValue)) {
      throw InvalidArgument(fmt::format(
          "OnlineChangePointDetector::Push: frame {}, dimension {}: expected a finite value "
          "with |value / scale| <= {:g}, found {}",
          frames_, d, kMaxScaledValue, frame(d)));
    }
  }
  if (frames_ == 0) mu0_ = y;
  const auto dims = static_cast<size_t>(dims_);
  const double k0 = options_.kappa0, a0 = options_.alpha0;

  // Murphy 2007 eqs. 85-89 per dimension: kappa_n = kappa0 + n,
  // alpha_n = alpha0 + n/2, mu_{n+1} = (kappa_n mu_n + y) / (kappa_n + 1),
  // beta_{n+1} = beta_n + kappa_n (y - mu_n)^2 / (2 (kappa_n + 1)). The
  // Student-t predictive (eq. 100) in terms of the updated beta is
  //   log p(y) = lgamma(a + 1/2) - lgamma(a) - log(2 pi (k + 1) / k) / 2
  //              + a log beta_n - (a + 1/2) log beta_{n+1},
  // one logarithm per dimension; it returns log p(y) and updates in place.
  const auto stride = 3 * dims;
  auto update = [&](int64_t n, double* mean) {
    double* beta = mean + dims;
    double* log_beta = beta + dims;
    const double kappa = k0 + static_cast<double>(n);
    const double alpha = a0 + 0.5 * static_cast<double>(n);
    double sum = 0;
    for (size_t d = 0; d < dims; ++d) {
      const double diff = y(static_cast<Eigen::Index>(d)) - mean[d];
      const double next_beta = beta[d] + kappa * diff * diff / (2 * (kappa + 1));
      const double next_log_beta = std::log(next_beta);
      sum += alpha * log_beta[d] - (alpha + 0.5) * next_log_beta;
      mean[d] += diff / (kappa + 1);
      beta[d] = next_beta;
      log_beta[d] = next_log_beta;
    }
    return sum +
           static_cast<double>(dims) * (std::lgamma(alpha + 0.5) - std::lgamma(alpha) -
                                        0.5 * std::log(2 * std::numbers::pi * (kappa + 1) / kappa));
  };

  // Growth (Adams and MacKay eq. 3): P(r_t = r + 1, x_t | x_1..t-1) =
  // P(r_t-1 = r | x_1..t-1) (1 - H) p(x_t | run r). Log space throughout, so
  // the normalised posterior never underflows however long the stream.
  const size_t count = run_.size();
  for (size_t h = 0; h < count; ++h) {
    log_post_[h] += log_survival_ + update(n_[h], &stats_[h * stride]);
    ++run_[h];
    ++n_[h];
  }
  // Change point (eq. 4): sum_r P(r_t-1 = r | .) H p(x_t | prior) = H p(x_t |
  // prior), the old posterior summing to 1. The new run's first frame is
  // predicted by the prior itself, so the recursion is the exact posterior
  // of the product-partition model (tests/assist/segmentation_test.cc).
  stats_.insert(stats_.end(), mu0_.data(), mu0_.data() + dims_);
  stats_.insert(stats_.end(), dims, options_.beta0);
  stats_.insert(stats_.end(), dims, std::log(options_.beta0));
  const double log_prior_predictive = update(0, &stats_[count * stride]);
  log_post_.push_back(count == 0 ? 0.0 : log_hazard_ + log_prior_predictive);
  run_.push_back(0);
  n_.push_back(1);
  ++frames_;

  Saturate();
  Prune();
  return Decide();
}

void OnlineChangePointDetector::Saturate() {
  // Runs grow by one a frame, so only the oldest can pass the cap; it is
  // lumped with the run at the cap, keeping the statistics of the heavier.
  if (run_.front() <= options_.max_run_length) return;
  if (run_.size() < 2 || run_[1] != options_.max_run_length) {
    run_.front() = options_.max_run_length;
    return;
  }
  const auto stride = 3 * static_cast<std::ptrdiff_t>(dims_);
  const double top = std::max(log_post_[0], log_post_[1]);
  const double merged = top + std::log(std::exp(log_post_[0] - top) + std::exp(log_post_[1] - top));
  if (log_post_[0] > log_post_[1]) {
    n_[1] = n_[0];
    std::copy_n(stats_.begin(), stride, stats_.begin() + stride);
  }
  log_post_[1] = merged;
  run_.erase(run_.begin());
  n_.erase(n_.begin());
  log_post_.erase(log_post_.begin());
  stats_.erase(stats_.begin(), stats_.begin() + stride);
}

void OnlineChangePointDetector::Prune() {
  // Normalise, drop the hypotheses below prune_below (never the most
  // probable one), renormalise. Every kept hypothesis holds at least
  // prune_below of the mass, so at most 1 / prune_below survive, besides the
  // cap max_run_length + 1; in practice a handful (docs/assist.md).
  const double evidence = LogSumExp(log_post_);
  for (double& v : log_post_) v -= evidence;
  const double log_floor = options_.prune_below > 0 ? std::log(options_.prune_below)
                                                    : -std::numeric_limits<double>::infinity();
  const auto best =
      static_cast<size_t>(std::max_element(log_post_.begin(), log_post_.end()) - log_post_.begin());
  const auto stride = 3 * static_cast<size_t>(dims_);
  size_t kept = 0;
  for (size_t h = 0; h < run_.size(); ++h) {
    if (h != best && !(log_post_[h] >= log_floor)) continue;
    if (kept != h) {
      run_[kept] = run_[h];
      n_[kept] = n_[h];
      log_post_[kept] = log_post_[h];
      std::copy_n(stats_.begin() + h * stride, stride, stats_.begin() + kept * stride);
    }
    ++kept;
  }
  if (kept == run_.size()) return;
  run_.resize(kept);
  n_.resize(kept);
  log_post_.resize(kept);
  stats_.resize(kept * stride);
  const double remaining = LogSumExp(log_post_);
  for (double& v : log_post_) v -= remaining;
}

std::optional<int64_t> OnlineChangePointDetector::Decide() {
  // A segment starting at c >= last_start_ + min_segment_frames has run
  // length r = t - c at frame t; saturated runs began at an unknown frame
  // at least max_run_length ago and never count.
  const int64_t t = frames_ - 1;
  const int64_t limit =
      std::min(t - last_start_ - options_.min_segment_frames, options_.max_run_length - 1);
  double mass = 0;
  double best_log_post = -std::numeric_limits<double>::infinity();
  int64_t best_run = 0;
  for (size_t h = 0; h < run_.size(); ++h) {
    if (run_[h] > limit) continue;
    mass += std::exp(log_post_[h]);
    if (log_post_[h] > best_log_post) {
      best_log_post = log_post_[h];
      best_run = run_[h];
    }
  }
  streak_ = mass >= options_.confirm_probability ? streak_ + 1 : 0;
  if (streak_ < options_.confirm_frames) return std::nullopt;
  streak_ = 0;
  last_start_ = t - best_run;
  return last_start_;
}

Eigen::VectorXd OnlineChangePointDetector::RunLengthPosterior() const {
  if (run_.empty()) return {};
  Eigen::VectorXd posterior = Eigen::VectorXd::Zero(run_.front() + 1);
  for (size_t h = 0; h < run_.size(); ++h) posterior(run_[h]) = std::exp(log_post_[h]);
  return posterior;
}

int64_t OnlineChangePointDetector::MapRunLength() const {
  if (run_.empty()) return 0;
  return run_[static_cast<size_t>(std::max_element(log_post_.begin(), log_post_.end()) -
                                  log_post_.begin())];
}

std::vector<int64_t> DetectChangePoints(ConstFramesView frames, const ChangePointOptions& options) {
  OnlineChangePointDetector detector(frames.cols(), options);
  std::vector<int64_t> starts;
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    if (auto start = detector.Push(frames.row(t).transpose())) starts.push_back(*start);
  }
  return starts;
}

}  // namespace apprentice::assist
