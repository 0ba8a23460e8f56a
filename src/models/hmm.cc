// SPDX-License-Identifier: Apache-2.0
// The recursions of the HMM engine, over the per-frame log-likelihood matrix.
//
// Scaling (Rabiner 1989 section V.A, eqs. 91-94): alpha^_t = alpha_t / Pi_{s<=t} c_s with c_t the
// frame normaliser, so log p(x) = Sigma_t log c_t. Each frame first tries the fast
// form a_j = pred_j * exp(L_tj - max_j L_tj) (one exp per state, no log); if
// that sum underflows -- a reachable state whose emission is far below an
// unreachable one, as in left-to-right models -- the frame is redone in the log
// domain, so the result is exact at any length and any dynamic range.

#include "apprentice/models/hmm.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "forward_step.h"
#include "lanes.h"

namespace apprentice::models {
namespace {

using internal::Broadcast;
using internal::ForwardFrame;
using internal::FrameResult;
using internal::kLanes;
using internal::kNegInf;
using internal::LaneBits;
using internal::Lanes;
using internal::LoadLanes;
using internal::Predict;
using internal::StoreLanes;

void CheckProbabilities(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* what) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!(m(r, c) >= 0.0 && m(r, c) <= 1.0)) {
        throw InvalidArgument(
            fmt::format("{}({}, {}) is {}, expected a probability in [0, 1]", what, r, c, m(r, c)));
      }
    }
  }
}

void CheckInput(const StateChain& chain, const LogLikelihoodMatrix& loglik) {
  if (loglik.cols() != chain.num_states()) {
    throw InvalidArgument(fmt::format("log-likelihood matrix has {} columns, expected {} (states)",
                                      loglik.cols(), chain.num_states()));
  }
  if (loglik.rows() == 0) throw InvalidArgument("empty sequence, expected at least one frame");
}

}  // namespace

StateChain::StateChain(Eigen::VectorXd initial, Eigen::MatrixXd transitions,
                       std::optional<Eigen::VectorXd> exit, TransitionKernel kernel)
    : initial_(std::move(initial)),
      transitions_(std::move(transitions)),
      exit_(std::move(exit)),
      kernel_(kernel) {
  const Eigen::Index n = initial_.size();
  if (n < 1) throw InvalidArgument("a state chain needs at least one state");
  if (transitions_.rows() != n || transitions_.cols() != n) {
    throw InvalidArgument(fmt::format("transitions are {}×{}, expected {}×{}", transitions_.rows(),
                                      transitions_.cols(), n, n));
  }
  CheckProbabilities(initial_.transpose(), "initial");
  CheckProbabilities(transitions_, "transitions");
  if (exit_) {
    if (exit_->size() != n) {
      throw InvalidArgument(fmt::format("exit has {} entries, expected {}", exit_->size(), n));
    }
    CheckProbabilities(exit_->transpose(), "exit");
  }
  if (std::abs(initial_.sum() - 1.0) > 1e-9) {
    throw InvalidArgument(
        fmt::format("initial probabilities sum to {:.12g}, expected 1", initial_.sum()));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double sum = transitions_.row(i).sum() + (exit_ ? (*exit_)(i) : 0.0);
    if (std::abs(sum - 1.0) > 1e-9) {
      throw InvalidArgument(fmt::format("transition row {} sums to {:.12g}{}, expected 1", i, sum,
                                        exit_ ? " with its exit probability" : ""));
    }
  }
  IndexNonzeros();
}

void StateChain::IndexNonzeros() {
  // Both CSR layouts in one pass each; entries ascend in the other index, so
  // sums and Viterbi ties run in the same order as the dense loops.
  const Eigen::Index n = num_states();
  SparseTransitions& s = sparse_;
  s.row_offsets.assign(static_cast<size_t>(n + 1), 0);
  s.col_offsets.assign(static_cast<size_t>(n + 1), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (transitions_(i, j) != 0.0) {
        s.row_targets.push_back(static_cast<int32_t>(j));
        s.row_values.push_back(transitions_(i, j));
      }
    }
    s.row_offsets[static_cast<size_t>(i + 1)] = static_cast<int32_t>(s.row_targets.size());
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (transitions_(i, j) != 0.0) {
        s.col_sources.push_back(static_cast<int32_t>(i));
        s.col_values.push_back(transitions_(i, j));
        s.col_log_values.push_back(std::log(transitions_(i, j)));
      }
    }
    s.col_offsets[static_cast<size_t>(j + 1)] = static_cast<int32_t>(s.col_sources.size());
  }
  sparse_kernels_ = kernel_ == TransitionKernel::kSparse ||
                    (kernel_ == TransitionKernel::kAuto && PrefersSparse(n, s.nonzeros()));
  if (n <= internal::kMaxFixedStates) {
    const Eigen::Index padded = internal::PaddedToLanes(n);
    lane_transitions_.assign(static_cast<size_t>(2 * n * padded), 0.0);
    double* rows = lane_transitions_.data();
    double* cols = rows + n * padded;
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        rows[i * padded + j] = transitions_(i, j);
        cols[j * padded + i] = transitions_(i, j);
      }
    }
  }
}

Eigen::MatrixXd ExpectedTransitionMatrix(const StateChain& chain, const Posteriors& posteriors) {
  const Eigen::Index n = chain.num_states();
  if (posteriors.expected_transitions.rows() == n && posteriors.expected_transitions.cols() == n) {
    return posteriors.expected_transitions;
  }
  const SparseTransitions& s = chain.sparse_transitions();
  if (posteriors.expected_transition_values.size() != s.nonzeros()) {
    throw InvalidArgument(fmt::format(
        "posteriors hold {} expected transition values and a {}×{} matrix, expected {} values "
        "(the chain's non-zero transitions) or a {}×{} matrix",
        posteriors.expected_transition_values.size(), posteriors.expected_transitions.rows(),
        posteriors.expected_transitions.cols(), s.nonzeros(), n, n));
  }
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int32_t k = s.row_offsets[static_cast<size_t>(i)];
         k < s.row_offsets[static_cast<size_t>(i + 1)]; ++k) {
      out(i, s.row_targets[static_cast<size_t>(k)]) = posteriors.expected_transition_values(k);
    }
  }
  return out;
}

void CheckSameStates(Eigen::Index chain_states, Eigen::Index emission_states) {
  if (chain_states != emission_states) {
    throw InvalidArgument(
        fmt::format("the chain has {} states and the emission {}, expected the same", chain_states,
                    emission_states));
  }
}

namespace {

// The forward pass of a whole sequence at a fixed N, from log-likelihoods or
// (`linear`) likelihoods: with `keep`, row t of alpha^ (T x N) and of e = exp(L) / c
// go to `alpha` and `scaled`; without, only alpha^ of the last frame (N) to `alpha`. Returns Sigma
// log c_t, -inf with *failed set to the frame where the sequence became impossible.
template <int N>
struct FixedForwardPass {
  static void Run(const StateChain* chain, const LogLikelihoodMatrix* loglik, bool linear,
                  bool keep, double* alpha, double* scaled, Eigen::Index* failed, double* total,
                  bool* lifted) {
    const double* a = chain->lane_transitions().data();
    const double* initial = chain->initial().data();
    constexpr int kPadded = internal::FixedForward<N>::kPadded;
    alignas(64) double state[2][kPadded];  // a_t, alternating
    double inv[2] = {1.0, 1.0};
    internal::LogScaleSum sum;
    bool any_lifted = false;
    const Eigen::Index frames = loglik->rows();
    // One loop per form of the input, so that each inlines its own step.
    auto pass = [&]<bool kLinear>() -> bool {
      for (Eigen::Index t = 0; t < frames; ++t) {
        const int cur = static_cast<int>(t & 1);
        const internal::FrameScale c = internal::FixedForward<N>::template Step<kLinear>(
            a, initial, t == 0 ? nullptr : state[1 - cur], inv[1 - cur], loglik->row(t).data(),
            state[cur], &inv[cur], keep ? alpha + t * N : nullptr, keep ? scaled + t * N : nullptr);
        if (c.offset == kNegInf) {
          *failed = t;
          *total = kNegInf;
          return false;
        }
        any_lifted |= c.lifted;
        sum.Add(c);
      }
      return true;
    };
    const bool passed =
        linear ? pass.template operator()<true>() : pass.template operator()<false>();
    *lifted = any_lifted;
    if (!passed) return;
    *failed = -1;
    *total = sum.Total();
    if (!keep) {
      // alpha^ of the last frame, for the exit probabilities.
      const int last = static_cast<int>((frames - 1) & 1);
      for (int j = 0; j < N; ++j) alpha[j] = state[last][j] * inv[last];
    }
  }
};

// Two sequences' forward passes (without the T x N outputs) in one loop:
// each sequence takes exactly FixedForwardPass's steps, so its result is the
// same bit for bit, but the two frame-to-frame dependency chains are
// independent and the CPU overlaps them (at N <= 16 one chain leaves most of
// the core idle: W3, N = 8, 3.8 -> 2.3 ms for its 500 sequences).
template <int N>
struct FixedForwardPair {
  static void Run(const StateChain* chain, const LogLikelihoodMatrix* first,
                  const LogLikelihoodMatrix* second, bool linear, double* alpha_first,
                  double* alpha_second, double* totals, bool* lifted) {
    const double* a = chain->lane_transitions().data();
    const double* initial = chain->initial().data();
    constexpr int kPadded = internal::FixedForward<N>::kPadded;
    const LogLikelihoodMatrix* in[2] = {first, second};
    double* alpha_out[2] = {alpha_first, alpha_second};
    alignas(64) double state[2][2][kPadded];  // [sequence][alternating frame]
    double inv[2][2] = {{1.0, 1.0}, {1.0, 1.0}};
    internal::LogScaleSum sum[2];
    bool alive[2] = {true, true};
    const Eigen::Index frames[2] = {first->rows(), second->rows()};
    const Eigen::Index longest = std::max(frames[0], frames[1]);
    auto pass = [&]<bool kLinear>() {
      for (Eigen::Index t = 0; t < longest; ++t) {
        const int cur = static_cast<int>(t & 1);
        for (int q = 0; q < 2; ++q) {
          if (t >= frames[q] || !alive[q]) continue;
          const internal::FrameScale c = internal::FixedForward<N>::template Step<kLinear>(
              a, initial, t == 0 ? nullptr : state[q][1 - cur], inv[q][1 - cur],
              in[q]->row(t).data(), state[q][cur], &inv[q][cur], nullptr, nullptr);
          if (c.offset == kNegInf) {
            alive[q] = false;
            continue;
          }
          lifted[q] |= c.lifted;
          sum[q].Add(c);
        }
      }
    };
    if (linear) {
      pass.template operator()<true>();
    } else {
      pass.template operator()<false>();
    }
    for (int q = 0; q < 2; ++q) {
      totals[q] = alive[q] ? sum[q].Total() : kNegInf;
      const int last = static_cast<int>((frames[q] - 1) & 1);
      for (int j = 0; j < N; ++j) alpha_out[q][j] = state[q][last][j] * inv[q][last];
    }
  }
};

// Eight sequences' forward passes on probability-space input (FrameLikelihoods),
// one sequence per lane of a vector: lane q of a[j] holds a_t(j) of sequence q.
// Each lane does FixedForward<N>::Step<true>'s arithmetic in Step's order --
// the four interleaved partial sums of MatrixVector and their tree, the
// product with inv_{t-1} and with the frame's likelihoods, the lanes' sum
// tree of HorizontalSum, 1 / s, LogScaleSum -- so every sequence's result is
// the same bit for bit as its pass alone. What changes is the shape of the
// work: a transition probability is broadcast from memory once for eight
// sequences (Step broadcasts each state of a_{t-1} out of a register, a
// shuffle per state and frame), the normalisation is one vector division
// for eight sequences instead of a horizontal sum and a scalar division on
// each chain, and eight independent frame-to-frame chains overlap (W3, N = 8:
// the pair loop spent ~20 cycles per frame and sequence on that chain).
// `rows(q, t)` points to frame t of lane q's kPadded likelihoods (padding
// 0), gathered here by Transpose8. The lanes run together to the shortest
// length, then each on its own through Step; a lane whose frame sum
// underflows (or a dead one) takes that frame through Step, which hands it
// to its log-domain fallback. Writes Sigma log c_t (-inf once a frame is
// impossible), whether a frame was lifted, and alpha^ of each lane's last
// frame (N per lane).
template <int N>
struct FixedForwardLanes {
  using Step = internal::FixedForward<N>;
  static constexpr int kPadded = Step::kPadded;
  static constexpr int kBlocks = Step::kBlocks;

  template <bool kLinear, class Rows>
  static void Run(const StateChain& chain, const Eigen::Index* frames, const Rows& rows,
                  double* totals, bool* lifted, double* last_alpha) {
    const double* trans = chain.lane_transitions().data();
    const double* initial = chain.initial().data();
    Eigen::Index common = frames[0];
    for (int q = 1; q < kLanes; ++q) common = std::min(common, frames[q]);
    Lanes a[kPadded];
    for (Lanes& v : a) v = Broadcast(0.0);
    Lanes inv = Broadcast(1.0);
    alignas(64) double sum[kLanes] = {}, product[kLanes];
    for (double& p : product) p = 1.0;
    unsigned alive = (1u << kLanes) - 1, lifted_bits = 0;
    for (Eigen::Index t = 0; t < common; ++t) {
      Lanes e[kPadded], next[kPadded];
      Emissions(rows, t, e);
      // Log-likelihood input: Step's checks and e = exp(L - max L), offset max L.
      Lanes offset = Broadcast(0.0);
      unsigned unusual = 0;
      if constexpr (!kLinear) {
        Lanes hi = e[0], lo = e[0], lsum = Broadcast(0.0) + e[0];
        for (int j = 1; j < N; ++j) {
          hi = e[j] > hi ? e[j] : hi;
          lo = e[j] < lo ? e[j] : lo;
          lsum += e[j];
        }
        unusual =
            LaneBits((lsum != lsum) | (hi == Broadcast(kNegInf)) | (lo - hi < Broadcast(-708.0)));
        for (int j = 0; j < N; ++j) e[j] = internal::ExpLanes(e[j] - hi);
        offset = hi;
      }
      if (t == 0) {
        for (int j = 0; j < kPadded; ++j)
          next[j] = j < N ? Broadcast(initial[j]) * e[j] : Broadcast(0.0);
      } else {
        Predict(trans, a, inv, next);
        for (int j = 0; j < N; ++j) next[j] = next[j] * e[j];
        for (int j = N; j < kPadded; ++j) next[j] = Broadcast(0.0);
      }
      // HorizontalSum of Step's block total, lane by lane.
      Lanes v[kLanes];
      for (int k = 0; k < kLanes; ++k) {
        v[k] = Broadcast(0.0) + next[k];
        for (int b = 1; b < kBlocks; ++b) v[k] += next[b * kLanes + k];
      }
      const Lanes s = ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]));
      const unsigned slow = (~LaneBits(s > Broadcast(internal::kFastPathFloor)) | unusual) & alive;
      if (slow != 0) {
        SlowFrame<kLinear>(trans, initial, rows, t, slow, s, offset, a, inv, next, sum, product,
                           alive, lifted_bits);
        continue;
      }
      inv = Broadcast(1.0) / s;
      lifted_bits |= LaneBits(s < Broadcast(internal::kLiftedFactor));
      // LogScaleSum::Add({offset, s}) per lane (the offset is 0 for linear input).
      if constexpr (!kLinear) StoreLanes(sum, LoadLanes(sum) + offset);
      const Lanes p = LoadLanes(product) * s;
      StoreLanes(product, p);
      for (unsigned fold = LaneBits((p < Broadcast(1e-20)) | (p > Broadcast(1e20))) & alive;
           fold != 0; fold &= fold - 1) {
        const int q = std::countr_zero(fold);
        internal::LogScaleSum lane(sum[q], product[q]);
        lane.Add({0.0, 1.0});
        sum[q] = lane.sum();
        product[q] = lane.product();
      }
      for (int j = 0; j < kPadded; ++j) a[j] = next[j];
    }
    // Each lane on its own from here (sequences longer than the shortest).
    alignas(64) double lanes_a[kPadded][kLanes], lanes_inv[kLanes];
    for (int j = 0; j < kPadded; ++j) StoreLanes(lanes_a[j], a[j]);
    StoreLanes(lanes_inv, inv);
    for (int q = 0; q < kLanes; ++q) {
      bool dead = (alive >> q & 1u) == 0, any_lifted = (lifted_bits >> q & 1u) != 0;
      internal::LogScaleSum lane(sum[q], product[q]);
      alignas(64) double state[2][kPadded];
      double state_inv[2] = {lanes_inv[q], 1.0};
      for (int j = 0; j < kPadded; ++j) state[0][j] = lanes_a[j][q];
      int cur = 0;
      for (Eigen::Index t = common; t < frames[q] && !dead; ++t) {
        const internal::FrameScale c =
            Step::template Step<kLinear>(trans, initial, state[cur], state_inv[cur], rows(q, t),
                                         state[1 - cur], &state_inv[1 - cur], nullptr, nullptr);
        cur = 1 - cur;
        dead = c.offset == kNegInf;
        any_lifted |= c.lifted;
        lane.Add(c);
      }
      totals[q] = dead ? kNegInf : lane.Total();
      lifted[q] = any_lifted;
      for (int j = 0; j < N; ++j) last_alpha[q * N + j] = state[cur][j] * state_inv[cur];
    }
  }

 private:
  // e[j] = lane q's value j at frame t, q = 0..7.
  template <class Rows>
  [[gnu::always_inline]] static void Emissions(const Rows& rows, Eigen::Index t, Lanes* e) {
    const double* r[kLanes];
    for (int q = 0; q < kLanes; ++q) r[q] = rows(q, t);
    for (int b = 0; b < kBlocks; ++b) {
      Lanes block[kLanes];
      for (int q = 0; q < kLanes; ++q) block[q] = LoadLanes(r[q] + b * kLanes);
      internal::Transpose8(block, e + b * kLanes);
    }
  }

  // next[j] = (Sigma_i a[i] A_ij) * inv in MatrixVector's order (i mod 4 sums, then their tree).
  [[gnu::always_inline]] static void Predict(const double* trans, const Lanes* a, Lanes inv,
                                             Lanes* next) {
    for (int j = 0; j < N; ++j) {
      Lanes acc[4] = {Broadcast(0.0), Broadcast(0.0), Broadcast(0.0), Broadcast(0.0)};
      for (int i = 0; i < N; ++i) acc[i % 4] += a[i] * Broadcast(trans[i * kPadded + j]);
      next[j] = ((acc[0] + acc[2]) + (acc[1] + acc[3])) * inv;
    }
  }

  // A frame where the lanes of `slow` cannot take the fast path: those run
  // Step from their a_{t-1}, inv_{t-1} (its fallback); the others finish the
  // fast path lane by lane, as the vector code would.
  template <bool kLinear, class Rows>
  [[gnu::noinline]] static void SlowFrame(const double* trans, const double* initial,
                                          const Rows& rows, Eigen::Index t, unsigned slow, Lanes s,
                                          Lanes offset, Lanes* a, Lanes& inv, const Lanes* next,
                                          double* sum, double* product, unsigned& alive,
                                          unsigned& lifted_bits) {
    alignas(64) double prev[kPadded][kLanes], out[kPadded][kLanes], prev_inv[kLanes],
        out_inv[kLanes], lane_s[kLanes], lane_offset[kLanes];
    StoreLanes(lane_offset, offset);
    for (int j = 0; j < kPadded; ++j) {
      StoreLanes(prev[j], a[j]);
      StoreLanes(out[j], next[j]);
    }
    StoreLanes(prev_inv, inv);
    StoreLanes(lane_s, s);
    for (int q = 0; q < kLanes; ++q) {
      out_inv[q] = 1.0;
      if ((alive >> q & 1u) == 0) continue;
      internal::LogScaleSum lane(sum[q], product[q]);
      if ((slow >> q & 1u) != 0) {
        alignas(64) double from[kPadded], to[kPadded];
        for (int j = 0; j < kPadded; ++j) from[j] = prev[j][q];
        const internal::FrameScale c =
            Step::template Step<kLinear>(trans, initial, t == 0 ? nullptr : from, prev_inv[q],
                                         rows(q, t), to, &out_inv[q], nullptr, nullptr);
        if (c.offset == kNegInf) {
          alive &= ~(1u << q);
          for (int j = 0; j < kPadded; ++j) out[j][q] = 0.0;
          out_inv[q] = 1.0;
          continue;
        }
        for (int j = 0; j < kPadded; ++j) out[j][q] = to[j];
        lifted_bits |= c.lifted ? 1u << q : 0u;
        lane.Add(c);
      } else {
        out_inv[q] = 1.0 / lane_s[q];
        lifted_bits |= lane_s[q] < internal::kLiftedFactor ? 1u << q : 0u;
        lane.Add({lane_offset[q], lane_s[q]});
      }
      sum[q] = lane.sum();
      product[q] = lane.product();
    }
    for (int j = 0; j < kPadded; ++j) a[j] = LoadLanes(out[j]);
    inv = LoadLanes(out_inv);
  }
};

// Symbol sequences through FixedForwardLanes, eight at a time, the
// likelihoods looked up in `table` ((M + 1) rows of kPadded values: symbol
// m's p(m | j), zero padding, the last row 1 for a missing frame) inside the
// pass. out[order[k]] = log p(x), or NaN where Forward() would take the log
// domain (an impossible or lifted frame, no mass at the exits).
template <int N>
struct FixedSymbolForward {
  static void Run(const StateChain* chain, const double* table, uint32_t missing_row,
                  std::span<const std::span<const int32_t>> xs, const size_t* order, size_t count,
                  double* out) {
    constexpr int kPadded = internal::FixedForward<N>::kPadded;
    for (size_t begin = 0; begin < count; begin += kLanes) {
      // A short last group repeats its last sequence in the spare lanes.
      const int32_t* x[kLanes];
      Eigen::Index frames[kLanes];
      for (int q = 0; q < kLanes; ++q) {
        const size_t k = order[std::min(begin + static_cast<size_t>(q), count - 1)];
        x[q] = xs[k].data();
        frames[q] = static_cast<Eigen::Index>(xs[k].size());
      }
      auto rows = [&](int q, Eigen::Index t) {
        // -1 (missing) wraps to the largest uint32_t, clamped to the row of ones.
        return table + std::min(static_cast<uint32_t>(x[q][t]), missing_row) * kPadded;
      };
      double totals[kLanes], last_alpha[kLanes * N];
      bool lifted[kLanes];
      FixedForwardLanes<N>::template Run<true>(*chain, frames, rows, totals, lifted, last_alpha);
      for (int q = 0; q < kLanes && begin + static_cast<size_t>(q) < count; ++q) {
        double total = totals[q];
        if (total == kNegInf || lifted[q]) {
          total = std::numeric_limits<double>::quiet_NaN();
        } else if (chain->exit()) {
          // As Forward(): the same Eigen dot over a VectorXd.
          Eigen::VectorXd alpha = Eigen::Map<const Eigen::VectorXd>(last_alpha + q * N, N);
          const double s = alpha.dot(*chain->exit());
          total = s > 0.0 ? total + std::log(s) : std::numeric_limits<double>::quiet_NaN();
        }
        out[order[begin + static_cast<size_t>(q)]] = total;
      }
    }
  }
};

// Eight matrices (log-likelihoods, or likelihoods when `linear`) through
// FixedForwardLanes, which loads kPadded values from each row: rows are read
// in place but for each matrix's last kTail, whose kPadded values would run
// past the matrix (N may not fill whole Lanes); those are copied beside zero
// padding.
template <int N>
struct FixedMatrixForward {
  static void Run(const StateChain* chain, const LogLikelihoodMatrix* const* group, bool linear,
                  double* totals, bool* lifted, double* last_alpha) {
    constexpr int kPadded = internal::FixedForward<N>::kPadded;
    // Row t is read in place when t * N + kPadded <= T * N, i.e. for every
    // t < T - kTail.
    constexpr Eigen::Index kTail = (kPadded + N - 1) / N;
    Eigen::Index frames[kLanes];
    Eigen::Index first_copied[kLanes];
    alignas(64) double tail[kLanes][kTail][kPadded] = {};
    for (int q = 0; q < kLanes; ++q) {
      frames[q] = group[q]->rows();
      first_copied[q] = std::max<Eigen::Index>(0, frames[q] - kTail);
      for (Eigen::Index t = first_copied[q]; t < frames[q]; ++t) {
        std::copy_n(group[q]->row(t).data(), N, tail[q][t - first_copied[q]]);
      }
    }
    auto rows = [&](int q, Eigen::Index t) -> const double* {
      return t < first_copied[q] ? group[q]->data() + t * N : tail[q][t - first_copied[q]];
    };
    if (linear) {
      FixedForwardLanes<N>::template Run<true>(*chain, frames, rows, totals, lifted, last_alpha);
    } else {
      FixedForwardLanes<N>::template Run<false>(*chain, frames, rows, totals, lifted, last_alpha);
    }
  }
};

// Whether a chain runs FixedForwardLanes: the fixed-size kernels, at most 16
// states (two Lanes; past that a[] and the partial sums spill the registers,
// W2, N = 30: 23.8 -> 28.0 ms against the pairs).
bool UsesLaneKernels(const StateChain& chain) {
  return internal::UsesFixedKernels(chain) && chain.num_states() <= 2 * kLanes;
}

// FrameLikelihoods must hold probabilities (one vectorised pass; the loop
// only runs to name the first bad entry).
void CheckLikelihoods(const StateChain& chain, const LogLikelihoodMatrix& p) {
  CheckInput(chain, p);
  if ((p.array() >= 0.0 && p.array() <= 1.0).all()) return;
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    for (Eigen::Index j = 0; j < p.cols(); ++j) {
      if (!(p(t, j) >= 0.0 && p(t, j) <= 1.0)) {
        throw InvalidArgument(
            fmt::format("likelihood ({}, {}) is {}, expected a value in [0, 1]", t, j, p(t, j)));
      }
    }
  }
}

// Likelihoods checked and turned into logs, for the chains without the
// fixed-size kernels (which take them as they are).
void LogOfLikelihoods(const StateChain& chain, const LogLikelihoodMatrix& p,
                      LogLikelihoodMatrix& out) {
  CheckLikelihoods(chain, p);
  out = p.array().log();
}

// log(Sigma_k exp(v_k)) of the values `term(k)` for k in [begin, end): two
// passes, the largest term first, so no sum overflows or underflows.
template <class Term>
double LogSumExp(int32_t begin, int32_t end, const Term& term) {
  double big = kNegInf;
  for (int32_t k = begin; k < end; ++k) big = std::max(big, term(k));
  if (big == kNegInf) return kNegInf;
  double sum = 0.0;
  for (int32_t k = begin; k < end; ++k) sum += std::exp(term(k) - big);
  return big + std::log(sum);
}

// NaN is refused by the scaled passes; +inf (a degenerate density) is not a
// likelihood either, and no probability follows from it.
void CheckBelowInfinity(const LogLikelihoodMatrix& loglik) {
  if ((loglik.array() < std::numeric_limits<double>::infinity()).all()) return;
  for (Eigen::Index t = 0; t < loglik.rows(); ++t) {
    for (Eigen::Index j = 0; j < loglik.cols(); ++j) {
      if (!(loglik(t, j) < std::numeric_limits<double>::infinity())) {
        throw InvalidArgument(fmt::format(
            "log-likelihood ({}, {}) is {}, expected a finite number or -inf", t, j, loglik(t, j)));
      }
    }
  }
}

// log alpha_t of every frame into `la` (T x N), by the forward recursion in
// the log domain over the chain's non-zero transitions: exact at any dynamic
// range (an exp per transition and frame). Returns the first frame no state
// reaches, or -1.
Eigen::Index LogDomainForward(const StateChain& chain, const LogLikelihoodMatrix& loglik,
                              LogLikelihoodMatrix& la) {
  CheckBelowInfinity(loglik);
  const Eigen::Index n = chain.num_states();
  const Eigen::Index frames = loglik.rows();
  const SparseTransitions& s = chain.sparse_transitions();
  la.resize(frames, n);
  for (Eigen::Index j = 0; j < n; ++j) la(0, j) = std::log(chain.initial()(j)) + loglik(0, j);
  if (la.row(0).maxCoeff() == kNegInf) return 0;
  const int32_t* col_off = s.col_offsets.data();
  const int32_t* src = s.col_sources.data();
  const double* col_log = s.col_log_values.data();
  for (Eigen::Index t = 1; t < frames; ++t) {
    const double* prev = la.row(t - 1).data();
    double best = kNegInf;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double in = LogSumExp(col_off[j], col_off[j + 1],
                                  [&](int32_t k) { return prev[src[k]] + col_log[k]; });
      la(t, j) = in == kNegInf ? kNegInf : in + loglik(t, j);
      best = std::max(best, la(t, j));
    }
    if (best == kNegInf) return t;
  }
  return -1;
}

// log p(x) from LogDomainForward, with the exits; -inf when impossible.
double LogDomainLogLikelihood(const StateChain& chain, const LogLikelihoodMatrix& values,
                              bool linear) {
  LogLikelihoodMatrix logs, la;
  if (linear) logs = values.array().log();
  if (LogDomainForward(chain, linear ? logs : values, la) >= 0) return kNegInf;
  const double* a = la.row(la.rows() - 1).data();
  const std::optional<Eigen::VectorXd>& exit = chain.exit();
  return LogSumExp(0, static_cast<int32_t>(chain.num_states()),
                   [&](int32_t i) { return exit ? a[i] + std::log((*exit)(i)) : a[i]; });
}

// The scaled forward pass; a sequence it cannot represent -- a lifted frame
// (forward_step.h kMaxLift: mass the scaling flushed may have been the
// likely path), or one it finds impossible, which flushed mass may still
// explain -- is redone in the log domain.
double Forward(const StateChain& chain, const LogLikelihoodMatrix& loglik, bool linear) {
  CheckInput(chain, loglik);
  const Eigen::Index n = chain.num_states();
  Eigen::VectorXd alpha(n), scratch(n), pred = chain.initial();
  double total = 0.0;
  bool lifted = false;
  if (internal::UsesFixedKernels(chain)) {
    Eigen::Index failed = -1;
    internal::DispatchFixed<FixedForwardPass>(n, &chain, &loglik, linear, false, alpha.data(),
                                              static_cast<double*>(nullptr), &failed, &total,
                                              &lifted);
    if (failed >= 0) return LogDomainLogLikelihood(chain, loglik, linear);
  } else {
    internal::LogScaleSum sum;
    for (Eigen::Index t = 0; t < loglik.rows(); ++t) {
      if (t > 0) Predict(chain, alpha.data(), pred.data());
      const FrameResult f =
          ForwardFrame(pred.data(), loglik.row(t).data(), n, alpha.data(), scratch.data());
      if (f.log_scale == kNegInf) return LogDomainLogLikelihood(chain, loglik, linear);
      lifted |= f.lifted;
      sum.Add({f.log_scale, 1.0});
    }
    total = sum.Total();
  }
  if (lifted) return LogDomainLogLikelihood(chain, loglik, linear);
  if (chain.exit()) {
    const double s = alpha.dot(*chain.exit());
    if (!(s > 0.0)) return LogDomainLogLikelihood(chain, loglik, linear);
    total += std::log(s);
  }
  return total;
}

void ForwardBackwardImpl(const StateChain& chain, const LogLikelihoodMatrix& loglik, bool linear,
                         Posteriors& out, ForwardBackwardWorkspace& workspace);

}  // namespace

double ForwardLogLikelihood(const StateChain& chain, const LogLikelihoodMatrix& loglik) {
  return Forward(chain, loglik, false);
}

double ForwardLogLikelihood(const StateChain& chain, FrameLikelihoods likelihoods) {
  if (internal::UsesFixedKernels(chain)) {
    if (!likelihoods.trusted) CheckLikelihoods(chain, likelihoods.values);
    return Forward(chain, likelihoods.values, true);
  }
  LogLikelihoodMatrix logs;
  LogOfLikelihoods(chain, likelihoods.values, logs);
  return Forward(chain, logs, false);
}

size_t ForwardGroupSize(const StateChain& chain) { return UsesLaneKernels(chain) ? kLanes : 2; }

void ForwardLogLikelihoodGroup(const StateChain& chain,
                               std::span<const LogLikelihoodMatrix* const> group,
                               FrameValues values, double* out) {
  const bool linear = values != FrameValues::kLogLikelihoods;
  if (group.size() != static_cast<size_t>(kLanes) || !UsesLaneKernels(chain)) {
    size_t k = 0;
    for (; k + 1 < group.size(); k += 2) {
      const std::array<double, 2> pair =
          ForwardLogLikelihoodPair(chain, *group[k], *group[k + 1], values);
      out[k] = pair[0];
      out[k + 1] = pair[1];
    }
    if (k < group.size()) {
      out[k] = linear ? ForwardLogLikelihood(
                            chain,
                            FrameLikelihoods{*group[k], values == FrameValues::kTrustedLikelihoods})
                      : ForwardLogLikelihood(chain, *group[k]);
    }
    return;
  }
  for (const LogLikelihoodMatrix* m : group) {
    if (values == FrameValues::kLikelihoods) CheckLikelihoods(chain, *m);
    CheckInput(chain, *m);
  }
  const Eigen::Index n = chain.num_states();
  double totals[kLanes];
  bool lifted[kLanes];
  std::vector<double> alpha(static_cast<size_t>(kLanes * n));
  internal::DispatchFixed<FixedMatrixForward>(n, &chain, group.data(), linear, totals, lifted,
                                              alpha.data());
  for (int q = 0; q < kLanes; ++q) {
    // As Forward(): the exits of the last frame (the same Eigen dot over a
    // VectorXd), and the log domain for what the scaled pass cannot represent.
    const Eigen::VectorXd last = Eigen::Map<const Eigen::VectorXd>(alpha.data() + q * n, n);
    const double s = chain.exit() ? last.dot(*chain.exit()) : 1.0;
    if (totals[q] == kNegInf || lifted[q] || !(s > 0.0)) {
      out[q] = LogDomainLogLikelihood(chain, *group[static_cast<size_t>(q)], linear);
    } else {
      out[q] = chain.exit() ? totals[q] + std::log(s) : totals[q];
    }
  }
}

std::array<double, 2> ForwardLogLikelihoodPair(const StateChain& chain,
                                               const LogLikelihoodMatrix& first,
                                               const LogLikelihoodMatrix& second,
                                               FrameValues values) {
  const bool linear = values != FrameValues::kLogLikelihoods;
  if (values == FrameValues::kLikelihoods) {
    CheckLikelihoods(chain, first);
    CheckLikelihoods(chain, second);
  }
  if (!internal::UsesFixedKernels(chain)) {
    if (!linear) return {ForwardLogLikelihood(chain, first), ForwardLogLikelihood(chain, second)};
    return {ForwardLogLikelihood(chain, FrameLikelihoods{first, true}),
            ForwardLogLikelihood(chain, FrameLikelihoods{second, true})};
  }
  CheckInput(chain, first);
  CheckInput(chain, second);
  const Eigen::Index n = chain.num_states();
  Eigen::VectorXd alpha[2] = {Eigen::VectorXd(n), Eigen::VectorXd(n)};
  double totals[2];
  bool lifted[2] = {false, false};
  internal::DispatchFixed<FixedForwardPair>(n, &chain, &first, &second, linear, alpha[0].data(),
                                            alpha[1].data(), totals, lifted);
  std::array<double, 2> out{};
  const LogLikelihoodMatrix* in[2] = {&first, &second};
  for (int q = 0; q < 2; ++q) {
    // As Forward(): the exit probabilities of the last frame, and the log
    // domain for what the scaled pass cannot represent.
    double& o = out[static_cast<size_t>(q)];
    o = totals[q];
    const double s = chain.exit() ? alpha[q].dot(*chain.exit()) : 1.0;
    if (totals[q] == kNegInf || lifted[q] || !(s > 0.0)) {
      o = LogDomainLogLikelihood(chain, *in[q], linear);
    } else if (chain.exit()) {
      o += std::log(s);
    }
  }
  return out;
}

namespace {

// The indices of the sequences that are not empty and hold symbols in
// [-1, symbols) only, in order.
std::vector<size_t> ValidSymbolSequences(std::span<const std::span<const int32_t>> xs,
                                         Eigen::Index symbols) {
  std::vector<size_t> order;
  order.reserve(xs.size());
  for (size_t k = 0; k < xs.size(); ++k) {
    int32_t low = 0, high = -1;  // the extremes (a min/max reduction vectorises)
    for (const int32_t symbol : xs[k]) {
      low = std::min(low, symbol);
      high = std::max(high, symbol);
    }
    if (!xs[k].empty() && low >= -1 && high < symbols) order.push_back(k);
  }
  return order;
}

// The kernels' symbol table: (symbols + 1) rows of PaddedToLanes(n) values,
// row m = value(m, j) over states j, the last row `missing` (a missing
// frame), padding 0.
template <class Value>
std::vector<double> PaddedSymbolTable(Eigen::Index n, Eigen::Index symbols, double missing,
                                      const Value& value) {
  const Eigen::Index padded = internal::PaddedToLanes(n);
  std::vector<double> table(static_cast<size_t>((symbols + 1) * padded), 0.0);
  for (Eigen::Index m = 0; m <= symbols; ++m) {
    for (Eigen::Index j = 0; j < n; ++j) {
      table[static_cast<size_t>(m * padded + j)] = m < symbols ? value(m, j) : missing;
    }
  }
  return table;
}

// Kernel<N> over the sequences of `xs` that ValidSymbolSequences keeps; the
// others (empty ones, bad symbols) are left for the caller, whose emission
// names the error, so the kernels need no checks.
template <template <int> class Kernel, class Out>
void DispatchSymbols(const StateChain& chain, Eigen::Index symbols,
                     const std::vector<double>& table, std::span<const std::span<const int32_t>> xs,
                     Out* out) {
  const std::vector<size_t> order = ValidSymbolSequences(xs, symbols);
  if (order.empty()) return;
  internal::DispatchFixed<Kernel>(chain.num_states(), &chain, table.data(),
                                  static_cast<uint32_t>(symbols), xs,
                                  static_cast<const size_t*>(order.data()), order.size(), out);
}

}  // namespace

void SymbolForwardLogLikelihoods(const StateChain& chain, const Eigen::MatrixXd& probabilities,
                                 std::span<const std::span<const int32_t>> xs, double* out) {
  std::fill_n(out, xs.size(), std::numeric_limits<double>::quiet_NaN());
  const Eigen::Index n = chain.num_states(), symbols = probabilities.cols();
  if (!UsesLaneKernels(chain) || probabilities.rows() != n) return;
  const std::vector<double> table = PaddedSymbolTable(
      n, symbols, 1.0, [&](Eigen::Index m, Eigen::Index j) { return probabilities(j, m); });
  DispatchSymbols<FixedSymbolForward>(chain, symbols, table, xs, out);
}

Posteriors ForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& loglik) {
  Posteriors out;
  ForwardBackwardWorkspace workspace;
  ForwardBackward(chain, loglik, out, workspace);
  return out;
}

void ForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& loglik, Posteriors& out,
                     ForwardBackwardWorkspace& workspace) {
  ForwardBackwardImpl(chain, loglik, false, out, workspace);
}

void ForwardBackward(const StateChain& chain, FrameLikelihoods likelihoods, Posteriors& out,
                     ForwardBackwardWorkspace& workspace) {
  if (internal::UsesFixedKernels(chain)) {
    if (!likelihoods.trusted) CheckLikelihoods(chain, likelihoods.values);
    ForwardBackwardImpl(chain, likelihoods.values, true, out, workspace);
    return;
  }
  LogOfLikelihoods(chain, likelihoods.values, workspace.logs);
  ForwardBackwardImpl(chain, workspace.logs, false, out, workspace);
}

namespace {

// How far a scaled pass's Sigma_i gamma_t(i) may stray from 1 (rounding over
// long sequences stays orders of magnitude below) before the sequence is
// redone in the log domain. Where the scaling is exact the identity holds at
// every frame. Mass it flushed at frame u that the future needed adds a
// non-negative term to every row sum before u, so row 0's sum is p(x) over
// the scaled pass's p(x) and shows every such loss; an overflowed beta^ makes
// gamma inf or NaN, which the sum over all rows shows. So the check is row 0
// within kMaxPosteriorDrift of 1 and Sigma_t Sigma_i gamma_t(i) within
// T * kMaxPosteriorDrift of T (a horizontal sum per frame cost 2.5 % at N = 8).
constexpr double kMaxPosteriorDrift = 1e-9;

bool RowSumsHold(double first_row, double all_rows, Eigen::Index frames) {
  const auto t = static_cast<double>(frames);
  return std::abs(first_row - 1.0) <= kMaxPosteriorDrift &&  // false for NaN
         std::abs(all_rows - t) <= t * kMaxPosteriorDrift;
}

// xi can hold 0 * inf = NaN where gamma does not (an unreachable state beside
// an overflowed successor), so its sums are checked too.
bool TransitionCountsHold(const Posteriors& out) {
  return out.expected_transitions.allFinite() && out.expected_transition_values.allFinite() &&
         std::isfinite(out.log_likelihood);
}

// The backward pass of ForwardBackwardImpl at a fixed N, in one sweep:
// beta^_t = A w_{t+1} (zero where alpha^_t is), w_t = e_t .* beta^_t, gamma_t = alpha^_t .*
// beta^_t, and Sigma_t alpha^_t(i) w_{t+1}(j) accumulated as N rows of Lanes (instead of one GEMM
// over T, whose packing costs more than the products at N <= 16), then .* A. *rows_hold is
// RowSumsHold (summed here, off the recursion's dependency chain: a separate pass over gamma
// cost 30 % at N = 8).
template <int N>
struct FixedBackwardPass {
  static constexpr int kBlocks = (N + internal::kLanes - 1) / internal::kLanes;
  static constexpr int kPadded = kBlocks * internal::kLanes;
  [[gnu::noinline]] static void Run(const StateChain* chain, const double* alpha, double* w,
                                    Eigen::Index frames, double* beta, double* gamma,
                                    double* xi_out, bool* rows_hold) {
    const double* at = chain->lane_transitions_transposed();
    Lanes total = Broadcast(0.0), sum = Broadcast(0.0);  // Sigma of all rows, of row t
    Lanes xi[N][kBlocks];
    for (int i = 0; i < N; ++i) {
      for (int b = 0; b < kBlocks; ++b) xi[i][b] = Broadcast(0.0);
    }
    // Everything in padded Lanes (padding zeros): w_{t+1} in `next`, beta^_t,
    // then w_t = e_t .* beta^_t and gamma_t, copied back to the N-wide rows.
    alignas(64) double next[kPadded] = {}, row[kPadded], buffer[kPadded];
    for (int i = 0; i < kPadded; ++i) buffer[i] = i < N ? beta[i] : 0.0;  // beta^_T
    for (Eigen::Index t = frames - 1; t >= 0; --t) {
      const double* a = alpha + t * N;
      for (int i = 0; i < kPadded; ++i) row[i] = i < N ? a[i] : 0.0;
      if (t < frames - 1) {
        // Sigma_t alpha^_t(i) w_{t+1}(j), before `next` moves on to w_t.
        for (int i = 0; i < N; ++i) {
          const Lanes ai = Broadcast(a[i]);
          for (int b = 0; b < kBlocks; ++b) xi[i][b] += ai * LoadLanes(next + b * kLanes);
        }
        internal::FixedForward<N>::BackwardPadded(at, next, buffer);
        for (int b = 0; b < kBlocks; ++b) {
          // Unreachable states (alpha^ = 0): beta^ may have overflowed; unused, so 0.
          const Lanes beta_b = LoadLanes(buffer + b * kLanes);
          StoreLanes(buffer + b * kLanes,
                     LoadLanes(row + b * kLanes) == 0.0 ? Broadcast(0.0) : beta_b);
        }
      }
      double* wt = w + t * N;
      double* g = gamma + t * N;
      alignas(64) double e[kPadded], out[kPadded];
      for (int i = 0; i < kPadded; ++i) e[i] = i < N ? wt[i] : 0.0;
      sum = Broadcast(0.0);
      for (int b = 0; b < kBlocks; ++b) {
        const Lanes beta_b = LoadLanes(buffer + b * kLanes);
        StoreLanes(next + b * kLanes, LoadLanes(e + b * kLanes) * beta_b);
        const Lanes gamma_b =
            LoadLanes(row + b * kLanes) * beta_b;  // gamma_t = alpha^_t .* beta^_t
        StoreLanes(out + b * kLanes, gamma_b);
        sum += gamma_b;
      }
      total += sum;
      for (int i = 0; i < N; ++i) {
        wt[i] = next[i];
        g[i] = out[i];
      }
    }
    const Eigen::MatrixXd& transitions = chain->transitions();
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        xi_out[i + j * N] = xi[i][j / kLanes][j % kLanes] * transitions(i, j);
      }
    }
    // The loop ended at t = 0: `sum` is row 0's.
    *rows_hold = RowSumsHold(internal::HorizontalSum(sum), internal::HorizontalSum(total), frames);
  }
};

// The scaled forward-backward (Rabiner section V.A) into `out`; false when its
// posteriors do not hold (a gamma row off 1 by more than kMaxPosteriorDrift, or
// TransitionCountsHold fails), when a frame is lifted (forward_step.h
// kMaxLift; the row sums cannot show a flushed state whose scaled emission
// was clipped at e^700, since the clip hides the mass it would have restored) or the forward pass
// finds a frame it cannot reach (which the log domain then decides: the frame
// may be reachable only through states the scaling flushed to zero).
bool ScaledForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& loglik, bool linear,
                           Posteriors& out, ForwardBackwardWorkspace& workspace) {
  const Eigen::Index n = chain.num_states();
  const Eigen::Index frames = loglik.rows();
  LogLikelihoodMatrix& alpha = workspace.alpha;  // alpha^_t
  LogLikelihoodMatrix& w = workspace.scaled;     // e_t = exp(L_t) / c_t, then w_t = e_t .* beta^_t
  alpha.resize(frames, n);
  w.resize(frames, n);
  Eigen::VectorXd& pred = workspace.pred;
  pred = chain.initial();
  double total = 0.0;
  bool lifted = false;
  const bool fixed = internal::UsesFixedKernels(chain);
  if (fixed) {
    Eigen::Index failed = -1;
    internal::DispatchFixed<FixedForwardPass>(n, &chain, &loglik, linear, true, alpha.data(),
                                              w.data(), &failed, &total, &lifted);
    if (failed >= 0) return false;
  } else {
    internal::LogScaleSum sum;
    for (Eigen::Index t = 0; t < frames; ++t) {
      if (t > 0) Predict(chain, alpha.row(t - 1).data(), pred.data());
      const FrameResult f =
          ForwardFrame(pred.data(), loglik.row(t).data(), n, alpha.row(t).data(), w.row(t).data());
      if (f.log_scale == kNegInf) return false;
      lifted |= f.lifted;
      sum.Add({f.log_scale, 1.0});
    }
    total = sum.Total();
  }
  if (lifted) return false;
  Eigen::VectorXd& beta = workspace.beta;
  beta.resize(n);
  if (chain.exit()) {
    const double s = alpha.row(frames - 1).dot(chain.exit()->transpose());
    if (!(s > 0.0)) return false;
    total += std::log(s);
    beta = *chain.exit() / s;
  } else {
    beta.setOnes();
  }
  out.log_likelihood = total;
  out.gamma.resize(frames, n);
  if (fixed) {
    out.expected_transition_values.resize(0);
    out.expected_transitions.resize(n, n);
    bool rows_hold = false;
    internal::DispatchFixed<FixedBackwardPass>(n, &chain, alpha.data(), w.data(), frames,
                                               beta.data(), out.gamma.data(),
                                               out.expected_transitions.data(), &rows_hold);
    return rows_hold && TransitionCountsHold(out);
  }
  // Backward (Rabiner eq. 25 scaled): beta^_t = A w_{t+1}.
  double row_sum = 0.0, all_rows = 0.0;
  for (Eigen::Index t = frames - 1; t >= 0; --t) {
    if (t < frames - 1) {
      internal::Backward(chain, w.row(t + 1).data(), beta.data());
      for (Eigen::Index i = 0; i < n; ++i) {
        if (alpha(t, i) == 0.0) beta(i) = 0.0;  // Unreachable: beta^ may have overflowed; unused.
      }
    }
    w.row(t).array() *= beta.transpose().array();
    out.gamma.row(t) =
        alpha.row(t).array() * beta.transpose().array();  // gamma_t = alpha^_t .* beta^_t
    row_sum = out.gamma.row(t).sum();
    all_rows += row_sum;
  }
  // Sigma_t xi_t(i, j) = A_ij Sigma_t alpha^_t(i) w_{t+1}(j) (Rabiner eq. 37 scaled): one
  // product with the dense kernels, a pass over the non-zeros with the sparse ones.
  if (chain.uses_sparse_kernels()) {
    const SparseTransitions& s = chain.sparse_transitions();
    out.expected_transitions.resize(0, 0);
    Eigen::VectorXd& xi = out.expected_transition_values;
    xi.setZero(s.nonzeros());
    const int32_t* off = s.row_offsets.data();
    const int32_t* dst = s.row_targets.data();
    for (Eigen::Index t = 0; t + 1 < frames; ++t) {
      const double* a = alpha.row(t).data();
      const double* next = w.row(t + 1).data();
      for (Eigen::Index i = 0; i < n; ++i) {
        const double ai = a[i];
        if (ai == 0.0) continue;
        for (int32_t k = off[i]; k < off[i + 1]; ++k) xi(k) += ai * next[dst[k]];
      }
    }
    xi.array() *= Eigen::Map<const Eigen::ArrayXd>(s.row_values.data(), s.nonzeros());
    return RowSumsHold(row_sum, all_rows, frames) && TransitionCountsHold(out);
  }
  out.expected_transition_values.resize(0);
  out.expected_transitions.setZero(n, n);
  if (frames > 1) {
    out.expected_transitions.noalias() =
        alpha.topRows(frames - 1).transpose() * w.bottomRows(frames - 1);
    out.expected_transitions.array() *= chain.transitions().array();
  }
  return RowSumsHold(row_sum, all_rows, frames) && TransitionCountsHold(out);
}

// Forward-backward wholly in the log domain (log alpha, log beta per state
// and frame, over the chain's non-zero transitions): exact at any dynamic
// range, at the price of an exp per transition and frame. Run on the
// sequences the scaled pass cannot represent: alpha^_t spans more than a
// double's range (a state e^-745 below the frame's best flushed to 0 or
// denormal) while the future lifts it back by as many nats, so beta^
// overflows or the flushed mass was the likely one (seed 000's demonstrator:
// a left-to-right chain whose later states fit the frames hundreds of nats
// better than the current ones; before, NaN posteriors and a log-likelihood
// 0.1 nats too low).
void LogDomainForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& values,
                              bool linear, Posteriors& out, ForwardBackwardWorkspace& workspace) {
  const Eigen::Index n = chain.num_states();
  const Eigen::Index frames = values.rows();
  const SparseTransitions& s = chain.sparse_transitions();
  LogLikelihoodMatrix& loglik = workspace.logs;
  if (linear) {
    loglik = values.array().log();
  } else if (&loglik != &values) {
    loglik = values;
  }
  LogLikelihoodMatrix& la = workspace.alpha;   // log alpha_t
  LogLikelihoodMatrix& lb = workspace.scaled;  // log beta_t
  lb.resize(frames, n);
  const Eigen::Index unreachable = LogDomainForward(chain, loglik, la);
  if (unreachable >= 0) {
    throw InvalidArgument(
        fmt::format("the sequence has probability 0 under the model (frame {} cannot be reached)",
                    unreachable));
  }
  // log A on the rows' non-zeros, for the backward sums and xi.
  std::vector<double> row_log(s.row_values.size());
  for (size_t k = 0; k < row_log.size(); ++k) row_log[k] = std::log(s.row_values[k]);
  const int32_t* row_off = s.row_offsets.data();
  const int32_t* dst = s.row_targets.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    lb(frames - 1, i) = chain.exit() ? std::log((*chain.exit())(i)) : 0.0;
  }
  // w_{t+1}(k) = log p(x_{t+1} | k) + log beta_{t+1}(k), kept in `next`.
  Eigen::VectorXd next(n);
  for (Eigen::Index t = frames - 2; t >= 0; --t) {
    for (Eigen::Index k = 0; k < n; ++k) next(k) = loglik(t + 1, k) + lb(t + 1, k);
    for (Eigen::Index i = 0; i < n; ++i) {
      lb(t, i) = LogSumExp(row_off[i], row_off[i + 1],
                           [&](int32_t k) { return row_log[k] + next(dst[k]); });
    }
  }
  double total = kNegInf;
  {
    const double* a = la.row(frames - 1).data();
    const double* b = lb.row(frames - 1).data();
    total = LogSumExp(0, static_cast<int32_t>(n), [&](int32_t i) { return a[i] + b[i]; });
  }
  if (!(total > kNegInf)) {
    throw InvalidArgument("the sequence has probability 0 under the model (no state can exit)");
  }
  out.log_likelihood = total;
  out.gamma.resize(frames, n);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index i = 0; i < n; ++i) out.gamma(t, i) = std::exp(la(t, i) + lb(t, i) - total);
  }
  // Sigma_t xi_t(i, k) = Sigma_t exp(log alpha_t(i) + log A_ik + w_{t+1}(k) - log p(x)), in
  // the layout of the scaled pass's kernels.
  const bool sparse = chain.uses_sparse_kernels();
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(s.nonzeros());
  for (Eigen::Index t = 0; t + 1 < frames; ++t) {
    for (Eigen::Index k = 0; k < n; ++k) next(k) = loglik(t + 1, k) + lb(t + 1, k);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double ai = la(t, i) - total;
      if (ai == kNegInf) continue;
      for (int32_t k = row_off[i]; k < row_off[i + 1]; ++k) {
        xi(k) += std::exp(ai + row_log[static_cast<size_t>(k)] + next(dst[k]));
      }
    }
  }
  if (sparse) {
    out.expected_transitions.resize(0, 0);
    out.expected_transition_values = std::move(xi);
  } else {
    out.expected_transition_values.resize(0);
    out.expected_transitions.setZero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int32_t k = row_off[i]; k < row_off[i + 1]; ++k) {
        out.expected_transitions(i, dst[k]) = xi(k);
      }
    }
  }
}

void ForwardBackwardImpl(const StateChain& chain, const LogLikelihoodMatrix& loglik, bool linear,
                         Posteriors& out, ForwardBackwardWorkspace& workspace) {
  CheckInput(chain, loglik);
  if (ScaledForwardBackward(chain, loglik, linear, out, workspace)) return;
  LogDomainForwardBackward(chain, loglik, linear, out, workspace);
}

}  // namespace

namespace {

using BackPointers = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The dense loop: log A row-major, row i holding log A_ij over successors j
// contiguously, so the maximisation runs over all successors at once
// (vectorisable). Strict '>' keeps the lowest predecessor on ties, so paths
// are reproducible.
// The loop of ViterbiDense at a fixed N <= kMaxFixedStates: successors padded
// to whole Lanes (transitions into padding are -inf), delta and the argmax held
// in registers. Same operations in the same order as ViterbiDense (strict '>'
// over ascending predecessors), so the same path and score.
template <int N>
struct ViterbiKernel {
  static constexpr int kBlocks = (N + kLanes - 1) / kLanes;
  static constexpr int kPadded = kBlocks * kLanes;
  // Four runs fit the registers at one block of lanes (N <= 8); at two blocks the
  // split spills (measured: W1, N = 15, 7.4 -> 20 ms), so one run.
  static constexpr int kParts = kBlocks > 1 ? 1 : (N >= 8 ? 4 : (N >= 4 ? 2 : 1));
  using Indices = int32_t __attribute__((vector_size(kLanes * sizeof(int32_t))));

  // log A_ij, successors padded with -inf.
  struct LogTransitions {
    Lanes v[N][kBlocks];
    explicit LogTransitions(const Eigen::MatrixXd& transitions) {
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < kPadded; ++j) {
          v[i][j / kLanes][j % kLanes] = j < N ? std::log(transitions(i, j)) : kNegInf;
        }
      }
    }
  };

  static void Run(const Eigen::MatrixXd* transitions, const LogLikelihoodMatrix* loglik,
                  double* delta_io, BackPointers* back) {
    const LogTransitions log_a(*transitions);
    alignas(64) double delta[kPadded], l[kPadded] = {};
    for (int j = 0; j < kPadded; ++j) delta[j] = j < N ? delta_io[j] : kNegInf;
    const Eigen::Index frames = loglik->rows();
    for (Eigen::Index t = 1; t < frames; ++t) {
      const double* row = loglik->row(t).data();
      if constexpr (N % kLanes != 0) {
        std::copy_n(row, N, l);  // padding 0: -inf + 0 keeps the padding of delta at -inf
        row = l;
      }
      Frame(log_a, delta, row, back->row(t).data());
    }
    for (int j = 0; j < N; ++j) delta_io[j] = delta[j];
  }

  // K sequences' loops interleaved, frame by frame (each takes exactly Run's
  // steps: the same path and score), so that their dependency chains overlap
  // (one chain of compare-selects per frame bounds small-N Viterbi).
  // rows(q, t): sequence q's frame t (kPadded values, padding finite);
  // delta[q]: kPadded values, delta_0 in, delta_T out (padding -inf);
  // back[q]: frames[q] x N back pointers, row-major.
  template <int K, class Rows>
  static void RunMany(const LogTransitions& log_a, const Eigen::Index* frames, const Rows& rows,
                      double* const* delta, int32_t* const* back) {
    const Eigen::Index longest = *std::max_element(frames, frames + K);
    for (Eigen::Index t = 1; t < longest; ++t) {
      for (int q = 0; q < K; ++q) {
        if (t < frames[q]) Frame(log_a, delta[q], rows(q, t), back[q] + t * N);
      }
    }
  }

 private:
  // delta_t(j) = max_i delta_{t-1}(i) + log A_ij + L_tj in place (`delta` and `l`:
  // kPadded values), the argmax into out[0..N).
  [[gnu::always_inline]] static void Frame(const LogTransitions& log_a, double* delta,
                                           const double* l, int32_t* out) {
    // The predecessors in kParts consecutive runs, each maximised on its own
    // (strict '>', so the lowest index of a run wins its ties), then merged
    // as a tree where a later run wins only when strictly greater: the same
    // maximum and the same lowest-index argmax as one sequential loop, with
    // a dependency chain of N / kParts + log2(kParts) compare-selects
    // instead of N (the chain bounds small-N Viterbi).
    Lanes best[kParts][kBlocks], arg[kParts][kBlocks];
    for (int p = 0; p < kParts; ++p) {
      const int first = p * N / kParts, last = (p + 1) * N / kParts;
      for (int b = 0; b < kBlocks; ++b) {
        best[p][b] = delta[first] + log_a.v[first][b];
        arg[p][b] = Broadcast(first);
      }
      for (int i = first + 1; i < last; ++i) {
        const double d = delta[i];
        const double from = i;
        for (int b = 0; b < kBlocks; ++b) {
          const Lanes c = d + log_a.v[i][b];
          const auto better = c > best[p][b];
          best[p][b] = better ? c : best[p][b];
          arg[p][b] = better ? Broadcast(from) : arg[p][b];
        }
      }
    }
    // Spelled out per kParts so that everything stays in registers.
    auto merge = [&](int into, int from) {
      for (int b = 0; b < kBlocks; ++b) {
        const auto later = best[from][b] > best[into][b];
        best[into][b] = later ? best[from][b] : best[into][b];
        arg[into][b] = later ? arg[from][b] : arg[into][b];
      }
    };
    if constexpr (kParts == 4) {
      merge(0, 1);
      merge(2, 3);
      merge(0, 2);
    } else if constexpr (kParts == 2) {
      merge(0, 1);
    }
    // Whole blocks: the padding's best is -inf (its transitions are), and
    // stays -inf with its finite L; indices converted as a vector.
    for (int b = 0; b < kBlocks; ++b) {
      StoreLanes(delta + b * kLanes, best[0][b] + LoadLanes(l + b * kLanes));
      const Indices from = __builtin_convertvector(arg[0][b], Indices);
      const int count = std::min(kLanes, N - b * kLanes);
      if (count == kLanes) {
        std::memcpy(out + b * kLanes, &from, sizeof from);
      } else {
        for (int k = 0; k < count; ++k) out[b * kLanes + k] = from[k];
      }
    }
  }
};

void ViterbiDense(const StateChain& chain, const LogLikelihoodMatrix& loglik,
                  Eigen::VectorXd& delta, BackPointers& back) {
  const Eigen::Index n = chain.num_states();
  if (internal::DispatchFixed<ViterbiKernel>(n, &chain.transitions(), &loglik, delta.data(),
                                             &back)) {
    return;
  }
  const LogLikelihoodMatrix log_a = chain.transitions().array().log();
  Eigen::VectorXd best(n);
  for (Eigen::Index t = 1; t < loglik.rows(); ++t) {
    double* b = best.data();
    int32_t* arg = back.row(t).data();
    for (Eigen::Index j = 0; j < n; ++j) {
      b[j] = kNegInf;
      arg[j] = 0;
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d = delta(i);
      const double* row = log_a.row(i).data();
      const auto from = static_cast<int32_t>(i);
      for (Eigen::Index j = 0; j < n; ++j) {
        const double c = d + row[j];
        const bool better = c > b[j];
        b[j] = better ? c : b[j];
        arg[j] = better ? from : arg[j];
      }
    }
    delta = best + loglik.row(t).transpose();
  }
}

// delta_t(j) = max_i delta_{t-1}(i) + log A_ij + L_tj (Rabiner eq. 33, in logs) over
// the predecessors of j only; sources ascend and '>' is strict, so ties go to
// the lowest predecessor exactly as in the dense loop.
void ViterbiSparse(const StateChain& chain, const LogLikelihoodMatrix& loglik,
                   Eigen::VectorXd& delta, BackPointers& back) {
  const Eigen::Index n = chain.num_states();
  const SparseTransitions& s = chain.sparse_transitions();
  const int32_t* off = s.col_offsets.data();
  const int32_t* src = s.col_sources.data();
  const double* log_a = s.col_log_values.data();
  Eigen::VectorXd next(n);
  for (Eigen::Index t = 1; t < loglik.rows(); ++t) {
    int32_t* arg = back.row(t).data();
    const double* l = loglik.row(t).data();
    for (Eigen::Index j = 0; j < n; ++j) {
      double b = kNegInf;
      int32_t from = 0;
      for (int32_t k = off[j]; k < off[j + 1]; ++k) {
        const double c = delta(src[k]) + log_a[k];
        if (c > b) {
          b = c;
          from = src[k];
        }
      }
      arg[j] = from;
      next(j) = b + l[j];
    }
    delta.swap(next);
  }
}

}  // namespace

namespace {

// The path from delta_T (N values) and the back pointers (frames x N,
// row-major): the exits, the best last state (Eigen's maxCoeff: the first of
// equal maxima), the backtrack.
// PathFrom's start: the score and the last state (no states when no path exists).
void PathEnd(const StateChain& chain, Eigen::VectorXd& delta, Eigen::Index frames,
             ViterbiPath& out) {
  if (chain.exit()) delta.array() += chain.exit()->array().log();
  Eigen::Index last = 0;
  out.log_probability = delta.maxCoeff(&last);
  out.states.assign(static_cast<size_t>(frames), 0);
  if (out.log_probability == kNegInf) {
    out.states.clear();
    return;
  }
  out.states.back() = static_cast<int32_t>(last);
}

ViterbiPath PathFrom(const StateChain& chain, Eigen::VectorXd& delta, const int32_t* back,
                     Eigen::Index frames) {
  const Eigen::Index n = chain.num_states();
  ViterbiPath out;
  PathEnd(chain, delta, frames, out);
  if (out.states.empty()) return out;
  for (Eigen::Index t = frames - 1; t > 0; --t) {
    out.states[static_cast<size_t>(t - 1)] = back[t * n + out.states[static_cast<size_t>(t)]];
  }
  return out;
}

// delta_0 = log pi + L_0, the expression Viterbi() evaluates (so Eigen's
// vectorised log gives the same bits).
Eigen::VectorXd FirstDelta(const StateChain& chain, const LogLikelihoodMatrix& loglik) {
  return chain.initial().array().log() + loglik.row(0).transpose().array();
}

// Symbol sequences through ViterbiKernel<N>::RunMany, four at a time (and
// the last few one at a time), the log-likelihoods looked up in `table`
// ((M + 1) rows of kPadded values: log p(m | j), the last row 0 for a missing
// frame, padding 0). W3 (N = 8, 500 x 400), CPU ms one / two / four / eight
// at a time: 3.6 (Decode) / 1.6 / 0.97 / 0.88; four keeps a short call's
// waste small.
template <int N>
struct FixedSymbolViterbi {
  using Kernel = ViterbiKernel<N>;
  static constexpr int kPadded = Kernel::kPadded;
  static constexpr int kTogether = 4;

  static void Run(const StateChain* chain, const double* table, uint32_t missing_row,
                  std::span<const std::span<const int32_t>> xs, const size_t* order, size_t count,
                  ViterbiPath* out) {
    Buffers buffers{.log_a = typename Kernel::LogTransitions(chain->transitions())};
    size_t begin = 0;
    for (; begin + kTogether <= count; begin += kTogether) {
      Group<kTogether>(*chain, table, missing_row, xs, order + begin, out, buffers);
    }
    for (; begin < count; ++begin)
      Group<1>(*chain, table, missing_row, xs, order + begin, out, buffers);
  }

 private:
  struct Buffers {
    typename Kernel::LogTransitions log_a;
    std::vector<int32_t> back[kTogether];
    LogLikelihoodMatrix first = LogLikelihoodMatrix(1, N);
  };

  // Sequences order[0..K) into out[order[q]].
  template <int K>
  static void Group(const StateChain& chain, const double* table, uint32_t missing_row,
                    std::span<const std::span<const int32_t>> xs, const size_t* order,
                    ViterbiPath* out, Buffers& buffers) {
    const int32_t* x[K];
    Eigen::Index frames[K];
    alignas(64) double delta[K][kPadded];
    double* deltas[K];
    int32_t* backs[K];
    auto rows = [&](int q, Eigen::Index t) {
      // -1 (missing) wraps to the largest uint32_t, clamped to the row of zeros.
      return table + std::min(static_cast<uint32_t>(x[q][t]), missing_row) * kPadded;
    };
    for (int q = 0; q < K; ++q) {
      x[q] = xs[order[q]].data();
      frames[q] = static_cast<Eigen::Index>(xs[order[q]].size());
      buffers.back[q].resize(static_cast<size_t>(frames[q] * N));
      backs[q] = buffers.back[q].data();
      std::copy_n(rows(q, 0), N, buffers.first.data());
      const Eigen::VectorXd d = FirstDelta(chain, buffers.first);
      for (int j = 0; j < kPadded; ++j) delta[q][j] = j < N ? d(j) : kNegInf;
      deltas[q] = delta[q];
    }
    Kernel::template RunMany<K>(buffers.log_a, frames, rows, deltas, backs);
    for (int q = 0; q < K; ++q) {
      Eigen::VectorXd d = Eigen::Map<const Eigen::VectorXd>(delta[q], N);
      PathEnd(chain, d, frames[q], out[order[q]]);
    }
    // The backtracks together too: each is a chain of dependent loads.
    const Eigen::Index longest = *std::max_element(frames, frames + K);
    for (Eigen::Index t = longest - 1; t > 0; --t) {
      for (int q = 0; q < K; ++q) {
        std::vector<int32_t>& states = out[order[q]].states;
        if (t < frames[q] && !states.empty()) {
          states[static_cast<size_t>(t - 1)] = backs[q][t * N + states[static_cast<size_t>(t)]];
        }
      }
    }
  }
};

// Matrices of log-likelihoods through ViterbiKernel<N>::RunMany, kTogether at
// a time (the last few one at a time): their dependency chains overlap, as in
// FixedSymbolViterbi. Rows are read in place but for each matrix's last
// kTail, whose kPadded values would run past the matrix (N may not fill whole
// Lanes); those are copied beside zero padding, as in FixedMatrixForward.
// Padding lanes of delta stay -inf + whatever the next row holds there and
// are never read back (predecessors run over i < N only).
template <int N>
struct FixedMatrixViterbi {
  using Kernel = ViterbiKernel<N>;
  static constexpr int kPadded = Kernel::kPadded;
  // W1 (N = 15, two Lanes) CPU ms of the recursion one / two / four at a
  // time: see ViterbiGroupSize. Four runs of kBlocks accumulators each fit
  // the 32 vector registers up to two blocks.
  static constexpr int kTogether = Kernel::kBlocks <= 2 ? 4 : 1;

  static void Run(const StateChain* chain, const LogLikelihoodMatrix* const* group, size_t count,
                  ViterbiPath* out, std::vector<int32_t>* back) {
    static_assert(kTogether <= static_cast<int>(kMaxViterbiGroup));
    const typename Kernel::LogTransitions log_a(chain->transitions());
    size_t begin = 0;
    for (; begin + kTogether <= count; begin += kTogether) {
      Group<kTogether>(*chain, log_a, group + begin, out + begin, back);
    }
    for (; begin < count; ++begin) Group<1>(*chain, log_a, group + begin, out + begin, back);
  }

 private:
  template <int K>
  static void Group(const StateChain& chain, const typename Kernel::LogTransitions& log_a,
                    const LogLikelihoodMatrix* const* group, ViterbiPath* out,
                    std::vector<int32_t>* back) {
    constexpr Eigen::Index kTail = (kPadded + N - 1) / N;
    Eigen::Index frames[K], first_copied[K];
    alignas(64) double tail[K][kTail][kPadded] = {};
    alignas(64) double delta[K][kPadded];
    double* deltas[K];
    int32_t* backs[K];
    for (int q = 0; q < K; ++q) {
      const LogLikelihoodMatrix& m = *group[q];
      frames[q] = m.rows();
      first_copied[q] = std::max<Eigen::Index>(0, frames[q] - kTail);
      for (Eigen::Index t = first_copied[q]; t < frames[q]; ++t) {
        std::copy_n(m.row(t).data(), N, tail[q][t - first_copied[q]]);
      }
      back[q].resize(static_cast<size_t>(frames[q] * N));
      backs[q] = back[q].data();
      const Eigen::VectorXd d = FirstDelta(chain, m);
      for (int j = 0; j < kPadded; ++j) delta[q][j] = j < N ? d(j) : kNegInf;
      deltas[q] = delta[q];
    }
    auto rows = [&](int q, Eigen::Index t) -> const double* {
      return t < first_copied[q] ? group[q]->data() + t * N : tail[q][t - first_copied[q]];
    };
    Kernel::template RunMany<K>(log_a, frames, rows, deltas, backs);
    for (int q = 0; q < K; ++q) {
      Eigen::VectorXd d = Eigen::Map<const Eigen::VectorXd>(delta[q], N);
      out[q] = PathFrom(chain, d, backs[q], frames[q]);
    }
  }
};

}  // namespace

ViterbiPath Viterbi(const StateChain& chain, const LogLikelihoodMatrix& loglik) {
  CheckInput(chain, loglik);
  const Eigen::Index n = chain.num_states();
  const Eigen::Index frames = loglik.rows();
  Eigen::VectorXd delta = FirstDelta(chain, loglik);
  BackPointers back(frames, n);
  if (chain.uses_sparse_kernels()) {
    ViterbiSparse(chain, loglik, delta, back);
  } else {
    ViterbiDense(chain, loglik, delta, back);
  }
  return PathFrom(chain, delta, back.data(), frames);
}

size_t ViterbiGroupSize(const StateChain& chain) {
  if (!internal::UsesFixedKernels(chain)) return 1;
  return chain.num_states() <= 2 * kLanes ? 4 : 1;
}

void ViterbiGroup(const StateChain& chain, std::span<const LogLikelihoodMatrix* const> group,
                  ViterbiPath* out, ViterbiWorkspace& workspace) {
  for (const LogLikelihoodMatrix* m : group) CheckInput(chain, *m);
  if (!internal::UsesFixedKernels(chain) || group.size() < 2) {
    for (size_t k = 0; k < group.size(); ++k) out[k] = Viterbi(chain, *group[k]);
    return;
  }
  internal::DispatchFixed<FixedMatrixViterbi>(chain.num_states(), &chain, group.data(),
                                              group.size(), out, workspace.back);
}

void SymbolViterbi(const StateChain& chain, const LogLikelihoodMatrix& log_probabilities,
                   std::span<const std::span<const int32_t>> xs, ViterbiPath* out) {
  for (size_t k = 0; k < xs.size(); ++k) {
    out[k].log_probability = std::numeric_limits<double>::quiet_NaN();
    out[k].states.clear();
  }
  const Eigen::Index n = chain.num_states(), symbols = log_probabilities.rows();
  if (!internal::UsesFixedKernels(chain) || log_probabilities.cols() != n) return;
  const std::vector<double> table = PaddedSymbolTable(
      n, symbols, 0.0, [&](Eigen::Index m, Eigen::Index j) { return log_probabilities(m, j); });
  DispatchSymbols<FixedSymbolViterbi>(chain, symbols, table, xs, out);
}

}  // namespace apprentice::models
