// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/emissions_discrete.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::models {
namespace {

constexpr double kTolerance = 1e-9;

// Rows of `p` are probability vectors; `what` names the matrix.
void CheckStochastic(const Eigen::MatrixXd& p, const std::string& what) {
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    double sum = 0.0;
    for (Eigen::Index m = 0; m < p.cols(); ++m) {
      const double v = p(i, m);
      if (!(v >= 0.0 && v <= 1.0)) {
        throw InvalidArgument(
            fmt::format("{} ({}, {}) is {}, expected a value in [0, 1]", what, i, m, v));
      }
      sum += v;
    }
    if (std::abs(sum - 1.0) > kTolerance) {
      throw InvalidArgument(fmt::format("{} row {} sums to {:.12g}, expected 1", what, i, sum));
    }
  }
}

// (counts + pseudo_count) / total per row; rows without data keep `old`.
Eigen::MatrixXd NormalisedCounts(const Eigen::MatrixXd& counts, const Eigen::MatrixXd& old,
                                 double pseudo_count) {
  if (!(pseudo_count >= 0.0 && std::isfinite(pseudo_count))) {
    throw InvalidArgument(fmt::format("pseudo count {}, expected a number ≥ 0", pseudo_count));
  }
  Eigen::MatrixXd p = old;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (!(counts.row(i).sum() > 0.0)) continue;  // No data: keep the row.
    const Eigen::RowVectorXd row = counts.row(i).array() + pseudo_count;
    p.row(i) = row / row.sum();
  }
  return p;
}

}  // namespace

// --------------------------------------------------------- product categorical

ProductCategoricalEmission::ProductCategoricalEmission(std::vector<Eigen::MatrixXd> probabilities)
    : probabilities_(std::move(probabilities)) {
  if (probabilities_.empty()) {
    throw InvalidArgument("product-categorical emission has no channels, expected at least one");
  }
  const Eigen::Index n = probabilities_.front().rows();
  for (size_t c = 0; c < probabilities_.size(); ++c) {
    const Eigen::MatrixXd& p = probabilities_[c];
    if (p.rows() != n || n < 1 || p.cols() < 1) {
      throw InvalidArgument(fmt::format(
          "channel {} of the product-categorical emission is {}×{}, expected {}×M with M ≥ 1", c,
          p.rows(), p.cols(), std::max<Eigen::Index>(n, 1)));
    }
    CheckStochastic(p, fmt::format("channel {} probability", c));
    log_tables_.emplace_back(p.transpose().array().log());
  }
}

void ProductCategoricalEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  const Eigen::Index n = num_states(), channels = num_channels();
  if (x.cols() != channels) {
    throw InvalidArgument(fmt::format("frames have {} channels, expected {}", x.cols(), channels));
  }
  out.setZero(x.rows(), n);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    double* o = out.row(t).data();
    for (Eigen::Index c = 0; c < channels; ++c) {
      const int32_t s = x(t, c);
      if (s == kMissing) continue;
      const auto& table = log_tables_[static_cast<size_t>(c)];
      if (s < 0 || s >= table.rows()) {
        throw InvalidArgument(fmt::format(
            "frame {} channel {} has symbol {}, expected a symbol in [0, {}) or -1 (missing)", t, c,
            s, table.rows()));
      }
      const double* row = table.row(s).data();
      for (Eigen::Index i = 0; i < n; ++i) o[i] += row[i];
    }
  }
}

ProductCategoricalEmission::Accumulator::Accumulator(const ProductCategoricalEmission& e)
    : weight_(Eigen::VectorXd::Zero(e.num_states())) {
  for (const auto& p : e.probabilities())
    counts_.push_back(Eigen::MatrixXd::Zero(p.rows(), p.cols()));
}

void ProductCategoricalEmission::Accumulator::Add(const Sequence& x,
                                                  const LogLikelihoodMatrix& gamma) {
  APPRENTICE_DEMAND(gamma.rows() == x.rows() &&
                    x.cols() == static_cast<Eigen::Index>(counts_.size()));
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    bool any = false;
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const int32_t s = x(t, c);
      if (s == kMissing) continue;
      APPRENTICE_DEMAND(s >= 0 && s < counts_[static_cast<size_t>(c)].cols());
      counts_[static_cast<size_t>(c)].col(s) += gamma.row(t).transpose();
      any = true;
    }
    if (any) weight_ += gamma.row(t).transpose();
  }
}

void ProductCategoricalEmission::Accumulator::Merge(const Accumulator& other) {
  weight_ += other.weight_;
  for (size_t c = 0; c < counts_.size(); ++c) counts_[c] += other.counts_[c];
}

ProductCategoricalEmission ProductCategoricalEmission::Maximize(
    const Accumulator& acc, const EmissionTrainingOptions& options) const {
  std::vector<Eigen::MatrixXd> p;
  p.reserve(probabilities_.size());
  for (size_t c = 0; c < probabilities_.size(); ++c) {
    p.push_back(NormalisedCounts(acc.counts()[c], probabilities_[c], options.pseudo_count));
  }
  return ProductCategoricalEmission(std::move(p));
}

ProductCategoricalEmission Concatenate(std::span<const ProductCategoricalEmission> parts) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  const ProductCategoricalEmission& first = parts.front();
  Eigen::Index n = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    bool same = parts[p].num_channels() == first.num_channels();
    for (Eigen::Index c = 0; same && c < first.num_channels(); ++c)
      same = parts[p].num_symbols(c) == first.num_symbols(c);
    if (!same) {
      throw InvalidArgument(fmt::format(
          "product-categorical emission {} has {} channels of other symbol counts than emission 0 "
          "({} channels), expected the same channels",
          p, parts[p].num_channels(), first.num_channels()));
    }
    n += parts[p].num_states();
  }
  std::vector<Eigen::MatrixXd> stacked;
  for (Eigen::Index c = 0; c < first.num_channels(); ++c) {
    Eigen::MatrixXd m(n, first.num_symbols(c));
    Eigen::Index row = 0;
    for (const auto& part : parts) {
      m.middleRows(row, part.num_states()) = part.probabilities()[static_cast<size_t>(c)];
      row += part.num_states();
    }
    stacked.push_back(std::move(m));
  }
  return ProductCategoricalEmission(std::move(stacked));
}

// -------------------------------------------------------- classifier posterior

ClassifierPosteriorEmission::ClassifierPosteriorEmission(Eigen::MatrixXd confusion, bool trainable)
    : confusion_(std::move(confusion)), trainable_(trainable) {
  if (confusion_.rows() < 1 || confusion_.cols() < 1) {
    throw InvalidArgument(
        fmt::format("classifier confusion matrix is {}×{}, expected N×C with N, C ≥ 1",
                    confusion_.rows(), confusion_.cols()));
  }
  CheckStochastic(confusion_, "confusion");
  log_class_state_ = confusion_.transpose().array().log();
}

void ClassifierPosteriorEmission::LogLikelihood(Sequence x, LogLikelihoodMatrix& out) const {
  out.resize(static_cast<Eigen::Index>(x.size()), num_states());
  for (size_t t = 0; t < x.size(); ++t) {
    const int32_t c = x[t];
    const auto row = static_cast<Eigen::Index>(t);
    if (c == kMissing) {
      out.row(row).setZero();
    } else if (c < 0 || c >= num_classes()) {
      throw InvalidArgument(
          fmt::format("frame {} has class {}, expected a class in [0, {}) or -1 (missing)", t, c,
                      num_classes()));
    } else {
      out.row(row) = log_class_state_.row(c);  // B(i, c) over the states i
    }
  }
}

ClassifierPosteriorEmission::Accumulator::Accumulator(const ClassifierPosteriorEmission& e)
    : counts_(Eigen::MatrixXd::Zero(e.num_states(), e.num_classes())) {}

void ClassifierPosteriorEmission::Accumulator::Add(Sequence x, const LogLikelihoodMatrix& gamma) {
  APPRENTICE_DEMAND(gamma.rows() == static_cast<Eigen::Index>(x.size()));
  for (size_t t = 0; t < x.size(); ++t) {
    if (x[t] == kMissing) continue;
    APPRENTICE_DEMAND(x[t] >= 0 && x[t] < counts_.cols());
    counts_.col(x[t]) += gamma.row(static_cast<Eigen::Index>(t)).transpose();
  }
}

void ClassifierPosteriorEmission::Accumulator::Merge(const Accumulator& other) {
  counts_ += other.counts_;
}

ClassifierPosteriorEmission ClassifierPosteriorEmission::Maximize(
    const Accumulator& acc, const EmissionTrainingOptions& options) const {
  if (!trainable_) return *this;  // seed 001 section 3.3: B known in advance, only A is learned.
  return ClassifierPosteriorEmission(
      NormalisedCounts(acc.counts(), confusion_, options.pseudo_count), true);
}

ClassifierPosteriorEmission Concatenate(std::span<const ClassifierPosteriorEmission> parts) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  Eigen::Index n = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (parts[p].num_classes() != parts.front().num_classes() ||
        parts[p].trainable() != parts.front().trainable()) {
      throw InvalidArgument(fmt::format(
          "classifier-posterior emission {} has {} classes ({}), expected {} classes ({}) like "
          "emission 0",
          p, parts[p].num_classes(), parts[p].trainable() ? "trainable" : "fixed",
          parts.front().num_classes(), parts.front().trainable() ? "trainable" : "fixed"));
    }
    n += parts[p].num_states();
  }
  Eigen::MatrixXd confusion(n, parts.front().num_classes());
  Eigen::Index row = 0;
  for (const auto& part : parts) {
    confusion.middleRows(row, part.num_states()) = part.confusion();
    row += part.num_states();
  }
  return ClassifierPosteriorEmission(std::move(confusion), parts.front().trainable());
}

// ----------------------------------------------------------- scaled posterior

ScaledPosteriorEmission::ScaledPosteriorEmission(std::vector<int32_t> state_classes,
                                                 Eigen::VectorXd priors, double weight,
                                                 double floor)
    : state_classes_(std::move(state_classes)),
      priors_(std::move(priors)),
      weight_(weight),
      floor_(floor) {
  if (!(weight_ > 0.0 && weight_ <= kMaxWeight)) {
    throw InvalidArgument(
        fmt::format("scaled-posterior weight {}, expected a number in (0, 1e9]", weight_));
  }
  if (!(floor_ >= 0.0 && floor_ < 1.0)) {
    throw InvalidArgument(
        fmt::format("scaled-posterior floor {}, expected a number in [0, 1)", floor_));
  }
  if (state_classes_.empty() || priors_.size() < 1) {
    throw InvalidArgument(fmt::format(
        "scaled-posterior emission has {} states and {} class priors, expected at least one each",
        state_classes_.size(), priors_.size()));
  }
  double sum = 0.0;
  for (Eigen::Index c = 0; c < priors_.size(); ++c) {
    if (!(priors_(c) > 0.0 && priors_(c) <= 1.0)) {
      throw InvalidArgument(
          fmt::format("prior of class {} is {}, expected a value in (0, 1]", c, priors_(c)));
    }
    sum += priors_(c);
  }
  if (std::abs(sum - 1.0) > kTolerance)
    throw InvalidArgument(fmt::format("class priors sum to {:.12g}, expected 1", sum));
  log_priors_.resize(num_states());
  for (size_t i = 0; i < state_classes_.size(); ++i) {
    const int32_t c = state_classes_[i];
    if (c < 0 || c >= num_classes()) {
      throw InvalidArgument(
          fmt::format("state {} has class {}, expected a class in [0, {})", i, c, num_classes()));
    }
    log_priors_(static_cast<Eigen::Index>(i)) = std::log(priors_(c));
  }
}

void ScaledPosteriorEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  const Eigen::Index n = num_states(), classes = num_classes();
  if (x.cols() != classes) {
    throw InvalidArgument(
        fmt::format("frames have {} class posteriors, expected {}", x.cols(), classes));
  }
  out.resize(x.rows(), n);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const double* q = x.row(t).data();
    bool missing = false;
    for (Eigen::Index c = 0; c < classes; ++c) {
      if (std::isnan(q[c])) {
        missing = true;
      } else if (!(q[c] >= 0.0 && q[c] <= 1.0)) {
        throw InvalidArgument(fmt::format(
            "frame {} has posterior {} for class {}, expected a value in [0, 1] or NaN (missing)",
            t, q[c], c));
      }
    }
    if (missing) {
      out.row(t).setZero();
      continue;
    }
    // Posterior / prior (the hybrid HMM/ANN scaled likelihood), weighted.
    for (Eigen::Index i = 0; i < n; ++i) {
      const double qi = std::max(q[state_classes_[static_cast<size_t>(i)]], floor_);
      out(t, i) = weight_ * (std::log(qi) - log_priors_(i));
    }
  }
}

ScaledPosteriorEmission::Accumulator::Accumulator(const ScaledPosteriorEmission& e)
    : weight_(Eigen::VectorXd::Zero(e.num_states())) {}

void ScaledPosteriorEmission::Accumulator::Add(const Sequence& x,
                                               const LogLikelihoodMatrix& gamma) {
  APPRENTICE_DEMAND(gamma.rows() == x.rows());
  weight_ += gamma.colwise().sum().transpose();
}

void ScaledPosteriorEmission::Accumulator::Merge(const Accumulator& other) {
  weight_ += other.weight_;
}

ScaledPosteriorEmission ScaledPosteriorEmission::Maximize(const Accumulator&,
                                                          const EmissionTrainingOptions&) const {
  return *this;
}

ScaledPosteriorEmission Concatenate(std::span<const ScaledPosteriorEmission> parts) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  std::vector<int32_t> classes;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (parts[p].priors() != parts.front().priors() ||
        parts[p].weight() != parts.front().weight() || parts[p].floor() != parts.front().floor()) {
      throw InvalidArgument(fmt::format(
          "scaled-posterior emission {} has other class priors, weight or floor than emission 0, "
          "expected the same classifier",
          p));
    }
    classes.insert(classes.end(), parts[p].state_classes().begin(), parts[p].state_classes().end());
  }
  return ScaledPosteriorEmission(std::move(classes), parts.front().priors(), parts.front().weight(),
                                 parts.front().floor());
}

}  // namespace apprentice::models
