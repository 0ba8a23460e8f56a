// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The HMM engine: a Markov chain over N hidden states (StateChain) plus an
/// emission model, and the recursions that work on one interface only -- the
/// per-frame log-likelihood matrix L (T x N, L(t, i) = log p(x_t | state i)).
/// New emissions plug in by filling that matrix (and, for training, by
/// accumulating sufficient statistics); the recursions never change.
///
/// Conventions: frames are rows; `transitions(i, j)` = P(next = j | now = i)
/// (row = from); probabilities are stored as probabilities, recursions are
/// scaled (forward-backward, Rabiner 1989 section V.A) or in log space (Viterbi), so
/// no sequence length underflows.

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace apprentice::models {

/// T x N per-frame log-likelihoods, row-major (one frame's states contiguous).
using LogLikelihoodMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Which transition kernels the recursions run on a chain.
enum class TransitionKernel {
  /// Sparse when the chain is sparse enough (StateChain::PrefersSparse), else dense.
  kAuto,
  kDense,   ///< Dense N x N products (vectorised; best for small or ergodic chains).
  kSparse,  ///< Only the stored non-zero transitions (networks, left-to-right models).
};

/// The non-zero transitions of a chain in two compressed layouts (CSR),
/// computed once when the chain is built. Row order (by source state, then
/// target) is the canonical order of the non-zeros: Posteriors and the
/// Baum-Welch statistics of sparse chains store Sigmaxi in it.
struct SparseTransitions {
  /// Non-zero k of row i is (i, row_targets[k]) for k in [row_offsets[i], row_offsets[i + 1]).
  std::vector<int32_t> row_offsets, row_targets;
  std::vector<double> row_values;
  /// By target (predecessors of each state, ascending), for the forward pass and Viterbi.
  std::vector<int32_t> col_offsets, col_sources;
  std::vector<double> col_values, col_log_values;

  Eigen::Index nonzeros() const { return static_cast<Eigen::Index>(row_targets.size()); }
};

/// Initial, transition and optional exit probabilities of N states.
///
/// With `exit`, a sequence ends after its last frame with probability exit(i)
/// from state i, and row i of [transitions | exit] sums to 1: this is what
/// lets models be chained into networks (an operation model ends, the next
/// begins). Without it, sequences may end in any state (exit = 1).
///
/// The non-zero transitions are indexed at construction (sparse_transitions());
/// the recursions then cost O(T * nnz) instead of O(T * N^2) when
/// uses_sparse_kernels() -- decided from the structure alone (PrefersSparse)
/// unless `kernel` forces one side. Both kernels give the same results up to
/// rounding (tests compare them to 1e-12).
///
/// @throws InvalidArgument from the constructor unless shapes agree, entries
///   are probabilities and rows sum to 1 within 1e-9.
class StateChain {
 public:
  StateChain(Eigen::VectorXd initial, Eigen::MatrixXd transitions,
             std::optional<Eigen::VectorXd> exit = std::nullopt,
             TransitionKernel kernel = TransitionKernel::kAuto);

  /// The automatic rule: at least kSparseMinStates states and at most one
  /// sixteenth of the N^2 transitions non-zero. Measured (release, AVX-512):
  /// sparse forward-backward breaks even with the dense GEMV/GEMM near
  /// nnz ~ N^2/8 (sparse Viterbi near N^2/2), and below 32 states the dense
  /// products cost next to nothing; 1/16 keeps a margin, so the rule never
  /// picks the slower kernel by much. Networks of left-to-right models are far
  /// below it (20 models x 10 states: nnz = 760 of 40 000).
  static constexpr Eigen::Index kSparseMinStates = 32;
  static bool PrefersSparse(Eigen::Index num_states, Eigen::Index nonzeros) {
    return num_states >= kSparseMinStates && 16 * nonzeros <= num_states * num_states;
  }

  Eigen::Index num_states() const { return initial_.size(); }
  const Eigen::VectorXd& initial() const { return initial_; }
  const Eigen::MatrixXd& transitions() const { return transitions_; }
  const std::optional<Eigen::VectorXd>& exit() const { return exit_; }
  const SparseTransitions& sparse_transitions() const { return sparse_; }
  /// Number of non-zero entries of transitions().
  Eigen::Index num_nonzero_transitions() const { return sparse_.nonzeros(); }
  /// The kernel requested at construction (kept by training).
  TransitionKernel kernel() const { return kernel_; }
  /// True when the recursions run the sparse kernels on this chain.
  bool uses_sparse_kernels() const { return sparse_kernels_; }
  /// For the fixed-size kernels of chains of up to 32 states (empty for
  /// larger chains): transitions row-major with each row padded with zeros to
  /// a multiple of 8 entries, then the same layout of the transpose.
  const std::vector<double>& lane_transitions() const { return lane_transitions_; }
  const double* lane_transitions_transposed() const {
    return lane_transitions_.data() + lane_transitions_.size() / 2;
  }

 private:
  void IndexNonzeros();

  Eigen::VectorXd initial_;
  Eigen::MatrixXd transitions_;
  std::optional<Eigen::VectorXd> exit_;
  TransitionKernel kernel_;
  SparseTransitions sparse_;
  bool sparse_kernels_ = false;
  std::vector<double> lane_transitions_;
};

/// Result of ForwardBackward.
struct Posteriors {
  double log_likelihood = 0;
  /// T x N state posteriors gamma(t, i) = P(state i at t | x); rows sum to 1.
  LogLikelihoodMatrix gamma;
  /// N x N expected transition counts Sigma_t xi_t(i, j), from the dense kernels
  /// only (0 x 0 when the chain uses the sparse kernels).
  Eigen::MatrixXd expected_transitions;
  /// From the sparse kernels only (empty otherwise): Sigma_t xi_t on the chain's
  /// non-zero transitions, in SparseTransitions row order -- O(nnz) memory.
  Eigen::VectorXd expected_transition_values;
};

/// Sigma_t xi_t(i, j) as an N x N matrix from either kernel's posteriors.
Eigen::MatrixXd ExpectedTransitionMatrix(const StateChain& chain, const Posteriors& posteriors);

/// Result of Viterbi.
struct ViterbiPath {
  double log_probability = 0;  ///< log max_path p(x, path), -inf if no path exists.
  std::vector<int32_t> states;
};

/// log p(x) by the scaled forward recursion. O(T*N^2) time (O(T*nnz) with the
/// sparse kernels), O(N) memory. A sequence the scaling cannot represent -- a
/// frame that fits some state e^300 better than predicted, so that mass the
/// scaling flushed (a state e^-745 below the frame's best) may be the likely
/// path, or a frame it finds impossible -- is redone in the log domain
/// (O(T*N) memory, an exp per transition and frame): exact at any dynamic range.
/// @throws InvalidArgument if L's column count differs from the chain's states.
double ForwardLogLikelihood(const StateChain& chain, const LogLikelihoodMatrix& loglik);

/// State posteriors and expected transition counts (scaled forward-backward).
/// The scaled pass is checked (every gamma row sums to 1 within 1e-9, all
/// values finite, no lifted frame as in ForwardLogLikelihood); a sequence
/// that fails is redone in the log domain, so the posteriors are finite and
/// exact at any length and dynamic range (emissions hundreds of nats apart).
/// @throws InvalidArgument if the sequence is impossible under the model
///   (naming the frame) or a log-likelihood is NaN or +inf.
Posteriors ForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& loglik);

/// Buffers ForwardBackward reuses between calls (training calls it once per
/// sequence per iteration; fresh T x N buffers each time cost page faults).
struct ForwardBackwardWorkspace {
  LogLikelihoodMatrix alpha, scaled, logs;
  Eigen::VectorXd pred, beta;
};

/// ForwardBackward into `out`, reusing `out`'s and `workspace`'s memory.
void ForwardBackward(const StateChain& chain, const LogLikelihoodMatrix& loglik, Posteriors& out,
                     ForwardBackwardWorkspace& workspace);

/// The most probable state path, in log space.
ViterbiPath Viterbi(const StateChain& chain, const LogLikelihoodMatrix& loglik);

/// Per-frame likelihoods p(x_t | i) themselves, not their logs (T x N, each
/// in [0, 1]): what emissions whose values are probabilities (categorical)
/// can give, so that the forward pass multiplies instead of exponentiating.
/// The recursions are the same and agree with the log-likelihood forms to
/// rounding; a frame whose sum underflows is redone in the log domain.
struct FrameLikelihoods {
  const LogLikelihoodMatrix& values;
  /// Skip the check that every value is in [0, 1] (one pass over T x N):
  /// for emissions whose values are probabilities by construction (Hmm sets
  /// it for LinearLikelihoodEmission). Otherwise values outside [0, 1]
  /// throw InvalidArgument.
  bool trusted = false;
};
double ForwardLogLikelihood(const StateChain& chain, FrameLikelihoods likelihoods);

/// What the matrices given to ForwardLogLikelihoodPair hold.
enum class FrameValues {
  kLogLikelihoods,      ///< log p(x_t | i)
  kLikelihoods,         ///< p(x_t | i), checked to be in [0, 1]
  kTrustedLikelihoods,  ///< p(x_t | i) from an emission that guarantees [0, 1]
};

/// log p(x) of two sequences at once, each equal bit for bit to
/// ForwardLogLikelihood on it alone. On chains with the fixed-size kernels
/// (dense, N <= 32) the two recursions run in one loop, so their independent
/// frame-to-frame dependency chains overlap in the CPU; small chains are
/// bound by that chain, so scoring many sequences this way (Hmm::
/// SequenceLogLikelihoods) is up to ~1.6x faster. Other chains run one after
/// the other.
std::array<double, 2> ForwardLogLikelihoodPair(const StateChain& chain,
                                               const LogLikelihoodMatrix& first,
                                               const LogLikelihoodMatrix& second,
                                               FrameValues values = FrameValues::kLogLikelihoods);
void ForwardBackward(const StateChain& chain, FrameLikelihoods likelihoods, Posteriors& out,
                     ForwardBackwardWorkspace& workspace);
/// log p(x) of a group of sequences' matrices, out[k] for *group[k], each
/// equal bit for bit to ForwardLogLikelihood on it alone. Eight of them on a
/// dense chain of 2-16 states run in the lanes of one vector, one sequence
/// per lane (the recursion's per-frame overhead shared eight ways; at more
/// states the lanes' state spills the registers: W2, N = 30, 1.2x slower);
/// other groups go in pairs (ForwardLogLikelihoodPair).
/// How many sequences ForwardLogLikelihoodGroup runs together on `chain`: 8
/// or 2.
size_t ForwardGroupSize(const StateChain& chain);
void ForwardLogLikelihoodGroup(const StateChain& chain,
                               std::span<const LogLikelihoodMatrix* const> group,
                               FrameValues values, double* out);

/// log p(x) of symbol sequences under `chain` and a categorical emission's
/// table (`probabilities`: N x M, p(symbol m | state i) = probabilities(i, m);
/// symbol -1 is a missing frame, likelihood 1), out[k] for xs[k]: each the
/// same bit for bit as ForwardLogLikelihood on that sequence's
/// FrameLikelihoods. On dense chains of 2-16 states (ForwardLogLikelihoodGroup)
/// eight sequences share the recursion, one per lane of a vector, and the
/// table is looked up inside the pass (no T x N matrix). out[k] is NaN where
/// this pass does not give the answer -- other chains, an empty sequence, a
/// symbol outside [-1, M), a sequence that needs the log domain -- and the
/// caller scores that sequence alone (Hmm::SequenceLogLikelihoods does).
void SymbolForwardLogLikelihoods(const StateChain& chain, const Eigen::MatrixXd& probabilities,
                                 std::span<const std::span<const int32_t>> xs, double* out);

/// What every emission model provides (mlpack's prose interface, as a concept):
/// - `Sequence`: the view type of one observation sequence;
/// - `LogLikelihood(x, L)`: fill L (resized to T x N);
/// - `Accumulator`: sufficient statistics, `Add(x, gamma)` for one sequence
///   weighted by its posteriors, `Merge(other)` so that per-thread or
///   per-process statistics sum (in a fixed order, for reproducibility);
/// - `Maximize(acc, options)`: the M-step, a new emission.
struct EmissionTrainingOptions {
  /// Gaussian variances never fall below this (the benchmark harness uses 1e-3).
  double variance_floor = 1e-6;
  /// Added to the diagonal of every full covariance in the M-step (ridge
  /// regularisation, after which the diagonal is also floored at variance_floor),
  /// so a degenerate state (collinear data, too few frames) stays positive definite.
  double covariance_regularization = 0.0;
  /// Added to every categorical count (0 = maximum likelihood).
  double pseudo_count = 0.0;
};

/// Emissions that can also give FrameLikelihoods (`Likelihood(x, P)`); Hmm
/// then runs the forward pass on them (the fixed-size kernels need no exp).
template <class E>
concept LinearLikelihoodEmission = requires(const E& e, typename E::Sequence x,
                                            LogLikelihoodMatrix& out) {
  e.Likelihood(x, out);
};

/// Viterbi paths of a group of sequences' log-likelihood matrices, out[k] for
/// *group[k], each the same path and score as Viterbi on it alone. On chains
/// with the fixed-size kernels ViterbiGroupSize(chain) of them share one loop,
/// frame by frame, so that their dependency chains (one compare-select per
/// predecessor and frame) overlap; other chains decode one at a time.
/// @throws InvalidArgument as Viterbi does, before any is decoded.
/// `workspace` holds the back pointers between calls (kMaxViterbiGroup
/// buffers of T x N): a caller that decodes group after group keeps it, and
/// no call allocates once it has grown.
inline constexpr size_t kMaxViterbiGroup = 4;
struct ViterbiWorkspace {
  std::vector<int32_t> back[kMaxViterbiGroup];
};
void ViterbiGroup(const StateChain& chain, std::span<const LogLikelihoodMatrix* const> group,
                  ViterbiPath* out, ViterbiWorkspace& workspace);
/// How many sequences ViterbiGroup runs together on `chain`: 4 (up to 16
/// states), 2 (up to 32) or 1.
size_t ViterbiGroupSize(const StateChain& chain);

/// Viterbi paths of symbol sequences under `chain` and a categorical
/// emission's log table (`log_probabilities`: M x N, row m = log p(m | state
/// j) over j; symbol -1 is a missing frame, log-likelihood 0), out[k] for
/// xs[k]: each the same as Viterbi on that sequence's log-likelihoods. On
/// chains with the fixed-size kernels four sequences share one loop (their
/// dependency chains overlap) and the table is looked up inside it. out[k]
/// has a NaN log_probability where this does not give the answer -- other
/// chains, an empty sequence, a symbol outside [-1, M) -- and the caller
/// decodes that sequence alone (Hmm::DecodeSequences does).
void SymbolViterbi(const StateChain& chain, const LogLikelihoodMatrix& log_probabilities,
                   std::span<const std::span<const int32_t>> xs, ViterbiPath* out);

/// Emissions that are a table of p(symbol | state) over symbol sequences
/// (CategoricalEmission): Hmm scores and decodes many sequences with
/// SymbolForwardLogLikelihoods and SymbolViterbi.
template <class E>
concept SymbolTableEmission = std::same_as<typename E::Sequence, std::span<const int32_t>> &&
                                  E::kMissing == -1 &&
                              requires(const E& e) {
  { e.probabilities() } -> std::same_as<const Eigen::MatrixXd&>;
  { e.log_probabilities_by_symbol() } -> std::same_as<const LogLikelihoodMatrix&>;
};

/// Emissions whose L computation yields per-frame terms their accumulator
/// can reuse (GaussianMixtureDiagEmission's softmax terms): LogLikelihood(x,
/// L, terms) and Accumulator::Add(x, gamma, terms).
template <class E>
concept FrameTermsEmission = requires(const E& e, typename E::Sequence x, LogLikelihoodMatrix& out,
                                      typename E::Accumulator& acc,
                                      const LogLikelihoodMatrix& gamma) {
  e.LogLikelihood(x, out, out);
  acc.Add(x, gamma, gamma);
};

template <class E>
concept EmissionModel = requires(const E& e, typename E::Sequence x, LogLikelihoodMatrix& out,
                                 typename E::Accumulator& acc, const LogLikelihoodMatrix& gamma) {
  { e.num_states() } -> std::convertible_to<Eigen::Index>;
  { E::SequenceLength(x) } -> std::convertible_to<Eigen::Index>;
  e.LogLikelihood(x, out);
  { e.MakeAccumulator() } -> std::same_as<typename E::Accumulator>;
  acc.Add(x, gamma);
  acc.Merge(acc);
  { e.Maximize(acc, EmissionTrainingOptions{}) } -> std::same_as<E>;
};

/// A hidden Markov model: a chain and an emission over the same states.
/// Immutable once built; training returns a new model.
template <EmissionModel E>
class Hmm {
 public:
  /// @throws InvalidArgument if the state counts differ.
  Hmm(StateChain chain, E emission);

  Eigen::Index num_states() const { return chain_.num_states(); }
  const StateChain& chain() const { return chain_; }
  const E& emission() const { return emission_; }

  /// L for one sequence.
  LogLikelihoodMatrix LogLikelihoods(typename E::Sequence x) const {
    LogLikelihoodMatrix out;
    emission_.LogLikelihood(x, out);
    return out;
  }
  double LogLikelihood(typename E::Sequence x) const {
    if constexpr (LinearLikelihoodEmission<E>) {
      LogLikelihoodMatrix p;
      emission_.Likelihood(x, p);
      return ForwardLogLikelihood(chain_, FrameLikelihoods{p, true});
    } else {
      return ForwardLogLikelihood(chain_, LogLikelihoods(x));
    }
  }
  /// log p(x) of every sequence of `xs`, the same values as LogLikelihood on
  /// each: eight at a time, categorical ones with the table inside the pass
  /// (SymbolForwardLogLikelihoods), others through ForwardLogLikelihoodGroup.
  std::vector<double> SequenceLogLikelihoods(std::span<const typename E::Sequence> xs) const {
    std::vector<double> out(xs.size(), std::numeric_limits<double>::quiet_NaN());
    if constexpr (SymbolTableEmission<E>) {
      SymbolForwardLogLikelihoods(chain_, emission_.probabilities(), xs, out.data());
    }
    // The rest eight at a time (ForwardLogLikelihoodGroup), the last few in pairs.
    std::vector<size_t> rest;
    for (size_t k = 0; k < xs.size(); ++k) {
      if (std::isnan(out[k])) rest.push_back(k);
    }
    constexpr size_t kGroup = 8;
    constexpr bool kLinear = LinearLikelihoodEmission<E>;
    // Only as many matrices as run together are kept (W2's are 480 kB each).
    const size_t together = ForwardGroupSize(chain_);
    LogLikelihoodMatrix matrices[kGroup];
    const LogLikelihoodMatrix* group[kGroup];
    double values[kGroup];
    for (size_t begin = 0; begin < rest.size(); begin += together) {
      const size_t size = std::min(together, rest.size() - begin);
      for (size_t q = 0; q < size; ++q) {
        if constexpr (kLinear) {
          emission_.Likelihood(xs[rest[begin + q]], matrices[q]);
        } else {
          emission_.LogLikelihood(xs[rest[begin + q]], matrices[q]);
        }
        group[q] = &matrices[q];
      }
      ForwardLogLikelihoodGroup(
          chain_, std::span<const LogLikelihoodMatrix* const>(group, size),
          kLinear ? FrameValues::kTrustedLikelihoods : FrameValues::kLogLikelihoods, values);
      for (size_t q = 0; q < size; ++q) out[rest[begin + q]] = values[q];
    }
    return out;
  }
  Posteriors Posterior(typename E::Sequence x) const {
    Posteriors out;
    Workspace workspace;
    Posterior(x, out, workspace);
    return out;
  }
  /// Buffers for the Posterior overload that reuses memory. `frame_terms`:
  /// what an emission with FrameTermsEmission computed per frame on the way
  /// to L (a mixture's softmax terms), for its Accumulator::Add of the same
  /// sequence (train::Statistics::Add with the workspace).
  struct Workspace {
    LogLikelihoodMatrix loglik;
    ForwardBackwardWorkspace forward_backward;
    LogLikelihoodMatrix frame_terms;
  };
  /// Posterior into `out`, reusing the buffers of `out` and `workspace`.
  void Posterior(typename E::Sequence x, Posteriors& out, Workspace& workspace) const {
    if constexpr (LinearLikelihoodEmission<E>) {
      emission_.Likelihood(x, workspace.loglik);
      ForwardBackward(chain_, FrameLikelihoods{workspace.loglik, true}, out,
                      workspace.forward_backward);
    } else if constexpr (FrameTermsEmission<E>) {
      emission_.LogLikelihood(x, workspace.loglik, workspace.frame_terms);
      ForwardBackward(chain_, workspace.loglik, out, workspace.forward_backward);
    } else {
      emission_.LogLikelihood(x, workspace.loglik);
      ForwardBackward(chain_, workspace.loglik, out, workspace.forward_backward);
    }
  }
  ViterbiPath Decode(typename E::Sequence x) const { return Viterbi(chain_, LogLikelihoods(x)); }
  /// The Viterbi path of every sequence of `xs`, the same as Decode on each
  /// (categorical ones four at a time with the table inside the loop,
  /// SymbolViterbi; others through ViterbiGroup).
  std::vector<ViterbiPath> DecodeSequences(std::span<const typename E::Sequence> xs) const {
    DecodeWorkspace workspace;
    return DecodeSequences(xs, workspace);
  }
  /// Buffers for the DecodeSequences overload that reuses memory (a caller
  /// decoding block after block keeps one: allocated per call, the T x N
  /// matrices of a group were fresh pages whenever glibc had trimmed the heap
  /// in between).
  struct DecodeWorkspace {
    LogLikelihoodMatrix loglik[kMaxViterbiGroup];
    ViterbiWorkspace viterbi;
  };
  std::vector<ViterbiPath> DecodeSequences(std::span<const typename E::Sequence> xs,
                                           DecodeWorkspace& workspace) const {
    std::vector<ViterbiPath> out(xs.size());
    if constexpr (SymbolTableEmission<E>) {
      SymbolViterbi(chain_, emission_.log_probabilities_by_symbol(), xs, out.data());
      for (size_t k = 0; k < xs.size(); ++k) {
        if (std::isnan(out[k].log_probability)) out[k] = Decode(xs[k]);
      }
    } else {
      // ViterbiGroupSize at a time through ViterbiGroup.
      const size_t together = ViterbiGroupSize(chain_);
      const LogLikelihoodMatrix* group[kMaxViterbiGroup];
      for (size_t begin = 0; begin < xs.size(); begin += together) {
        const size_t size = std::min(together, xs.size() - begin);
        for (size_t q = 0; q < size; ++q) {
          emission_.LogLikelihood(xs[begin + q], workspace.loglik[q]);
          group[q] = &workspace.loglik[q];
        }
        ViterbiGroup(chain_, std::span<const LogLikelihoodMatrix* const>(group, size),
                     out.data() + begin, workspace.viterbi);
      }
    }
    return out;
  }

 private:
  StateChain chain_;
  E emission_;
};

void CheckSameStates(Eigen::Index chain_states, Eigen::Index emission_states);

template <EmissionModel E>
Hmm<E>::Hmm(StateChain chain, E emission)
    : chain_(std::move(chain)), emission_(std::move(emission)) {
  CheckSameStates(chain_.num_states(), emission_.num_states());
}

}  // namespace apprentice::models
