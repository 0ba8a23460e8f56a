// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/emissions_full.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "apprentice/core/error.h"

namespace apprentice::models {
namespace {

const double kLog2Pi = std::log(2.0 * std::numbers::pi);

// Complete frames are processed in blocks of this many: each block's F x D
// matrix stays in cache across the N states (one long T x D block per state
// measured 4x slower at T = 10^5, D = 12).
constexpr size_t kBlockFrames = 512;

// Calls f(block) for consecutive blocks of at most kBlockFrames indices.
template <class F>
void ForBlocks(const std::vector<Eigen::Index>& frames, F&& f) {
  for (size_t begin = 0; begin < frames.size(); begin += kBlockFrames) {
    f(std::span<const Eigen::Index>(frames).subspan(begin,
                                                    std::min(kBlockFrames, frames.size() - begin)));
  }
}

// The frames of one sequence sorted by missingness: complete frames (solved
// as one matrix per state), frames sharing one pattern of missing dimensions
// (one sub-covariance factorisation per state and pattern), and frames with
// nothing observed. std::map keyed by the pattern keeps the order
// deterministic.
struct Pattern {
  std::vector<Eigen::Index> observed, missing, frames;
};
struct FramePartition {
  std::vector<Eigen::Index> complete, empty;
  std::vector<Pattern> partial;
};

FramePartition Partition(const ConstFramesView& x) {
  FramePartition p;
  const Eigen::Index dims = x.cols();
  std::map<std::string, size_t> index;
  std::string key(static_cast<size_t>(dims), '1');
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const double* frame = x.row(t).data();
    Eigen::Index observed = 0;
    for (Eigen::Index d = 0; d < dims; ++d) {
      const bool seen = !std::isnan(frame[d]);
      key[static_cast<size_t>(d)] = seen ? '1' : '0';
      observed += seen;
    }
    if (observed == dims) {
      p.complete.push_back(t);
    } else if (observed == 0) {
      p.empty.push_back(t);
    } else {
      auto [it, inserted] = index.try_emplace(key, p.partial.size());
      if (inserted) {
        Pattern pattern;
        for (Eigen::Index d = 0; d < dims; ++d) {
          (key[static_cast<size_t>(d)] == '1' ? pattern.observed : pattern.missing).push_back(d);
        }
        p.partial.push_back(std::move(pattern));
      }
      p.partial[it->second].frames.push_back(t);
    }
  }
  return p;
}

// Sigma restricted to rows `r` and columns `c`.
Eigen::MatrixXd Block(const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& r,
                      const std::vector<Eigen::Index>& c) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(r.size()), static_cast<Eigen::Index>(c.size()));
  for (size_t a = 0; a < r.size(); ++a) {
    for (size_t b = 0; b < c.size(); ++b) {
      out(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = m(r[a], c[b]);
    }
  }
  return out;
}

// The chosen frames' chosen dimensions, one frame per row (F x dims,
// column-major: each dimension's F values contiguous for the solves below).
Eigen::MatrixXd Gather(const ConstFramesView& x, std::span<const Eigen::Index> frames,
                       const std::vector<Eigen::Index>* dims) {
  const auto cols = dims ? static_cast<Eigen::Index>(dims->size()) : x.cols();
  Eigen::MatrixXd out(static_cast<Eigen::Index>(frames.size()), cols);
  for (Eigen::Index d = 0; d < cols; ++d) {
    const Eigen::Index source = dims ? (*dims)[static_cast<size_t>(d)] : d;
    double* col = out.col(d).data();
    for (size_t f = 0; f < frames.size(); ++f) col[f] = x(frames[f], source);
  }
  return out;
}

void CheckOptions(const EmissionTrainingOptions& options) {
  if (!(options.variance_floor > 0.0 && std::isfinite(options.variance_floor))) {
    throw InvalidArgument(
        fmt::format("variance floor {}, expected a positive number", options.variance_floor));
  }
  if (!(options.covariance_regularization >= 0.0 &&
        std::isfinite(options.covariance_regularization))) {
    throw InvalidArgument(fmt::format("covariance regularization {}, expected a number ≥ 0",
                                      options.covariance_regularization));
  }
}

// Shape, finiteness, symmetry and positive definiteness of one covariance;
// returns its lower Cholesky factor. `what` names it in messages.
Eigen::MatrixXd Factorise(const Eigen::MatrixXd& c, Eigen::Index dims, const std::string& what) {
  if (c.rows() != dims || c.cols() != dims) {
    throw InvalidArgument(fmt::format("covariance of {} is {}×{}, expected {}×{}", what, c.rows(),
                                      c.cols(), dims, dims));
  }
  for (Eigen::Index a = 0; a < dims; ++a) {
    for (Eigen::Index b = 0; b < dims; ++b) {
      if (!std::isfinite(c(a, b))) {
        throw InvalidArgument(
            fmt::format("covariance of {} has entry ({}, {}) = {}, expected a "
                        "finite number",
                        what, a, b, c(a, b)));
      }
    }
  }
  for (Eigen::Index a = 0; a < dims; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      const double scale = std::sqrt(std::abs(c(a, a) * c(b, b)));
      if (!(std::abs(c(a, b) - c(b, a)) <= GaussianFullEmission::kSymmetryTolerance * scale)) {
        throw InvalidArgument(fmt::format(
            "covariance of {} is not symmetric: ({}, {}) = {} but ({}, {}) = {}, expected equal",
            what, a, b, c(a, b), b, a, c(b, a)));
      }
    }
  }
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success || !(llt.matrixLLT().diagonal().minCoeff() > 0.0)) {
    throw InvalidArgument(fmt::format(
        "covariance of {} is not positive definite (its Cholesky factorisation fails), expected "
        "a symmetric positive-definite matrix",
        what));
  }
  return llt.matrixL();
}

// log_norm - 1/2 ||L^-^1 z_f||^2 for every row z_f of z (F x D), written to
// out(frames[f], col). One triangular solve with all F right-hand sides as a
// matrix, Z L^-^T (Z L^T = z solved on the right): with the frames as rows this
// runs as a blocked TRSM over contiguous columns, about 10x faster than the
// same solve with the frames as columns (D x F) for small D.
void AddQuadraticForms(const Eigen::MatrixXd& lower, Eigen::MatrixXd& z, double log_norm,
                       std::span<const Eigen::Index> frames, Eigen::Index col,
                       LogLikelihoodMatrix& out) {
  lower.transpose().triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(z);
  const Eigen::VectorXd q = z.rowwise().squaredNorm();
  for (size_t f = 0; f < frames.size(); ++f) {
    out(frames[f], col) = log_norm - 0.5 * q(static_cast<Eigen::Index>(f));
  }
}

}  // namespace

// ------------------------------------------------------------ gaussian (full)

GaussianFullEmission::GaussianFullEmission(Eigen::MatrixXd means,
                                           std::vector<Eigen::MatrixXd> covariances)
    : means_(std::move(means)), covariances_(std::move(covariances)) {
  const Eigen::Index n = means_.rows(), dims = means_.cols();
  if (n < 1 || dims < 1 || static_cast<Eigen::Index>(covariances_.size()) != n) {
    throw InvalidArgument(
        fmt::format("gaussian-full emission has means {}×{} and {} covariances, expected N×D "
                    "means (N, D ≥ 1) and N covariances",
                    n, dims, covariances_.size()));
  }
  cholesky_.reserve(static_cast<size_t>(n));
  log_norm_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index d = 0; d < dims; ++d) {
      if (!std::isfinite(means_(i, d))) {
        throw InvalidArgument(
            fmt::format("mean ({}, {}) is {}, expected a finite number", i, d, means_(i, d)));
      }
    }
    cholesky_.push_back(
        Factorise(covariances_[static_cast<size_t>(i)], dims, fmt::format("state {}", i)));
    log_norm_(i) = -0.5 * static_cast<double>(dims) * kLog2Pi -
                   cholesky_.back().diagonal().array().log().sum();
  }
}

void GaussianFullEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  const Eigen::Index n = num_states(), dims = num_dimensions();
  if (x.cols() != dims) {
    throw InvalidArgument(fmt::format("frames have {} dimensions, expected {}", x.cols(), dims));
  }
  out.resize(x.rows(), n);
  const FramePartition p = Partition(x);
  for (Eigen::Index t : p.empty) out.row(t).setZero();
  // Complete frames: one triangular solve with T_c right-hand sides per
  // state (a blocked matrix operation rather than T_c vector solves).
  ForBlocks(p.complete, [&](std::span<const Eigen::Index> block) {
    const Eigen::MatrixXd frames = Gather(x, block, nullptr);
    Eigen::MatrixXd z;
    for (Eigen::Index i = 0; i < n; ++i) {
      z = frames.rowwise() - means_.row(i);
      AddQuadraticForms(cholesky_[static_cast<size_t>(i)], z, log_norm_(i), block, i, out);
    }
  });
  // Partially observed frames: the marginal N(x_o; mu_o, Sigma_oo), factorised
  // once per pattern and state.
  for (const Pattern& pattern : p.partial) {
    const Eigen::MatrixXd frames = Gather(x, pattern.frames, &pattern.observed);
    const auto observed = static_cast<Eigen::Index>(pattern.observed.size());
    Eigen::MatrixXd z;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::MatrixXd sub =
          Block(covariances_[static_cast<size_t>(i)], pattern.observed, pattern.observed);
      Eigen::LLT<Eigen::MatrixXd> llt(sub);
      if (llt.info() != Eigen::Success || !(llt.matrixLLT().diagonal().minCoeff() > 0.0)) {
        throw InvalidArgument(fmt::format(
            "covariance of state {} restricted to the observed dimensions is not numerically "
            "positive definite",
            i));
      }
      Eigen::RowVectorXd mu(observed);
      for (Eigen::Index d = 0; d < observed; ++d)
        mu(d) = means_(i, pattern.observed[static_cast<size_t>(d)]);
      z = frames.rowwise() - mu;
      const Eigen::MatrixXd lower = llt.matrixL();
      const double norm =
          -0.5 * static_cast<double>(observed) * kLog2Pi - lower.diagonal().array().log().sum();
      AddQuadraticForms(lower, z, norm, pattern.frames, i, out);
    }
  }
}

GaussianFullEmission::Accumulator::Accumulator(const GaussianFullEmission& e)
    : emission_(&e),
      weight_(Eigen::VectorXd::Zero(e.num_states())),
      sum_(Eigen::MatrixXd::Zero(e.num_states(), e.num_dimensions())),
      scatter_(static_cast<size_t>(e.num_states()),
               Eigen::MatrixXd::Zero(e.num_dimensions(), e.num_dimensions())) {}

void GaussianFullEmission::Accumulator::Add(const Sequence& x, const LogLikelihoodMatrix& gamma) {
  const GaussianFullEmission& e = *emission_;
  const Eigen::Index n = e.num_states(), dims = e.num_dimensions();
  if (x.cols() != dims) {
    throw InvalidArgument(fmt::format("frames have {} dimensions, expected {}", x.cols(), dims));
  }
  APPRENTICE_DEMAND(gamma.rows() == x.rows() && gamma.cols() == n);
  const FramePartition p = Partition(x);
  // Adds the centred frames z (F x D, one per row) weighted by gamma of `frames`
  // for state i. Sigmagammaz and Sigmagammazz^T as matrix products: one GEMM per state, not
  // F rank-1 updates.
  Eigen::MatrixXd weighted;
  auto add = [&](Eigen::Index i, const Eigen::MatrixXd& z, std::span<const Eigen::Index> frames,
                 const Eigen::MatrixXd* conditional, const Pattern* pattern) {
    Eigen::VectorXd g(static_cast<Eigen::Index>(frames.size()));
    for (size_t f = 0; f < frames.size(); ++f)
      g(static_cast<Eigen::Index>(f)) = gamma(frames[f], i);
    const double total = g.sum();
    if (!(total > 0.0)) return;
    weight_(i) += total;
    sum_.row(i).noalias() += g.transpose() * z;
    weighted = g.asDiagonal() * z;
    scatter_[static_cast<size_t>(i)].noalias() += weighted.transpose() * z;
    if (conditional != nullptr) {
      // + Sigmagamma * Cov[x_m | x_o] in the missing block.
      Eigen::MatrixXd& s = scatter_[static_cast<size_t>(i)];
      for (size_t a = 0; a < pattern->missing.size(); ++a) {
        for (size_t b = 0; b < pattern->missing.size(); ++b) {
          s(pattern->missing[a], pattern->missing[b]) +=
              total * (*conditional)(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
        }
      }
    }
  };
  ForBlocks(p.complete, [&](std::span<const Eigen::Index> block) {
    const Eigen::MatrixXd frames = Gather(x, block, nullptr);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::MatrixXd z = frames.rowwise() - e.means_.row(i);
      add(i, z, block, nullptr, nullptr);
    }
  });
  for (const Pattern& pattern : p.partial) {
    const Eigen::MatrixXd observed = Gather(x, pattern.frames, &pattern.observed);
    const auto frames = static_cast<Eigen::Index>(pattern.frames.size());
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::MatrixXd& sigma = e.covariances_[static_cast<size_t>(i)];
      Eigen::LLT<Eigen::MatrixXd> llt(Block(sigma, pattern.observed, pattern.observed));
      APPRENTICE_DEMAND(llt.info() == Eigen::Success);  // LogLikelihood factorised it first.
      const Eigen::MatrixXd sigma_om = Block(sigma, pattern.observed, pattern.missing);
      // K^T = Sigma_oo^-^1 Sigma_om by two triangular solves (the regression of x_m on x_o).
      const Eigen::MatrixXd gain_t = llt.solve(sigma_om);
      const Eigen::MatrixXd conditional =
          Block(sigma, pattern.missing, pattern.missing) - sigma_om.transpose() * gain_t;
      Eigen::MatrixXd z_o = observed;  // F x |o|
      for (size_t d = 0; d < pattern.observed.size(); ++d)
        z_o.col(static_cast<Eigen::Index>(d)).array() -= e.means_(i, pattern.observed[d]);
      const Eigen::MatrixXd z_m = z_o * gain_t;  // rows: (E[x_m | x_o] - mu_m)^T
      Eigen::MatrixXd z(frames, dims);
      for (size_t d = 0; d < pattern.observed.size(); ++d)
        z.col(pattern.observed[d]) = z_o.col(static_cast<Eigen::Index>(d));
      for (size_t d = 0; d < pattern.missing.size(); ++d)
        z.col(pattern.missing[d]) = z_m.col(static_cast<Eigen::Index>(d));
      add(i, z, pattern.frames, &conditional, &pattern);
    }
  }
}

void GaussianFullEmission::Accumulator::Merge(const Accumulator& other) {
  APPRENTICE_DEMAND(other.weight_.size() == weight_.size() && other.sum_.cols() == sum_.cols());
  weight_ += other.weight_;
  sum_ += other.sum_;
  for (size_t i = 0; i < scatter_.size(); ++i) scatter_[i] += other.scatter_[i];
  if (other.emission_ == emission_ || other.emission_->means_ == emission_->means_) return;
  // Statistics of another emission (stepwise online EM merges those of successive
  // models): re-centre them from its means mu_o onto ours mu. With z = x - mu_o
  // and d = mu_o - mu: Sigma gamma (z + d) = S + W d and
  // Sigma gamma (z + d)(z + d)^T = Q + S d^T + d S^T + W d d^T.
  for (Eigen::Index i = 0; i < weight_.size(); ++i) {
    const Eigen::RowVectorXd d = other.emission_->means_.row(i) - emission_->means_.row(i);
    const Eigen::RowVectorXd s = other.sum_.row(i);
    const double w = other.weight_(i);
    sum_.row(i) += w * d;
    scatter_[static_cast<size_t>(i)] +=
        s.transpose() * d + d.transpose() * s + w * d.transpose() * d;
  }
}

GaussianFullEmission GaussianFullEmission::Maximize(const Accumulator& acc,
                                                    const EmissionTrainingOptions& options) const {
  CheckOptions(options);
  APPRENTICE_DEMAND(acc.weight_.size() == num_states() && acc.sum_.cols() == num_dimensions());
  Eigen::MatrixXd mu = means_;
  std::vector<Eigen::MatrixXd> sigma = covariances_;
  for (Eigen::Index i = 0; i < num_states(); ++i) {
    const double w = acc.weight_(i);
    if (!(w > 0.0)) continue;  // No data: keep the previous parameters.
    // Statistics are centred on the old mean mu_0: with delta = Sigmagamma(x - mu_0)/Sigmagamma,
    // mu = mu_0 + delta and Sigma = Sigmagamma(x - mu_0)(x - mu_0)^T/Sigmagamma - deltadelta^T.
    const Eigen::VectorXd delta = acc.sum_.row(i).transpose() / w;
    Eigen::MatrixXd s = acc.scatter_[static_cast<size_t>(i)] / w - delta * delta.transpose();
    s = 0.5 * (s + s.transpose()).eval();
    s.diagonal().array() += options.covariance_regularization;
    // Eigenvalues below the floor (collinear data, a constant dimension, fewer
    // frames than dimensions) are raised to it. This is the maximiser of the
    // expected log-likelihood over covariances whose eigenvalues are all >= the
    // floor (so EM stays monotone), and it floors the diagonal too: every
    // diagonal entry is >= the smallest eigenvalue.
    // A weight so small that the sums overflow counts as no data.
    if (!delta.allFinite() || !s.allFinite()) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s);
    if (eig.info() != Eigen::Success) continue;
    if (eig.eigenvalues().minCoeff() < options.variance_floor) {
      const Eigen::VectorXd clipped = eig.eigenvalues().cwiseMax(options.variance_floor);
      s = eig.eigenvectors() * clipped.asDiagonal() * eig.eigenvectors().transpose();
      s = 0.5 * (s + s.transpose()).eval();
    }
    // With a floor tiny next to the largest variance, rounding can still
    // defeat Cholesky; add floor-sized ridges (growing tenfold) until it
    // factorises.
    double ridge = options.variance_floor;
    for (int attempt = 0; attempt < 64; ++attempt) {
      Eigen::LLT<Eigen::MatrixXd> llt(s);
      if (llt.info() == Eigen::Success && llt.matrixLLT().diagonal().minCoeff() > 0.0) break;
      s.diagonal().array() += ridge;
      ridge *= 10.0;
    }
    mu.row(i) = acc.emission_->means_.row(i) + delta.transpose();
    sigma[static_cast<size_t>(i)] = std::move(s);
  }
  return GaussianFullEmission(std::move(mu), std::move(sigma));
}

GaussianFullEmission Concatenate(std::span<const GaussianFullEmission> parts) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  const Eigen::Index dims = parts.front().num_dimensions();
  Eigen::Index n = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (parts[p].num_dimensions() != dims) {
      throw InvalidArgument(fmt::format(
          "gaussian-full emission {} has {} dimensions, expected {} (those of emission 0)", p,
          parts[p].num_dimensions(), dims));
    }
    n += parts[p].num_states();
  }
  Eigen::MatrixXd means(n, dims);
  std::vector<Eigen::MatrixXd> covariances;
  covariances.reserve(static_cast<size_t>(n));
  Eigen::Index row = 0;
  for (const auto& part : parts) {
    means.middleRows(row, part.num_states()) = part.means();
    row += part.num_states();
    covariances.insert(covariances.end(), part.covariances().begin(), part.covariances().end());
  }
  return GaussianFullEmission(std::move(means), std::move(covariances));
}

// ------------------------------------------------- gaussian mixture (full)

namespace {

GaussianFullEmission StackComponents(
    const Eigen::MatrixXd& weights,
    const std::vector<GaussianMixtureFullEmission::ComponentMatrix>& means,
    const std::vector<std::vector<Eigen::MatrixXd>>& covariances) {
  const Eigen::Index n = weights.rows(), k = weights.cols();
  if (n < 1 || k < 1 || static_cast<Eigen::Index>(means.size()) != n ||
      static_cast<Eigen::Index>(covariances.size()) != n) {
    throw InvalidArgument(fmt::format(
        "gaussian mixture has weights {}×{}, {} mean matrices and {} covariance lists, expected "
        "N×K weights (N, K ≥ 1) and N of each",
        n, k, means.size(), covariances.size()));
  }
  const Eigen::Index dims = means.front().cols();
  Eigen::MatrixXd stacked(n * k, std::max<Eigen::Index>(dims, 0));
  std::vector<Eigen::MatrixXd> stacked_cov;
  stacked_cov.reserve(static_cast<size_t>(n * k));
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& m = means[static_cast<size_t>(i)];
    const auto& c = covariances[static_cast<size_t>(i)];
    if (dims < 1 || m.rows() != k || m.cols() != dims || static_cast<Eigen::Index>(c.size()) != k) {
      throw InvalidArgument(
          fmt::format("state {} has means {}×{} and {} covariances, expected {}×{} means (D ≥ 1) "
                      "and {} covariances",
                      i, m.rows(), m.cols(), c.size(), k, std::max<Eigen::Index>(dims, 1), k));
    }
    double sum = 0.0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double w = weights(i, j);
      if (!(w >= 0.0 && w <= 1.0)) {
        throw InvalidArgument(fmt::format("weight ({}, {}) is {}, expected [0, 1]", i, j, w));
      }
      sum += w;
      for (Eigen::Index d = 0; d < dims; ++d) {
        if (!std::isfinite(m(j, d)))
          throw InvalidArgument(fmt::format("mean ({}, {}, {}) is not finite", i, j, d));
      }
      stacked.row(i * k + j) = m.row(j);
      const Eigen::MatrixXd& cov = c[static_cast<size_t>(j)];
      // Checked here to name state and component rather than a stacked index.
      Factorise(cov, dims, fmt::format("state {} component {}", i, j));
      stacked_cov.push_back(cov);
    }
    if (std::abs(sum - 1.0) > 1e-9)
      throw InvalidArgument(fmt::format("weights of state {} sum to {:.12g}, expected 1", i, sum));
  }
  return GaussianFullEmission(std::move(stacked), std::move(stacked_cov));
}

}  // namespace

GaussianMixtureFullEmission::GaussianMixtureFullEmission(
    Eigen::MatrixXd weights, std::vector<ComponentMatrix> means,
    std::vector<std::vector<Eigen::MatrixXd>> covariances)
    : weights_(std::move(weights)),
      means_(std::move(means)),
      covariances_(std::move(covariances)),
      components_(StackComponents(weights_, means_, covariances_)) {
  const Eigen::Index n = num_states(), k = num_components();
  log_weights_.resize(n * k);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) log_weights_(i * k + j) = std::log(weights_(i, j));
  }
}

void GaussianMixtureFullEmission::ComponentLogLikelihoods(const Sequence& x,
                                                          LogLikelihoodMatrix& out) const {
  components_.LogLikelihood(x, out);
  // An all-missing frame gives 0 for every component, so the weights sum to
  // likelihood 1 there, as marginalisation requires.
  out.rowwise() += log_weights_.transpose();
}

namespace {

// log Sigma_k exp(l_k) over each state's K columns, shifted by the maximum.
void LogSumExpPerState(const LogLikelihoodMatrix& components, Eigen::Index k,
                       LogLikelihoodMatrix& out) {
  const Eigen::Index n = components.cols() / k;
  out.resize(components.rows(), n);
  for (Eigen::Index t = 0; t < components.rows(); ++t) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto l = components.row(t).segment(i * k, k);
      const double m = l.maxCoeff();
      out(t, i) = m == -std::numeric_limits<double>::infinity()
                      ? m
                      : m + std::log((l.array() - m).exp().sum());
    }
  }
}

}  // namespace

void GaussianMixtureFullEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  LogLikelihoodMatrix components;
  ComponentLogLikelihoods(x, components);
  LogSumExpPerState(components, num_components(), out);
}

GaussianMixtureFullEmission::Accumulator::Accumulator(const GaussianMixtureFullEmission& e)
    : emission_(&e),
      component_weight_(Eigen::MatrixXd::Zero(e.num_states(), e.num_components())),
      components_(e.components_) {}

void GaussianMixtureFullEmission::Accumulator::Add(const Sequence& x,
                                                   const LogLikelihoodMatrix& gamma) {
  const Eigen::Index n = emission_->num_states(), k = emission_->num_components();
  emission_->ComponentLogLikelihoods(x, scratch_);
  APPRENTICE_DEMAND(gamma.rows() == x.rows() && gamma.cols() == n);
  responsibilities_.setZero(x.rows(), n * k);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    bool any = false;
    for (Eigen::Index d = 0; d < x.cols(); ++d) any = any || !std::isnan(x(t, d));
    if (!any) continue;  // No information about the components (likelihood 1).
    for (Eigen::Index i = 0; i < n; ++i) {
      const double g = gamma(t, i);
      if (g == 0.0) continue;
      const auto l = scratch_.row(t).segment(i * k, k);
      const double m = l.maxCoeff();
      if (m == -std::numeric_limits<double>::infinity()) continue;
      const Eigen::ArrayXd r = (l.array() - m).exp();
      const double total = r.sum();
      for (Eigen::Index j = 0; j < k; ++j) {
        const double w = g * r(j) / total;
        responsibilities_(t, i * k + j) = w;
        component_weight_(i, j) += w;
      }
    }
  }
  components_.Add(x, responsibilities_);
}

void GaussianMixtureFullEmission::Accumulator::Merge(const Accumulator& other) {
  component_weight_ += other.component_weight_;
  components_.Merge(other.components_);
}

GaussianMixtureFullEmission GaussianMixtureFullEmission::Maximize(
    const Accumulator& acc, const EmissionTrainingOptions& options) const {
  CheckOptions(options);
  const Eigen::Index n = num_states(), k = num_components();
  Eigen::MatrixXd w = weights_;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double total = acc.component_weight_.row(i).sum();
    if (total > 0.0) w.row(i) = acc.component_weight_.row(i) / total;
  }
  const GaussianFullEmission stacked = components_.Maximize(acc.components_, options);
  std::vector<ComponentMatrix> mu = means_;
  std::vector<std::vector<Eigen::MatrixXd>> sigma = covariances_;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) {
      mu[static_cast<size_t>(i)].row(j) = stacked.means().row(i * k + j);
      sigma[static_cast<size_t>(i)][static_cast<size_t>(j)] =
          stacked.covariances()[static_cast<size_t>(i * k + j)];
    }
  }
  return GaussianMixtureFullEmission(std::move(w), std::move(mu), std::move(sigma));
}

GaussianMixtureFullEmission Concatenate(std::span<const GaussianMixtureFullEmission> parts) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  const Eigen::Index k = parts.front().num_components(), dims = parts.front().num_dimensions();
  Eigen::Index n = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (parts[p].num_components() != k || parts[p].num_dimensions() != dims) {
      throw InvalidArgument(fmt::format(
          "gmm-full emission {} has {} components over {} dimensions, expected {} over {} (those "
          "of emission 0)",
          p, parts[p].num_components(), parts[p].num_dimensions(), k, dims));
    }
    n += parts[p].num_states();
  }
  Eigen::MatrixXd weights(n, k);
  std::vector<GaussianMixtureFullEmission::ComponentMatrix> means;
  std::vector<std::vector<Eigen::MatrixXd>> covariances;
  Eigen::Index row = 0;
  for (const auto& part : parts) {
    weights.middleRows(row, part.num_states()) = part.weights();
    row += part.num_states();
    means.insert(means.end(), part.means().begin(), part.means().end());
    covariances.insert(covariances.end(), part.covariances().begin(), part.covariances().end());
  }
  return GaussianMixtureFullEmission(std::move(weights), std::move(means), std::move(covariances));
}

}  // namespace apprentice::models
