// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/emissions.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "lanes.h"

namespace apprentice::models {
// ---------------------------------------------------------------- categorical

CategoricalEmission::CategoricalEmission(Eigen::MatrixXd probabilities)
    : probabilities_(std::move(probabilities)) {
  if (probabilities_.rows() < 1 || probabilities_.cols() < 1) {
    throw InvalidArgument(fmt::format("categorical emission is {}×{}, expected N×M with N, M ≥ 1",
                                      probabilities_.rows(), probabilities_.cols()));
  }
  for (Eigen::Index i = 0; i < probabilities_.rows(); ++i) {
    double sum = 0.0;
    for (Eigen::Index m = 0; m < probabilities_.cols(); ++m) {
      const double p = probabilities_(i, m);
      if (!(p >= 0.0 && p <= 1.0)) {
        throw InvalidArgument(fmt::format(
            "emission probability ({}, {}) is {}, expected a value in [0, 1]", i, m, p));
      }
      sum += p;
    }
    if (std::abs(sum - 1.0) > 1e-9) {
      throw InvalidArgument(fmt::format("emission row {} sums to {:.12g}, expected 1", i, sum));
    }
  }
  log_symbol_state_ = probabilities_.transpose().array().log();
}

namespace {

// Row t of `out` = row x_t of a symbol-major table (M rows of n values), or
// `missing` everywhere for a missing frame.
void GatherBySymbol(std::span<const int32_t> x, const double* table, Eigen::Index n,
                    Eigen::Index symbols, double missing, LogLikelihoodMatrix& out) {
  out.resize(static_cast<Eigen::Index>(x.size()), n);
  for (size_t t = 0; t < x.size(); ++t) {
    const int32_t s = x[t];
    double* row = out.row(static_cast<Eigen::Index>(t)).data();
    if (s == CategoricalEmission::kMissing) {
      std::fill_n(row, n, missing);
    } else if (s < 0 || s >= symbols) {
      throw InvalidArgument(fmt::format(
          "frame {} has symbol {}, expected a symbol in [0, {}) or -1 (missing)", t, s, symbols));
    } else {
      std::copy_n(table + static_cast<Eigen::Index>(s) * n, n, row);
    }
  }
}

}  // namespace

void CategoricalEmission::LogLikelihood(Sequence x, LogLikelihoodMatrix& out) const {
  GatherBySymbol(x, log_symbol_state_.data(), num_states(), num_symbols(), 0.0, out);
}

void CategoricalEmission::Likelihood(Sequence x, LogLikelihoodMatrix& out) const {
  // probabilities_ is N x M column-major: column s is symbol s's N values.
  GatherBySymbol(x, probabilities_.data(), num_states(), num_symbols(), 1.0, out);
}

CategoricalEmission::Accumulator::Accumulator(const CategoricalEmission& e)
    : counts_(Eigen::MatrixXd::Zero(e.num_states(), e.num_symbols())) {}

void CategoricalEmission::Accumulator::Add(Sequence x, const LogLikelihoodMatrix& gamma) {
  // Column x_t of the N x M counts (contiguous) += gamma_t, with raw pointers:
  // per frame the work is N additions, less than a dynamic Eigen block's setup.
  const Eigen::Index n = counts_.rows();
  double* counts = counts_.data();
  for (size_t t = 0; t < x.size(); ++t) {
    if (x[t] == kMissing) continue;
    double* c = counts + static_cast<Eigen::Index>(x[t]) * n;
    const double* g = gamma.row(static_cast<Eigen::Index>(t)).data();
    for (Eigen::Index j = 0; j < n; ++j) c[j] += g[j];
  }
}

void CategoricalEmission::Accumulator::Merge(const Accumulator& other) { counts_ += other.counts_; }

CategoricalEmission CategoricalEmission::Maximize(const Accumulator& acc,
                                                  const EmissionTrainingOptions& options) const {
  Eigen::MatrixXd p = probabilities_;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    Eigen::VectorXd row = acc.counts().row(i).transpose().array() + options.pseudo_count;
    const double total = row.sum();
    if (total > 0.0) p.row(i) = row.transpose() / total;
  }
  return CategoricalEmission(std::move(p));
}

// ------------------------------------------------------------ gaussian (diag)

namespace {

// acc_c = Sigma_d (x_d - mu_dc)^2 / sigma^2_dc for the `width` columns (a multiple of
// kLanes) of dimension-major mu and 1/sigma^2, Lanes at a time.
void SquaredDistances(const double* frame, Eigen::Index dims, const double* mean,
                      const double* inv_var, Eigen::Index width, double* acc) {
  using internal::Broadcast;
  using internal::kLanes;
  using internal::Lanes;
  using internal::LoadLanes;
  using internal::StoreLanes;
  for (Eigen::Index c = 0; c < width; c += kLanes) {
    Lanes sum = Broadcast(0.0);
    for (Eigen::Index d = 0; d < dims; ++d) {
      const Lanes z = Broadcast(frame[d]) - LoadLanes(mean + d * width + c);
      sum += z * z * LoadLanes(inv_var + d * width + c);
    }
    StoreLanes(acc + c, sum);
  }
}

// Room for the per-frame sums of `width` columns: on the stack for the usual
// sizes, else in `heap` (one allocation per call, not per frame).
template <Eigen::Index kStack = 512>
class FrameSums {
 public:
  explicit FrameSums(Eigen::Index width) {
    if (width > kStack) heap_.resize(static_cast<size_t>(width));
  }
  double* data() { return heap_.empty() ? stack_ : heap_.data(); }

 private:
  double stack_[kStack];
  std::vector<double> heap_;
};

}  // namespace

GaussianDiagEmission::GaussianDiagEmission(Eigen::MatrixXd means, Eigen::MatrixXd variances)
    : means_(std::move(means)), variances_(std::move(variances)) {
  if (means_.rows() < 1 || means_.cols() < 1 || variances_.rows() != means_.rows() ||
      variances_.cols() != means_.cols()) {
    throw InvalidArgument(fmt::format(
        "gaussian-diag emission has means {}×{} and variances {}×{}, expected N×D each (N, D ≥ 1)",
        means_.rows(), means_.cols(), variances_.rows(), variances_.cols()));
  }
  for (Eigen::Index i = 0; i < means_.rows(); ++i) {
    for (Eigen::Index d = 0; d < means_.cols(); ++d) {
      if (!std::isfinite(means_(i, d))) {
        throw InvalidArgument(
            fmt::format("mean ({}, {}) is {}, expected a finite number", i, d, means_(i, d)));
      }
      if (!(variances_(i, d) > 0.0 && std::isfinite(variances_(i, d)))) {
        throw InvalidArgument(fmt::format(
            "variance ({}, {}) is {}, expected a positive finite number", i, d, variances_(i, d)));
      }
    }
  }
  mean_rm_ = means_;
  inv_var_rm_ = variances_.cwiseInverse();
  // Dimension-major, states padded to whole Lanes (padding: mean 0, 1/sigma^2 0,
  // so it contributes 0 and is never read back).
  const Eigen::Index padded = internal::PaddedToLanes(means_.rows());
  mean_dm_.setZero(means_.cols(), padded);
  inv_var_dm_.setZero(means_.cols(), padded);
  mean_dm_.leftCols(means_.rows()) = means_.transpose();
  inv_var_dm_.leftCols(means_.rows()) = inv_var_rm_.transpose();
  log_norm_rm_ = -0.5 * (2.0 * std::numbers::pi * variances_.array()).log();
  log_norm_ = log_norm_rm_.rowwise().sum();
}

void GaussianDiagEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  const Eigen::Index n = num_states();
  const Eigen::Index dims = num_dimensions();
  if (x.cols() != dims) {
    throw InvalidArgument(fmt::format("frames have {} dimensions, expected {}", x.cols(), dims));
  }
  out.resize(x.rows(), n);
  FrameSums<> sums(mean_dm_.cols());
  double* acc = sums.data();
  // One vectorised test of the whole sequence spares the per-frame scan for
  // a missing value (a fifth of the pass at W1's N = 15, D = 12).
  const bool none_missing = x.size() > 0 && internal::AllFinite(x.data(), x.size());
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const double* frame = x.row(t).data();
    double* o = out.row(t).data();
    bool complete = true;
    if (!none_missing) {
      for (Eigen::Index d = 0; d < dims; ++d) complete = complete && !std::isnan(frame[d]);
    }
    if (complete) {
      // Dimension-major so the innermost loop runs over states, whole Lanes
      // at a time: o_i = Sigma_d (x_d - mu_id)^2 / sigma^2_id, then the constants.
      SquaredDistances(frame, dims, mean_dm_.data(), inv_var_dm_.data(), mean_dm_.cols(), acc);
      for (Eigen::Index i = 0; i < n; ++i) o[i] = log_norm_(i) - 0.5 * acc[i];
    } else {
      // Marginalise the missing dimensions: sum over the observed ones only.
      for (Eigen::Index i = 0; i < n; ++i) {
        double v = 0.0;
        for (Eigen::Index d = 0; d < dims; ++d) {
          if (std::isnan(frame[d])) continue;
          const double z = frame[d] - mean_rm_(i, d);
          v += log_norm_rm_(i, d) - 0.5 * z * z * inv_var_rm_(i, d);
        }
        o[i] = v;
      }
    }
  }
}

GaussianDiagEmission::Accumulator::Accumulator(const GaussianDiagEmission& e)
    : weight_(Eigen::MatrixXd::Zero(e.num_states(), e.num_dimensions())),
      sum_(Eigen::MatrixXd::Zero(e.num_states(), e.num_dimensions())),
      sum_squares_(Eigen::MatrixXd::Zero(e.num_states(), e.num_dimensions())) {}

namespace {

// Sigma_t g_ti x_t and Sigma_t g_ti x_t .* x_t of a sequence of finite frames, for
// states [i0, i0 + S) and dimensions [d0, d0 + lanes of V), into row-major
// N x D sums: the 2 S sums stay in registers over all frames, each frame's
// values are loaded once for S states (the frame-by-frame loop loaded and
// stored all three N x D sums per frame and state: W2 of the peer harness,
// N = 30, D = 24, bound by those stores). Per element the same operations in
// the same frame order as that loop (gx = g x, s1 += gx, s2 += gx x), so the
// same sums bit for bit; frames the loop skipped (g = 0) add exact zeros.
// With `keep`, a lane whose keep value is 0 adds exact zeros (its x is
// multiplied by 0, the others' by 1): a last block of 4 dimensions runs as
// the upper half of a full block whose lower half is already summed (2- and
// 4-wide vectors differ from the frame-by-frame loop in the last bit).
template <class V, int S>
void AccumulateTile(const double* x, Eigen::Index frames, Eigen::Index dims, Eigen::Index d0,
                    const double* gamma, Eigen::Index n, Eigen::Index i0, double* s1, double* s2,
                    const V* keep = nullptr) {
  V a1[S], a2[S];
  for (int s = 0; s < S; ++s) {
    std::memcpy(&a1[s], s1 + (i0 + s) * dims + d0, sizeof(V));
    std::memcpy(&a2[s], s2 + (i0 + s) * dims + d0, sizeof(V));
  }
  for (Eigen::Index t = 0; t < frames; ++t) {
    V xv;
    std::memcpy(&xv, x + t * dims + d0, sizeof(V));
    if (keep != nullptr) xv *= *keep;
    const double* g = gamma + t * n + i0;
    for (int s = 0; s < S; ++s) {
      const V gx = g[s] * xv;
      a1[s] += gx;
      a2[s] += gx * xv;
    }
  }
  for (int s = 0; s < S; ++s) {
    std::memcpy(s1 + (i0 + s) * dims + d0, &a1[s], sizeof(V));
    std::memcpy(s2 + (i0 + s) * dims + d0, &a2[s], sizeof(V));
  }
}

// AccumulateTile over all states (tiles of 4, then single states) for one
// block of dimensions as wide as V. (Explicit vector types only: scalar code
// that GCC's SLP packs two to a register loses the FMA that s2 gets here and
// in the frame-by-frame loop, and differs in the last bit.)
template <class V>
void AccumulateDimensions(const double* x, Eigen::Index frames, Eigen::Index dims, Eigen::Index d0,
                          const double* gamma, Eigen::Index n, double* s1, double* s2,
                          const V* keep = nullptr) {
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) AccumulateTile<V, 4>(x, frames, dims, d0, gamma, n, i, s1, s2, keep);
  for (; i < n; ++i) AccumulateTile<V, 1>(x, frames, dims, d0, gamma, n, i, s1, s2, keep);
}

// w += g, s1 += g x and s2 += g x^2 over the observed (not NaN) dimensions of a
// frame: the frame-by-frame accumulation of the Gaussian emissions' sums.
void AddObservedFrame(const double* frame, Eigen::Index dims, double g, double* w, double* s1,
                      double* s2) {
  for (Eigen::Index d = 0; d < dims; ++d) {
    if (std::isnan(frame[d])) continue;
    const double gx = g * frame[d];
    w[d] += g;
    s1[d] += gx;
    s2[d] += gx * frame[d];
  }
}

}  // namespace

void GaussianDiagEmission::Accumulator::Add(const Sequence& x, const LogLikelihoodMatrix& gamma) {
  // Sigma_t gamma_ti, Sigma_t gamma_ti x_t and Sigma_t gamma_ti x_t^2 into row-major N x D sums, in
  // frame order: no T x D temporaries (which, allocated per sequence, cost more in page faults
  // than the arithmetic), and missing values skipped exactly.
  const Eigen::Index n = gamma.cols();
  const Eigen::Index dims = x.cols();
  const Eigen::Index frames = x.rows();
  if (dims % 4 == 0 && dims >= internal::kLanes && internal::AllFinite(x.data(), x.size())) {
    // Blocks of kLanes dimensions in register tiles (AccumulateTile); a last
    // 4 (W1, D = 12) as the upper half of the block that ends at D, its lower
    // half adding zeros (its Add 23 -> 17 % of the fit). Other widths keep
    // the frame-by-frame loop below: their remainder frame by frame beside
    // the tiles made W1 slower.
    const double* frame_data = x.data();
    const double* g = gamma.data();
    Eigen::Index d = 0;
    for (; d + internal::kLanes <= dims; d += internal::kLanes) {
      AccumulateDimensions<internal::Lanes>(frame_data, frames, dims, d, g, n, sum_.data(),
                                            sum_squares_.data());
    }
    if (d < dims) {
      const internal::Lanes upper{0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0};
      AccumulateDimensions<internal::Lanes>(frame_data, frames, dims, dims - internal::kLanes, g, n,
                                            sum_.data(), sum_squares_.data(), &upper);
    }
    // Every dimension of a state receives the same weights: while a row is
    // uniform (no missing value seen yet) one running sum serves it, the
    // same additions in the same order. The running sums of all states
    // advance together, frame by frame over gamma's contiguous rows (state by
    // state, each sum was one chain of dependent adds: a third of W1's Add).
    FrameSums<> uniform_sums(n);
    double* v = uniform_sums.data();
    bool all_uniform = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      v[i] = weight_(i, 0);
      all_uniform = all_uniform && (weight_.row(i).array() == v[i]).all();
    }
    if (all_uniform) {
      for (Eigen::Index t = 0; t < frames; ++t) {
        const double* row = g + t * n;
        for (Eigen::Index i = 0; i < n; ++i) v[i] += row[i];
      }
      for (Eigen::Index i = 0; i < n; ++i) weight_.row(i).setConstant(v[i]);
      return;
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      double* w = weight_.row(i).data();
      const bool uniform = (weight_.row(i).array() == w[0]).all();
      if (uniform) {
        double u = w[0];
        for (Eigen::Index t = 0; t < frames; ++t) u += g[t * n + i];
        std::fill_n(w, dims, u);
      } else {
        for (Eigen::Index t = 0; t < frames; ++t) {
          const double gi = g[t * n + i];
          for (Eigen::Index k = 0; k < dims; ++k) w[k] += gi;
        }
      }
    }
    return;
  }
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double* frame = x.row(t).data();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double g = gamma(t, i);
      if (g == 0.0) continue;
      AddObservedFrame(frame, dims, g, weight_.row(i).data(), sum_.row(i).data(),
                       sum_squares_.row(i).data());
    }
  }
}

void GaussianDiagEmission::Accumulator::Merge(const Accumulator& other) {
  weight_ += other.weight_;
  sum_ += other.sum_;
  sum_squares_ += other.sum_squares_;
}

GaussianDiagEmission GaussianDiagEmission::Maximize(const Accumulator& acc,
                                                    const EmissionTrainingOptions& options) const {
  if (!(options.variance_floor > 0.0)) {
    throw InvalidArgument(
        fmt::format("variance floor {}, expected a positive number", options.variance_floor));
  }
  Eigen::MatrixXd mu = means_;
  Eigen::MatrixXd var = variances_;
  for (Eigen::Index i = 0; i < mu.rows(); ++i) {
    for (Eigen::Index d = 0; d < mu.cols(); ++d) {
      const double w = acc.weight_(i, d);
      if (!(w > 0.0)) continue;  // No data: keep the previous parameters.
      const double m = acc.sum_(i, d) / w;
      mu(i, d) = m;
      var(i, d) = std::max(acc.sum_squares_(i, d) / w - m * m, options.variance_floor);
    }
  }
  return GaussianDiagEmission(std::move(mu), std::move(var));
}

}  // namespace apprentice::models

namespace apprentice::models {

// ------------------------------------------------- gaussian mixture (diag)

GaussianMixtureDiagEmission::GaussianMixtureDiagEmission(Eigen::MatrixXd weights,
                                                         std::vector<ComponentMatrix> means,
                                                         std::vector<ComponentMatrix> variances)
    : weights_(std::move(weights)), means_(std::move(means)), variances_(std::move(variances)) {
  const Eigen::Index n = weights_.rows(), k = weights_.cols();
  if (n < 1 || k < 1 || static_cast<Eigen::Index>(means_.size()) != n ||
      static_cast<Eigen::Index>(variances_.size()) != n) {
    throw InvalidArgument(fmt::format(
        "gaussian mixture has weights {}×{}, {} mean and {} variance matrices, expected "
        "N×K weights and N matrices of each",
        n, k, means_.size(), variances_.size()));
  }
  const Eigen::Index dims = means_.front().cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (means_[i].rows() != k || variances_[i].rows() != k || means_[i].cols() != dims ||
        variances_[i].cols() != dims || dims < 1) {
      throw InvalidArgument(fmt::format(
          "state {} has means {}×{} and variances {}×{}, expected {}×{}", i, means_[i].rows(),
          means_[i].cols(), variances_[i].rows(), variances_[i].cols(), k, dims));
    }
    double sum = 0.0;
    for (Eigen::Index c = 0; c < k; ++c) {
      if (!(weights_(i, c) >= 0.0 && weights_(i, c) <= 1.0)) {
        throw InvalidArgument(
            fmt::format("weight ({}, {}) is {}, expected [0, 1]", i, c, weights_(i, c)));
      }
      sum += weights_(i, c);
      for (Eigen::Index d = 0; d < dims; ++d) {
        if (!std::isfinite(means_[i](c, d)))
          throw InvalidArgument(fmt::format("mean ({}, {}, {}) is not finite", i, c, d));
        if (!(variances_[i](c, d) > 0.0 && std::isfinite(variances_[i](c, d)))) {
          throw InvalidArgument(
              fmt::format("variance ({}, {}, {}) is {}, expected a positive finite number", i, c, d,
                          variances_[i](c, d)));
        }
      }
    }
    if (std::abs(sum - 1.0) > 1e-9)
      throw InvalidArgument(fmt::format("weights of state {} sum to {:.12g}, expected 1", i, sum));
  }
  // Columns padded to whole Lanes (padding: mean 0, 1/sigma^2 0, never read back).
  const Eigen::Index padded = internal::PaddedToLanes(n * k);
  mean_dm_.setZero(dims, padded);
  inv_var_dm_.setZero(dims, padded);
  log_norm_dm_.setZero(dims, padded);
  log_const_.resize(n * k);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index c = 0; c < k; ++c) {
      const Eigen::Index col = i * k + c;
      double norm = 0.0;
      for (Eigen::Index d = 0; d < dims; ++d) {
        mean_dm_(d, col) = means_[i](c, d);
        inv_var_dm_(d, col) = 1.0 / variances_[i](c, d);
        log_norm_dm_(d, col) = -0.5 * std::log(2.0 * std::numbers::pi * variances_[i](c, d));
        norm += log_norm_dm_(d, col);
      }
      log_const_(col) = std::log(weights_(i, c)) + norm;
    }
  }
}

void GaussianMixtureDiagEmission::FrameComponents(const double* frame, double* out) const {
  const Eigen::Index dims = num_dimensions(), cols = num_states() * num_components();
  bool complete = true;
  for (Eigen::Index d = 0; d < dims; ++d) complete = complete && !std::isnan(frame[d]);
  if (complete) {
    SquaredDistances(frame, dims, mean_dm_.data(), inv_var_dm_.data(), mean_dm_.cols(), out);
    for (Eigen::Index c = 0; c < cols; ++c) out[c] = log_const_(c) - 0.5 * out[c];
    return;
  }
  // Marginalise the missing dimensions: distances and normalisers of the
  // observed ones only.
  for (Eigen::Index c = 0; c < cols; ++c) {
    double sum = 0.0;
    double norm = std::log(weights_(c / num_components(), c % num_components()));
    for (Eigen::Index d = 0; d < dims; ++d) {
      if (std::isnan(frame[d])) continue;
      const double z = frame[d] - mean_dm_(d, c);
      sum += z * z * inv_var_dm_(d, c);
      norm += log_norm_dm_(d, c);
    }
    out[c] = norm - 0.5 * sum;
  }
}

namespace {

// Within each group of k consecutive entries of `l` (one state's
// components): max_g, and e_c = exp(l_c - max_g) into `e` (Lanes at a time,
// the few entries below exp's range redone exactly). Groups whose maximum is
// -inf get e = 0.
void GroupSoftmaxTerms(const double* l, Eigen::Index groups, Eigen::Index k, double* max_out,
                       double* e) {
  const Eigen::Index cols = groups * k;
  bool tiny = false;
  for (Eigen::Index g = 0; g < groups; ++g) {
    double m = l[g * k];
    for (Eigen::Index c = 1; c < k; ++c) m = std::max(m, l[g * k + c]);
    max_out[g] = m;
    for (Eigen::Index c = 0; c < k; ++c) {
      const double v = m == -std::numeric_limits<double>::infinity() ? -1e300 : l[g * k + c] - m;
      e[g * k + c] = v;
      tiny = tiny || v < -708.0;
    }
  }
  const Eigen::Index padded = internal::PaddedToLanes(cols);
  for (Eigen::Index c = cols; c < padded; ++c) e[c] = 0.0;
  for (Eigen::Index c = 0; c < padded; c += internal::kLanes) {
    internal::StoreLanes(e + c, internal::ExpLanes(internal::LoadLanes(e + c)));
  }
  if (tiny) {
    for (Eigen::Index g = 0; g < groups; ++g) {
      for (Eigen::Index c = 0; c < k; ++c) {
        const double m = max_out[g];
        const double v = m == -std::numeric_limits<double>::infinity() ? -1e300 : l[g * k + c] - m;
        if (v < -708.0) e[g * k + c] = internal::ExpBelowRange(v);
      }
    }
  }
}

}  // namespace

void GaussianMixtureDiagEmission::ComponentLogLikelihoods(const Sequence& x,
                                                          LogLikelihoodMatrix& out) const {
  const Eigen::Index dims = num_dimensions(), cols = num_states() * num_components();
  if (x.cols() != dims)
    throw InvalidArgument(fmt::format("frames have {} dimensions, expected {}", x.cols(), dims));
  out.resize(x.rows(), cols);
  FrameSums<> sums(mean_dm_.cols());
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    FrameComponents(x.row(t).data(), sums.data());
    std::copy_n(sums.data(), cols, out.row(t).data());
  }
}

void GaussianMixtureDiagEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out) const {
  LogLikelihoods(x, out, nullptr);
}

void GaussianMixtureDiagEmission::LogLikelihood(const Sequence& x, LogLikelihoodMatrix& out,
                                                LogLikelihoodMatrix& terms) const {
  LogLikelihoods(x, out, &terms);
}

void GaussianMixtureDiagEmission::LogLikelihoods(const Sequence& x, LogLikelihoodMatrix& out,
                                                 LogLikelihoodMatrix* kept_terms) const {
  const Eigen::Index dims = num_dimensions(), n = num_states(), k = num_components();
  if (x.cols() != dims)
    throw InvalidArgument(fmt::format("frames have {} dimensions, expected {}", x.cols(), dims));
  out.resize(x.rows(), n);
  if (kept_terms != nullptr) kept_terms->resize(x.rows(), mean_dm_.cols());
  // Per frame, in buffers of one frame: the components, then log Sigma_k exp
  // shifted by each state's maximum (exp in Lanes, one log per state).
  FrameSums<> components(mean_dm_.cols()), terms(mean_dm_.cols()), maxima(n);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    FrameComponents(x.row(t).data(), components.data());
    double* e_out = kept_terms != nullptr ? kept_terms->row(t).data() : terms.data();
    GroupSoftmaxTerms(components.data(), n, k, maxima.data(), e_out);
    double* o = out.row(t).data();
    const double* e = e_out;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double m = maxima.data()[i];
      if (m == -std::numeric_limits<double>::infinity()) {
        o[i] = m;
        continue;
      }
      double sum = 0.0;
      for (Eigen::Index c = 0; c < k; ++c) sum += e[i * k + c];
      o[i] = m + std::log(sum);
    }
  }
}

GaussianMixtureDiagEmission::Accumulator::Accumulator(const GaussianMixtureDiagEmission& e)
    : emission_(&e),
      component_weight_(Eigen::MatrixXd::Zero(e.num_states(), e.num_components())),
      weight_(ComponentMatrix::Zero(e.num_states() * e.num_components(), e.num_dimensions())),
      sum_(weight_),
      sum_squares_(weight_) {}

void GaussianMixtureDiagEmission::Accumulator::Add(const Sequence& x,
                                                   const LogLikelihoodMatrix& gamma) {
  AddWithTerms(x, gamma, nullptr);
}

void GaussianMixtureDiagEmission::Accumulator::Add(const Sequence& x,
                                                   const LogLikelihoodMatrix& gamma,
                                                   const LogLikelihoodMatrix& terms) {
  if (terms.rows() != x.rows() || terms.cols() != emission_->mean_dm_.cols()) {
    throw InvalidArgument(fmt::format("softmax terms are {}x{}, expected {}x{} (the sequence's)",
                                      terms.rows(), terms.cols(), x.rows(),
                                      emission_->mean_dm_.cols()));
  }
  AddWithTerms(x, gamma, &terms);
}

void GaussianMixtureDiagEmission::Accumulator::AddWithTerms(const Sequence& x,
                                                            const LogLikelihoodMatrix& gamma,
                                                            const LogLikelihoodMatrix* kept) {
  const Eigen::Index n = emission_->num_states(), k = emission_->num_components(), dims = x.cols();
  const Eigen::Index cols = n * k;
  if (dims != emission_->num_dimensions()) {
    throw InvalidArgument(
        fmt::format("frames have {} dimensions, expected {}", dims, emission_->num_dimensions()));
  }
  // Responsibilities W(t, i*K + c) = gamma_ti * r_tic (r: the softmax of state i's
  // component terms), a block of frames at a time into a buffer on the stack
  // (a T x N*K buffer per sequence would be allocated and page-faulted for
  // every sequence of every iteration); then, for blocks without missing
  // values, the weighted sums are two products over the block's frames,
  // Sigma_t W_tc x_td and Sigma_t W_tc x^2_td (Eigen's GEMM).
  const Eigen::Index padded = emission_->mean_dm_.cols();
  constexpr Eigen::Index kBlockValues = 4096;
  const Eigen::Index block =
      std::max<Eigen::Index>(1, std::min(kBlockValues / padded, kBlockValues / dims));
  FrameSums<> components(padded), terms(padded), maxima(n);
  FrameSums<kBlockValues> weights_buffer(block * cols), squares_buffer(block * dims);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  for (Eigen::Index begin = 0; begin < x.rows(); begin += block) {
    const Eigen::Index rows = std::min(block, x.rows() - begin);
    Eigen::Map<RowMajor> w_block(weights_buffer.data(), rows, cols);
    bool complete = true;
    for (Eigen::Index r = 0; r < rows; ++r) {
      const Eigen::Index t = begin + r;
      const double* frame = x.row(t).data();
      for (Eigen::Index d = 0; d < dims; ++d) complete = complete && !std::isnan(frame[d]);
      const double* e = terms.data();
      if (kept != nullptr) {
        e = kept->row(t).data();
      } else {
        emission_->FrameComponents(frame, components.data());
        GroupSoftmaxTerms(components.data(), n, k, maxima.data(), terms.data());
      }
      double* w = w_block.row(r).data();
      for (Eigen::Index i = 0; i < n; ++i) {
        const double g = gamma(t, i);
        double total = 0.0;
        for (Eigen::Index c = 0; c < k; ++c) total += e[i * k + c];
        const double scale = g == 0.0 || !(total > 0.0) ? 0.0 : g / total;
        for (Eigen::Index c = 0; c < k; ++c) w[i * k + c] = scale * e[i * k + c];
      }
    }
    const Eigen::RowVectorXd column_weight = w_block.colwise().sum();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index c = 0; c < k; ++c) component_weight_(i, c) += column_weight(i * k + c);
    }
    const auto x_block = x.middleRows(begin, rows);
    if (complete) {
      Eigen::Map<RowMajor> squares(squares_buffer.data(), rows, dims);
      squares = x_block.array().square();
      sum_.noalias() += w_block.transpose() * x_block;
      sum_squares_.noalias() += w_block.transpose() * squares;
      weight_.colwise() += column_weight.transpose();
      continue;
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double* frame = x_block.row(r).data();
      const double* w = w_block.row(r).data();
      for (Eigen::Index c = 0; c < cols; ++c) {
        const double wc = w[c];
        if (wc == 0.0) continue;
        AddObservedFrame(frame, dims, wc, weight_.row(c).data(), sum_.row(c).data(),
                         sum_squares_.row(c).data());
      }
    }
  }
}

void GaussianMixtureDiagEmission::Accumulator::Merge(const Accumulator& other) {
  component_weight_ += other.component_weight_;
  weight_ += other.weight_;
  sum_ += other.sum_;
  sum_squares_ += other.sum_squares_;
}

GaussianMixtureDiagEmission GaussianMixtureDiagEmission::Maximize(
    const Accumulator& acc, const EmissionTrainingOptions& options) const {
  if (!(options.variance_floor > 0.0)) {
    throw InvalidArgument(
        fmt::format("variance floor {}, expected a positive number", options.variance_floor));
  }
  const Eigen::Index n = num_states(), k = num_components(), dims = num_dimensions();
  Eigen::MatrixXd w = weights_;
  std::vector<ComponentMatrix> mu = means_, var = variances_;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double total = acc.component_weight_.row(i).sum();
    if (total > 0.0) w.row(i) = acc.component_weight_.row(i) / total;
    for (Eigen::Index c = 0; c < k; ++c) {
      for (Eigen::Index d = 0; d < dims; ++d) {
        const double wd = acc.weight_(i * k + c, d);
        if (!(wd > 0.0)) continue;
        const double m = acc.sum_(i * k + c, d) / wd;
        mu[i](c, d) = m;
        var[i](c, d) =
            std::max(acc.sum_squares_(i * k + c, d) / wd - m * m, options.variance_floor);
      }
    }
  }
  return GaussianMixtureDiagEmission(std::move(w), std::move(mu), std::move(var));
}

// ---------------------------------------------------------------- concatenation

namespace {

// Total states of `parts`, checking that they agree on `what` (the columns
// every part must share).
template <class E, class Width>
Eigen::Index StackedStates(std::span<const E> parts, const char* what, Width width) {
  if (parts.empty()) throw InvalidArgument("no emissions to concatenate, expected at least one");
  Eigen::Index total = 0;
  for (size_t k = 0; k < parts.size(); ++k) {
    if (width(parts[k]) != width(parts[0])) {
      throw InvalidArgument(fmt::format("emission {} has {} {}, expected {} (as emission 0)", k,
                                        width(parts[k]), what, width(parts[0])));
    }
    total += parts[k].num_states();
  }
  return total;
}

}  // namespace

CategoricalEmission Concatenate(std::span<const CategoricalEmission> parts) {
  const Eigen::Index n =
      StackedStates(parts, "symbols", [](const CategoricalEmission& e) { return e.num_symbols(); });
  Eigen::MatrixXd p(n, parts[0].num_symbols());
  Eigen::Index row = 0;
  for (const auto& e : parts) {
    p.middleRows(row, e.num_states()) = e.probabilities();
    row += e.num_states();
  }
  return CategoricalEmission(std::move(p));
}

GaussianDiagEmission Concatenate(std::span<const GaussianDiagEmission> parts) {
  const Eigen::Index n = StackedStates(
      parts, "dimensions", [](const GaussianDiagEmission& e) { return e.num_dimensions(); });
  const Eigen::Index d = parts[0].num_dimensions();
  Eigen::MatrixXd means(n, d), variances(n, d);
  Eigen::Index row = 0;
  for (const auto& e : parts) {
    means.middleRows(row, e.num_states()) = e.means();
    variances.middleRows(row, e.num_states()) = e.variances();
    row += e.num_states();
  }
  return GaussianDiagEmission(std::move(means), std::move(variances));
}

GaussianMixtureDiagEmission Concatenate(std::span<const GaussianMixtureDiagEmission> parts) {
  StackedStates(parts, "dimensions",
                [](const GaussianMixtureDiagEmission& e) { return e.num_dimensions(); });
  const Eigen::Index n = StackedStates(
      parts, "components", [](const GaussianMixtureDiagEmission& e) { return e.num_components(); });
  Eigen::MatrixXd weights(n, parts[0].num_components());
  std::vector<GaussianMixtureDiagEmission::ComponentMatrix> means, variances;
  Eigen::Index row = 0;
  for (const auto& e : parts) {
    weights.middleRows(row, e.num_states()) = e.weights();
    means.insert(means.end(), e.means().begin(), e.means().end());
    variances.insert(variances.end(), e.variances().begin(), e.variances().end());
    row += e.num_states();
  }
  return GaussianMixtureDiagEmission(std::move(weights), std::move(means), std::move(variances));
}

}  // namespace apprentice::models
