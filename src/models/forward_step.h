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

// State of the forward pass at one frame.
struct FrameResult {
  double log_scale;  // log c_t; −inf when the frame is impossible.
};

// α̂_t from pred (α̂_{t−1} A, or π) and L_t. `scaled` (n doubles, required)
// receives exp(L_tj) / c_t.
inline FrameResult ForwardFrame(const double* pred, const double* l, Eigen::Index n, double* alpha,
                                double* scaled) {
  Eigen::Map<const Eigen::ArrayXd> lv(l, n), pv(pred, n);
  Eigen::Map<Eigen::ArrayXd> av(alpha, n), bv(scaled, n);
  const double m = lv.maxCoeff();
  if (std::isnan(lv.sum())) throw InvalidArgument("log-likelihood matrix holds NaN");
  if (m == kNegInf) return {kNegInf};
  // Vectorised exp; Eigen's clamps below −709.78 (giving 5.6e-309, not 0), so
  // those few entries are redone with std::exp, which is exact there (0 for −∞).
  bv = lv - m;
  const bool tiny = bv.minCoeff() < -708.0;
  bv = bv.exp();
  if (tiny) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (l[j] - m < -708.0) bv(j) = std::exp(l[j] - m);
    }
  }
  av = pv * bv;
  double s = av.sum();
  if (s > kFastPathFloor) {
    const double inv = 1.0 / s;
    av *= inv;
    bv *= inv;
    return {m + std::log(s)};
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
  for (Eigen::Index j = 0; j < n; ++j)
    scaled[j] = std::exp(std::min(l[j] - log_scale, kMaxLogScaled));
  return {log_scale};
}

// Small chains: a dynamic-size Eigen matrix–vector product costs more in
// dispatch and blocking than the N² multiply-adds of an 8-state chain (perf on
// the harness's W3, N = 8: 29 % of the time inside Eigen's general GEMV). For
// N ≤ kMaxFixedStates the product is instantiated at a fixed size, which Eigen
// unrolls and vectorises; the result is still one fixed order of operations
// per N, so it does not depend on the data or the thread count.
inline constexpr Eigen::Index kMaxFixedStates = 16;

template <int N>
void PredictFixed(const double* transitions, const double* alpha, double* pred) {
  Eigen::Map<Eigen::Matrix<double, N, 1>>(pred).noalias() =
      Eigen::Map<const Eigen::Matrix<double, N, N>>(transitions)
          .transpose()
          .lazyProduct(Eigen::Map<const Eigen::Matrix<double, N, 1>>(alpha));
}

// Calls kernel<N>(args...) for 2 ≤ n ≤ kMaxFixedStates; false otherwise.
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
#undef APPRENTICE_FIXED_CASE
    default:
      return false;
  }
}

template <int N>
struct PredictKernel {
  static void Run(const double* a, const double* x, double* y) { PredictFixed<N>(a, x, y); }
};

// pred_j = Σ_i α̂_i A_ij.
inline void Predict(const Eigen::MatrixXd& transitions, const double* alpha, double* pred) {
  const Eigen::Index n = transitions.rows();
  if (DispatchFixed<PredictKernel>(n, transitions.data(), alpha, pred)) return;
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
// For dense chains of N ≤ kMaxFixedStates states the whole forward step —
// prediction from the chain's lane-padded transitions, the frame's maximum,
// exp, product, sum and scaling — runs on whole Lanes at a compile-time N
// (perf on the harness's W1/W3/W5, N = 15/8/10: the dynamic-size Eigen passes
// of ForwardFrame, each with its own loop and remainder, cost more than the
// arithmetic). Anything out of the ordinary — NaN, an impossible frame, a
// dynamic range past exp's (−708), a sum below kFastPathFloor — is handed to
// ForwardFrame, which handles it in the log domain. Batch (hmm.cc) and
// streaming (online.cc) both step through ForwardStepFixed, so streaming
// still equals batch exactly.
template <int N>
struct FixedForward {
  static constexpr int kBlocks = (N + kLanes - 1) / kLanes;
  static constexpr int kPadded = kBlocks * kLanes;

  // pred = π (prev == nullptr) or α̂_{t−1} A (padded row-major A, N × kPadded).
  static FrameResult Step(const double* padded_a, const double* initial, const double* prev,
                          const double* l, double* alpha, double* scaled) {
    alignas(64) double pred[kPadded], lb[kPadded];
    Predict(padded_a, initial, prev, pred);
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
      return ForwardFrame(pred, l, N, alpha, scaled);
    }
    Lanes e[kBlocks];
    for (int b = 0; b < kBlocks; ++b) e[b] = ExpLanes(LoadLanes(lb + b * kLanes) - m);
    const double log_s = Finish(pred, e, alpha, scaled);
    if (log_s == kNegInf) return ForwardFrame(pred, l, N, alpha, scaled);
    return {m + log_s};
  }

  // The same step from likelihoods p(x_t | j) themselves (emissions whose
  // values are probabilities, e.g. categorical): no exp and no maximum. An
  // underflowing frame is redone by ForwardFrame on log p.
  static FrameResult StepLinear(const double* padded_a, const double* initial, const double* prev,
                                const double* p, double* alpha, double* scaled) {
    alignas(64) double pred[kPadded], pb[kPadded];
    Predict(padded_a, initial, prev, pred);
    for (int j = 0; j < kPadded; ++j) pb[j] = j < N ? p[j] : 0.0;
    Lanes e[kBlocks];
    for (int b = 0; b < kBlocks; ++b) e[b] = LoadLanes(pb + b * kLanes);
    const double log_s = Finish(pred, e, alpha, scaled);
    if (log_s != kNegInf) return {log_s};
    double l[N];
    for (int j = 0; j < N; ++j) l[j] = std::log(p[j]);
    return ForwardFrame(pred, l, N, alpha, scaled);
  }

 private:
  static void Predict(const double* padded_a, const double* initial, const double* prev,
                      double* pred) {
    if (prev == nullptr) {
      for (int j = 0; j < kPadded; ++j) pred[j] = j < N ? initial[j] : 0.0;
      return;
    }
    Lanes acc[kBlocks];
    for (int b = 0; b < kBlocks; ++b) acc[b] = Broadcast(0.0);
    for (int i = 0; i < N; ++i) {
      const Lanes ai = Broadcast(prev[i]);
      for (int b = 0; b < kBlocks; ++b)
        acc[b] += ai * LoadLanes(padded_a + i * kPadded + b * kLanes);
    }
    for (int b = 0; b < kBlocks; ++b) StoreLanes(pred + b * kLanes, acc[b]);
  }

  // α̂ = pred ⊙ e / s and e / s for s = Σ pred ⊙ e; returns log s, or −inf
  // (nothing written) when s is below kFastPathFloor.
  static double Finish(const double* pred, const Lanes* e, double* alpha, double* scaled) {
    Lanes a[kBlocks];
    Lanes total = Broadcast(0.0);
    for (int b = 0; b < kBlocks; ++b) {
      a[b] = LoadLanes(pred + b * kLanes) * e[b];
      total += a[b];
    }
    double s = 0.0;
    for (int k = 0; k < kLanes; ++k) s += total[k];
    if (!(s > kFastPathFloor)) return kNegInf;
    const Lanes inv = Broadcast(1.0 / s);
    alignas(64) double out[kPadded];
    for (int b = 0; b < kBlocks; ++b) StoreLanes(out + b * kLanes, a[b] * inv);
    for (int j = 0; j < N; ++j) alpha[j] = out[j];
    for (int b = 0; b < kBlocks; ++b) StoreLanes(out + b * kLanes, e[b] * inv);
    for (int j = 0; j < N; ++j) scaled[j] = out[j];
    return std::log(s);
  }

 public:
  // β_i = Σ_j A_ij w_j from the padded transpose (row j = column j of A).
  static void Backward(const double* padded_at, const double* w, double* beta) {
    Lanes acc[kBlocks];
    for (int b = 0; b < kBlocks; ++b) acc[b] = Broadcast(0.0);
    for (int j = 0; j < N; ++j) {
      const Lanes wj = Broadcast(w[j]);
      for (int b = 0; b < kBlocks; ++b)
        acc[b] += wj * LoadLanes(padded_at + j * kPadded + b * kLanes);
    }
    alignas(64) double out[kPadded];
    for (int b = 0; b < kBlocks; ++b) StoreLanes(out + b * kLanes, acc[b]);
    for (int i = 0; i < N; ++i) beta[i] = out[i];
  }
};

// Whether a chain runs the fixed-size kernels (dense, 2 ≤ N ≤ kMaxFixedStates).
inline bool UsesFixedKernels(const StateChain& chain) {
  return !chain.uses_sparse_kernels() && chain.num_states() >= 2 &&
         chain.num_states() <= kMaxFixedStates;
}

template <int N>
struct FixedStepKernel {
  static void Run(const StateChain* chain, const double* prev, const double* l, double* alpha,
                  double* scaled, FrameResult* result) {
    *result = FixedForward<N>::Step(chain->lane_transitions().data(), chain->initial().data(), prev,
                                    l, alpha, scaled);
  }
};

// One forward step on any chain: π (prev == nullptr) or α̂_{t−1} A, then the
// frame. The streaming filter's entry point; the batch loops in hmm.cc
// dispatch once per sequence instead, into the same FixedForward<N>::Step.
inline FrameResult ForwardStep(const StateChain& chain, const double* prev, const double* l,
                               double* alpha, double* scaled, double* pred) {
  if (UsesFixedKernels(chain)) {
    FrameResult r;
    DispatchFixed<FixedStepKernel>(chain.num_states(), &chain, prev, l, alpha, scaled, &r);
    return r;
  }
  const Eigen::Index n = chain.num_states();
  if (prev == nullptr) {
    for (Eigen::Index j = 0; j < n; ++j) pred[j] = chain.initial()(j);
  } else {
    Predict(chain, prev, pred);
  }
  return ForwardFrame(pred, l, n, alpha, scaled);
}

template <int N>
struct FixedBackwardKernel {
  static void Run(const double* at, const double* w, double* beta) {
    FixedForward<N>::Backward(at, w, beta);
  }
};

// β_i = Σ_j A_ij w_j (Rabiner eq. 25, scaled), dense or over the successors of i.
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
