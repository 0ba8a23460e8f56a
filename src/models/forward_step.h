// SPDX-License-Identifier: Apache-2.0
#pragma once

// The per-frame forward step shared by the batch recursions (hmm.cc) and the
// streaming filters (online.cc), so that both do the same arithmetic in the
// same order and streaming equals batch exactly. Internal to src/models.

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "apprentice/core/error.h"
#include "apprentice/models/hmm.h"
#include "lanes.h"

namespace apprentice::models::internal {

inline constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// Below this the fast per-frame sum may have lost states to underflow.
inline constexpr double kFastPathFloor = 1e-280;
// Scaled emissions of unreachable states may overflow; the numpy reference
// clips at e^700 as well.
inline constexpr double kMaxLogScaled = 700.0;
// A frame is "lifted" when some state's scaled emission exp(L_tj) / c_t exceeds
// e^kMaxLift: the frame fits that state far better than the prediction says
// it should, so mass the scaling flushed to 0 (a state more than e^-745 below
// the frame's best, or a denormal) may have been the likely path. Ordinary
// frames stay within a few nats (a state's prediction is rarely below e^-20);
// hmm.cc redoes lifted sequences in the log domain, exactly.
inline constexpr double kMaxLift = 300.0;
inline constexpr double kLiftedFactor = 5.148200222412013e-131;  // e^-kMaxLift

// State of the forward pass at one frame.
struct FrameResult {
  double log_scale;     // log c_t; -inf when the frame is impossible.
  bool lifted = false;  // a scaled emission exceeds e^kMaxLift
};

// The fixed-size kernels' form of c_t: c_t = e^offset * factor, factor in
// (kFastPathFloor, 1] (up to rounding), so that the log is taken once per
// many frames (LogScaleSum) instead of once per frame (perf on W3: 15 % of
// the forward pass in log).
struct FrameScale {
  double offset;  // -inf when the frame is impossible.
  double factor;
  // A scaled emission exceeds e^kMaxLift (kMaxLift): the frame may need
  // mass the scaling flushed.
  bool lifted = false;
};

// Sigma_t log c_t with the factors multiplied together and folded into the sum
// only when their product leaves [1e-20, 1e20]: since every factor exceeds
// kFastPathFloor (1e-280), the product never leaves the normal range. The
// batch passes and the streaming filter both sum through this, in frame
// order, so their log-likelihoods are identical.
class LogScaleSum {
 public:
  LogScaleSum() = default;
  // Resumes a sum kept elsewhere (the eight-lane pass in hmm.cc keeps each
  // lane's two values in vectors).
  LogScaleSum(double sum, double product) : sum_(sum), product_(product) {}
  void Add(FrameScale c) {
    sum_ += c.offset;
    product_ *= c.factor;
    if (product_ < 1e-20 || product_ > 1e20) {
      sum_ += std::log(product_);
      product_ = 1.0;
    }
  }
  double Total() const { return sum_ + std::log(product_); }
  double sum() const { return sum_; }
  double product() const { return product_; }

 private:
  double sum_ = 0.0;
  double product_ = 1.0;
};

// out_j = exp(l_j - m), vectorised. Eigen's exp clamps below -709.78 (giving
// 5.6e-309, not 0), so those few entries are redone with std::exp, which is
// exact there (0 for -inf).
inline void ShiftedExp(const double* l, Eigen::Index n, double m, double* out) {
  Eigen::Map<const Eigen::ArrayXd> lv(l, n);
  Eigen::Map<Eigen::ArrayXd> ov(out, n);
  ov = lv - m;
  const bool tiny = ov.minCoeff() < -708.0;
  ov = ov.exp();
  if (tiny) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (l[j] - m < -708.0) ov(j) = ExpBelowRange(l[j] - m);
    }
  }
}

// alpha^_t from pred (alpha^_{t-1} A, or pi) and L_t. `scaled` (n doubles, required)
// receives exp(L_tj) / c_t.
inline FrameResult ForwardFrame(const double* pred, const double* l, Eigen::Index n, double* alpha,
                                double* scaled) {
  Eigen::Map<const Eigen::ArrayXd> lv(l, n), pv(pred, n);
  Eigen::Map<Eigen::ArrayXd> av(alpha, n), bv(scaled, n);
  const double m = lv.maxCoeff();
  if (std::isnan(lv.sum())) throw InvalidArgument("log-likelihood matrix holds NaN");
  if (m == kNegInf) return {kNegInf};
  ShiftedExp(l, n, m, scaled);
  av = pv * bv;
  double s = av.sum();
  if (s > kFastPathFloor) {
    const double inv = 1.0 / s;
    av *= inv;
    bv *= inv;
    return {m + std::log(s), s < kLiftedFactor};  // the best state's scaled emission is 1 / s
  }
  // Log-domain frame: la_j = log pred_j + L_tj.
  double big = kNegInf;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double la = pred[j] > 0.0 ? std::log(pred[j]) + l[j] : kNegInf;
    alpha[j] = la;
    big = la > big ? la : big;
  }
  if (big == kNegInf) return {kNegInf};
  s = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    alpha[j] = std::exp(alpha[j] - big);
    s += alpha[j];
  }
  const double inv = 1.0 / s;
  for (Eigen::Index j = 0; j < n; ++j) alpha[j] *= inv;
  const double log_scale = big + std::log(s);
  bool lifted = false;
  for (Eigen::Index j = 0; j < n; ++j) {
    lifted |= l[j] - log_scale > kMaxLift;
    scaled[j] = std::exp(std::min(l[j] - log_scale, kMaxLogScaled));
  }
  return {log_scale, lifted};
}

#if defined(__clang__)
#define APPRENTICE_NO_IPA [[gnu::noinline]]
#else
#define APPRENTICE_NO_IPA [[gnu::noipa]]  // noinline alone still lets GCC clone for constants.
#endif

// ForwardFrame kept out of line and out of interprocedural constant
// propagation, for the fixed-size kernels' rare fallback frames: inlined at a
// constant n, GCC 12 reports (falsely, -Warray-bounds) the dynamic-size
// Eigen loops' packet paths that n rules out.
APPRENTICE_NO_IPA inline FrameResult ForwardFrameOutOfLine(const double* pred, const double* l,
                                                           Eigen::Index n, double* alpha,
                                                           double* scaled) {
  return ForwardFrame(pred, l, n, alpha, scaled);
}

// Small chains: dense chains of up to this many states run the fixed-size
// kernels below (FixedForward, the Viterbi kernel in hmm.cc), instantiated per
// N; one fixed order of operations per N, independent of data and threads.
inline constexpr Eigen::Index kMaxFixedStates = 32;

// Calls kernel<N>(args...) for 2 <= n <= kMaxFixedStates; false otherwise.
template <template <int> class Kernel, class... Args>
bool DispatchFixed(Eigen::Index n, Args... args) {
  switch (n) {
#define APPRENTICE_FIXED_CASE(N) \
  case N:                        \
    Kernel<N>::Run(args...);     \
    return true;
    APPRENTICE_FIXED_CASE(2)
    APPRENTICE_FIXED_CASE(3)
    APPRENTICE_FIXED_CASE(4)
    APPRENTICE_FIXED_CASE(5)
    APPRENTICE_FIXED_CASE(6)
    APPRENTICE_FIXED_CASE(7)
    APPRENTICE_FIXED_CASE(8)
    APPRENTICE_FIXED_CASE(9)
    APPRENTICE_FIXED_CASE(10)
    APPRENTICE_FIXED_CASE(11)
    APPRENTICE_FIXED_CASE(12)
    APPRENTICE_FIXED_CASE(13)
    APPRENTICE_FIXED_CASE(14)
    APPRENTICE_FIXED_CASE(15)
    APPRENTICE_FIXED_CASE(16)
    APPRENTICE_FIXED_CASE(17)
    APPRENTICE_FIXED_CASE(18)
    APPRENTICE_FIXED_CASE(19)
    APPRENTICE_FIXED_CASE(20)
    APPRENTICE_FIXED_CASE(21)
    APPRENTICE_FIXED_CASE(22)
    APPRENTICE_FIXED_CASE(23)
    APPRENTICE_FIXED_CASE(24)
    APPRENTICE_FIXED_CASE(25)
    APPRENTICE_FIXED_CASE(26)
    APPRENTICE_FIXED_CASE(27)
    APPRENTICE_FIXED_CASE(28)
    APPRENTICE_FIXED_CASE(29)
    APPRENTICE_FIXED_CASE(30)
    APPRENTICE_FIXED_CASE(31)
    APPRENTICE_FIXED_CASE(32)
#undef APPRENTICE_FIXED_CASE
    default:
      return false;
  }
}

// pred_j = Sigma_i alpha^_i A_ij.
inline void Predict(const Eigen::MatrixXd& transitions, const double* alpha, double* pred) {
  // Chains of 2-32 dense states never get here: they run FixedForward.
  const Eigen::Index n = transitions.rows();
  Eigen::Map<Eigen::VectorXd>(pred, n).noalias() =
      transitions.transpose() * Eigen::Map<const Eigen::VectorXd>(alpha, n);
}

// The same over the predecessors of each state only: O(nnz), sources ascending.
inline void PredictSparse(const SparseTransitions& s, Eigen::Index n, const double* alpha,
                          double* pred) {
  const int32_t* off = s.col_offsets.data();
  const int32_t* src = s.col_sources.data();
  const double* val = s.col_values.data();
  for (Eigen::Index j = 0; j < n; ++j) {
    double sum = 0.0;
    for (int32_t k = off[j]; k < off[j + 1]; ++k) sum += alpha[src[k]] * val[k];
    pred[j] = sum;
  }
}

// Whichever kernel the chain uses (one branch per frame).
inline void Predict(const StateChain& chain, const double* alpha, double* pred) {
  if (chain.uses_sparse_kernels()) {
    PredictSparse(chain.sparse_transitions(), chain.num_states(), alpha, pred);
  } else {
    Predict(chain.transitions(), alpha, pred);
  }
}

// ------------------------------------------------ fixed-size forward step
//
// For dense chains of N <= kMaxFixedStates states the whole forward step --
// prediction from the chain's lane-padded transitions, the frame's maximum,
// exp, product, sum and scaling -- runs on whole Lanes at a compile-time N
// (perf on the harness's W1/W3/W5, N = 15/8/10: the dynamic-size Eigen passes
// of ForwardFrame, each with its own loop and remainder, cost more than the
// arithmetic). Anything out of the ordinary -- NaN, an impossible frame, a
// dynamic range past exp's (-708), a sum below kFastPathFloor -- is handed to
// ForwardFrame, which handles it in the log domain. Batch (hmm.cc) and
// streaming (online.cc) both step through ForwardStepFixed, so streaming
// still equals batch exactly.
template <int N>
struct FixedForward {
  static constexpr int kBlocks = (N + kLanes - 1) / kLanes;
  static constexpr int kPadded = kBlocks * kLanes;

  // One frame. The state carried from frame to frame is a_t = pred_t .* e_t
  // unnormalised (kPadded values) and inv_t = 1 / Sigma a_t, with alpha^_t = a_t * inv_t:
  // the next prediction is (A^T a_t) * inv_t, so the division runs beside the
  // matrix-vector product instead of before it (on W3, N = 8, the
  // frame-to-frame dependency chain is what bounds the pass).
  //   pred_t = pi (prev_a == nullptr) or (A^T a_{t-1}) * inv_{t-1};
  //   e_t = exp(L_t - max L_t), or p(x_t | *) itself when `linear`;
  // writes a_t and inv_t, and alpha^_t (alpha) and e_t / c_t (scaled) unless null.
  // Unusual frames (NaN, impossible, exp's range, an underflowing sum) are
  // handed to ForwardFrame in the log domain, which leaves a_t = alpha^_t, inv_t = 1.
  template <bool kLinear>
  [[gnu::always_inline]] static FrameScale Step(const double* padded_a, const double* initial,
                                                const double* prev_a, double prev_inv,
                                                const double* l, double* a_out, double* inv_out,
                                                double* alpha, double* scaled) {
    constexpr bool linear = kLinear;
    alignas(64) double pred[kPadded];
    if (prev_a == nullptr) {
      for (int j = 0; j < kPadded; ++j) pred[j] = j < N ? initial[j] : 0.0;
    } else {
      // a_{t-1} loaded whole (it was stored whole: the load is forwarded
      // from the store) and broadcast from registers, not 8-byte reloads.
      Lanes x[kBlocks];
      for (int b = 0; b < kBlocks; ++b) x[b] = LoadLanes(prev_a + b * kLanes);
      MatrixVector(padded_a, x, pred);
      const Lanes inv = Broadcast(prev_inv);
      for (int b = 0; b < kBlocks; ++b)
        StoreLanes(pred + b * kLanes, LoadLanes(pred + b * kLanes) * inv);
    }
    alignas(64) double lb[kPadded];
    Lanes e[kBlocks];
    double offset = 0.0;
    if (linear) {
      for (int j = 0; j < kPadded; ++j) lb[j] = j < N ? l[j] : 0.0;
      for (int b = 0; b < kBlocks; ++b) e[b] = LoadLanes(lb + b * kLanes);
    } else {
      // Padding lanes repeat L_t0, so max and min run over real states only;
      // their predictions are 0, so they add nothing to the sum.
      double lsum = 0.0;
      for (int j = 0; j < kPadded; ++j) {
        lb[j] = j < N ? l[j] : l[0];
        lsum += j < N ? l[j] : 0.0;
      }
      Lanes hi = LoadLanes(lb), lo = hi;
      for (int b = 1; b < kBlocks; ++b) {
        const Lanes v = LoadLanes(lb + b * kLanes);
        hi = v > hi ? v : hi;
        lo = v < lo ? v : lo;
      }
      double m = hi[0], low = lo[0];
      for (int k = 1; k < kLanes; ++k) {
        m = hi[k] > m ? hi[k] : m;
        low = lo[k] < low ? lo[k] : low;
      }
      if (std::isnan(lsum) || m == kNegInf || low - m < -708.0) {
        return Fallback(linear, pred, l, a_out, inv_out, alpha, scaled);
      }
      for (int b = 0; b < kBlocks; ++b) e[b] = ExpLanes(LoadLanes(lb + b * kLanes) - m);
      offset = m;
    }
    Lanes a[kBlocks];
    Lanes total = Broadcast(0.0);
    for (int b = 0; b < kBlocks; ++b) {
      a[b] = LoadLanes(pred + b * kLanes) * e[b];
      total += a[b];
    }
    const double s = HorizontalSum(total);
    if (!(s > kFastPathFloor)) return Fallback(linear, pred, l, a_out, inv_out, alpha, scaled);
    const double inv_s = 1.0 / s;
    for (int b = 0; b < kBlocks; ++b) StoreLanes(a_out + b * kLanes, a[b]);
    *inv_out = inv_s;
    const Lanes inv = Broadcast(inv_s);
    alignas(64) double out[kPadded];
    if (alpha != nullptr) {
      for (int b = 0; b < kBlocks; ++b) StoreLanes(out + b * kLanes, a[b] * inv);
      for (int j = 0; j < N; ++j) alpha[j] = out[j];
    }
    if (scaled != nullptr) {
      for (int b = 0; b < kBlocks; ++b) StoreLanes(out + b * kLanes, e[b] * inv);
      for (int j = 0; j < N; ++j) scaled[j] = out[j];
    }
    // The best state's scaled emission is 1 / s (its exp(L - m) is 1; with `linear`
    // input this overstates the lift, which only sends a frame to the exact path).
    return {offset, s, s < kLiftedFactor};
  }

  // beta_i = Sigma_j A_ij w_j from the padded transpose (row j = column j of A).
  static void Backward(const double* padded_at, const double* w, double* beta) {
    alignas(64) double out[kPadded];
    MatrixVector(padded_at, w, out);
    for (int i = 0; i < N; ++i) beta[i] = out[i];
  }
  // The same into a padded `beta` (kPadded values).
  static void BackwardPadded(const double* padded_at, const double* w, double* beta) {
    MatrixVector(padded_at, w, beta);
  }

 private:
  static FrameScale Fallback(bool linear, const double* pred, const double* l, double* a_out,
                             double* inv_out, double* alpha, double* scaled) {
    double logs[N], alpha_buffer[N], scaled_buffer[N];
    const double* input = l;
    if (linear) {
      for (int j = 0; j < N; ++j) logs[j] = std::log(l[j]);
      input = logs;
    }
    const FrameResult f = ForwardFrameOutOfLine(pred, input, N, alpha_buffer, scaled_buffer);
    for (int j = 0; j < kPadded; ++j) a_out[j] = j < N ? alpha_buffer[j] : 0.0;
    *inv_out = 1.0;
    if (alpha != nullptr) std::copy_n(alpha_buffer, N, alpha);
    if (scaled != nullptr) std::copy_n(scaled_buffer, N, scaled);
    return {f.log_scale, 1.0, f.lifted};
  }

  // y = Sigma_i x_i * row_i of a padded N x kPadded matrix, over four interleaved
  // partial sums (i mod 4) added as a fixed tree: the frame-to-frame chain of
  // the recursion is then N/4 dependent FMAs, not N.
  static void MatrixVector(const double* rows, const double* x, double* y) {
    Lanes v[kBlocks];
    for (int b = 0; b < kBlocks; ++b) {
      alignas(64) double padded[kLanes];
      for (int k = 0; k < kLanes; ++k) padded[k] = b * kLanes + k < N ? x[b * kLanes + k] : 0.0;
      v[b] = LoadLanes(padded);
    }
    MatrixVector(rows, v, y);
  }
  // Always inlined: it is the body of every frame, and left to GCC's unit-growth
  // heuristics it was called out of line once hmm.cc grew (N = 8: 14 -> 18 us per 500 frames).
  [[gnu::always_inline]] static void MatrixVector(const double* rows, const Lanes* x, double* y) {
    constexpr int kSums = 4;
    Lanes acc[kSums][kBlocks];
    for (int k = 0; k < kSums; ++k) {
      for (int b = 0; b < kBlocks; ++b) acc[k][b] = Broadcast(0.0);
    }
    // Unrolled whole: left to GCC, the loop over i stayed a loop past 16
    // states, and acc[i % kSums] and x[i / kLanes] with a run-time i lived on
    // the stack (a load and a store per sum and state; W2, N = 30, the
    // forward and backward passes: see docs/benchmarks.md).
#pragma GCC unroll 32
    for (int i = 0; i < N; ++i) {
      const Lanes xi = Broadcast(x[i / kLanes][i % kLanes]);
#pragma GCC unroll 4
      for (int b = 0; b < kBlocks; ++b)
        acc[i % kSums][b] += xi * LoadLanes(rows + i * kPadded + b * kLanes);
    }
    for (int b = 0; b < kBlocks; ++b)
      StoreLanes(y + b * kLanes, (acc[0][b] + acc[2][b]) + (acc[1][b] + acc[3][b]));
  }
};

// Whether a chain runs the fixed-size kernels (dense, 2 <= N <= kMaxFixedStates).
inline bool UsesFixedKernels(const StateChain& chain) {
  return !chain.uses_sparse_kernels() && chain.num_states() >= 2 &&
         chain.num_states() <= kMaxFixedStates;
}

template <int N>
struct FixedStepKernel {
  static void Run(const StateChain* chain, bool first, const double* l, double* a_state,
                  double* inv_state, double* alpha, double* scaled, FrameScale* result) {
    *result = FixedForward<N>::template Step<false>(
        chain->lane_transitions().data(), chain->initial().data(), first ? nullptr : a_state,
        *inv_state, l, a_state, inv_state, alpha, scaled);
  }
};

// The streaming filter's step on any chain. Fixed-size chains carry the
// batch pass's own state (a_t, inv_t in `a_state`, room for kMaxFixedStates, and
// `inv_state`) through the same FixedForward<N>::Step, so streaming equals
// batch exactly; other chains step from alpha^_{t-1} (`prev`, null at t = 0).
inline FrameScale ForwardStep(const StateChain& chain, const double* prev, const double* l,
                              double* alpha, double* scaled, double* pred, double* a_state,
                              double* inv_state) {
  if (UsesFixedKernels(chain)) {
    FrameScale r;
    DispatchFixed<FixedStepKernel>(chain.num_states(), &chain, prev == nullptr, l, a_state,
                                   inv_state, alpha, scaled, &r);
    return r;
  }
  const Eigen::Index n = chain.num_states();
  if (prev == nullptr) {
    for (Eigen::Index j = 0; j < n; ++j) pred[j] = chain.initial()(j);
  } else {
    Predict(chain, prev, pred);
  }
  return {ForwardFrame(pred, l, n, alpha, scaled).log_scale, 1.0};
}

template <int N>
struct FixedBackwardKernel {
  static void Run(const double* at, const double* w, double* beta) {
    FixedForward<N>::Backward(at, w, beta);
  }
};

// beta_i = Sigma_j A_ij w_j (Rabiner eq. 25, scaled), dense or over the successors of i.
inline void Backward(const StateChain& chain, const double* w, double* beta) {
  const Eigen::Index n = chain.num_states();
  if (!chain.uses_sparse_kernels()) {
    if (n >= 2 &&
        DispatchFixed<FixedBackwardKernel>(n, chain.lane_transitions_transposed(), w, beta))
      return;
    Eigen::Map<Eigen::VectorXd>(beta, n).noalias() =
        chain.transitions() * Eigen::Map<const Eigen::VectorXd>(w, n);
    return;
  }
  const SparseTransitions& s = chain.sparse_transitions();
  const int32_t* off = s.row_offsets.data();
  const int32_t* dst = s.row_targets.data();
  const double* val = s.row_values.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    double sum = 0.0;
    for (int32_t k = off[i]; k < off[i + 1]; ++k) sum += val[k] * w[dst[k]];
    beta[i] = sum;
  }
}

}  // namespace apprentice::models::internal
