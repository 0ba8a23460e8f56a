// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/baum_welch.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/train/sharding.h"
#include "statistics_bytes.h"

namespace apprentice::train {
namespace {

// Posteriors that are not finite would turn into NaN parameters in the
// M-step (and be refused only there, far from their cause): refused here,
// naming the frame. ForwardBackward never gives them (it falls back to the
// log domain); posteriors from elsewhere might.
void CheckPosteriors(const models::Posteriors& p) {
  if (!std::isfinite(p.log_likelihood)) {
    throw InvalidArgument(fmt::format(
        "the posteriors' log-likelihood is {}, expected a finite number", p.log_likelihood));
  }
  // x * 0 is 0 for a finite x and NaN otherwise: one vectorised sum (Eigen's
  // allFinite compared value by value, 4.5 % of W2's fit); the loop below only
  // names the entry.
  if (!((p.gamma.array() * 0.0).sum() == 0.0)) {
    for (Eigen::Index t = 0; t < p.gamma.rows(); ++t) {
      for (Eigen::Index i = 0; i < p.gamma.cols(); ++i) {
        if (!std::isfinite(p.gamma(t, i))) {
          throw InvalidArgument(fmt::format(
              "frame {}: the posterior of state {} is {}, expected a finite probability", t, i,
              p.gamma(t, i)));
        }
      }
    }
  }
  if (!p.expected_transitions.allFinite() || !p.expected_transition_values.allFinite()) {
    throw InvalidArgument("the expected transition counts are not finite");
  }
}

}  // namespace

template <models::EmissionModel E>
void Statistics<E>::Add(typename E::Sequence x, const models::Posteriors& p) {
  AddChecked(p, [&] { emission.Add(x, p.gamma); });
}

template <models::EmissionModel E>
void Statistics<E>::Add(typename E::Sequence x, const models::Posteriors& p,
                        const typename models::Hmm<E>::Workspace& workspace) {
  AddChecked(p, [&] {
    if constexpr (models::FrameTermsEmission<E>) {
      emission.Add(x, p.gamma, workspace.frame_terms);
    } else {
      emission.Add(x, p.gamma);
    }
  });
}

template <models::EmissionModel E>
template <class AddEmission>
void Statistics<E>::AddChecked(const models::Posteriors& p, AddEmission&& add_emission) {
  CheckPosteriors(p);
  log_likelihood += p.log_likelihood;
  sequences += 1;
  initial += p.gamma.row(0).transpose();
  if (p.expected_transitions.size() > 0) {
    if (transitions.size() == 0)
      transitions.setZero(p.expected_transitions.rows(), p.expected_transitions.cols());
    transitions += p.expected_transitions;
  }
  if (p.expected_transition_values.size() > 0) {
    if (transition_values.size() == 0)
      transition_values.setZero(p.expected_transition_values.size());
    transition_values += p.expected_transition_values;
  }
  exits += p.gamma.row(p.gamma.rows() - 1).transpose();
  add_emission();
}

template <models::EmissionModel E>
void Statistics<E>::Merge(const Statistics& other) {
  log_likelihood += other.log_likelihood;
  sequences += other.sequences;
  initial += other.initial;
  if (other.transitions.size() > 0) {
    if (transitions.size() == 0) {
      transitions = other.transitions;
    } else {
      transitions += other.transitions;
    }
  }
  if (other.transition_values.size() > 0) {
    if (transition_values.size() == 0) {
      transition_values = other.transition_values;
    } else {
      transition_values += other.transition_values;
    }
  }
  exits += other.exits;
  emission.Merge(other.emission);
}

template <models::EmissionModel E>
std::string Statistics<E>::Pack() const {
  std::string out;
  out.append(reinterpret_cast<const char*>(&log_likelihood), sizeof log_likelihood);
  PutInt(out, sequences);
  PutArray(out, initial.data(), initial.size());
  PutInt(out, transitions.rows());
  PutInt(out, transitions.cols());
  PutArray(out, transitions.data(), transitions.size());
  PutInt(out, transition_values.size());
  PutArray(out, transition_values.data(), transition_values.size());
  PutArray(out, exits.data(), exits.size());
  // ForEachArray hands out writable pointers; packing only reads them.
  const_cast<typename E::Accumulator&>(emission).ForEachArray(
      [&out](const double* data, Eigen::Index size) { PutArray(out, data, size); });
  return out;
}

template <models::EmissionModel E>
void Statistics<E>::Unpack(std::string_view bytes) {
  StatisticsReader in(bytes);
  log_likelihood = in.Double();
  sequences = in.Int();
  in.Array(initial.data(), initial.size());
  const int64_t rows = in.Int(), cols = in.Int();
  in.Resizable(transitions, rows, cols);
  const int64_t values = in.Int();
  in.Resizable(transition_values, values, 1);
  in.Array(exits.data(), exits.size());
  emission.ForEachArray([&in](double* data, Eigen::Index size) { in.Array(data, size); });
  in.End();
}

namespace {

// The buffers of one thread's E-step jobs (the T x N matrices of the
// forward-backward, the posteriors), kept for the whole fit: allocated per job
// and iteration, they were fresh pages every time (W2 of the peer harness,
// N = 30, T = 2000: 67 000 page faults, a quarter of the fit's CPU time in
// the kernel). Only buffers: no result depends on what they held before.
template <models::EmissionModel E>
struct JobBuffers {
  typename models::Hmm<E>::Workspace workspace;
  models::Posteriors posteriors;
};

template <models::EmissionModel E>
using BufferPool = std::vector<JobBuffers<E>>;

// The statistics of chunks [first, last) of `chunks` fixed chunks of
// `sequences`, one parallel job per chunk, each job on the buffers of the
// thread that runs it (`pool`, one entry per thread of the team), handed to
// `consume` in chunk order (ParallelForOrdered: only the parts that finished
// ahead of their turn are alive at once).
template <models::EmissionModel E, class Consume>
void ChunkStatistics(const models::Hmm<E>& hmm, std::span<const typename E::Sequence> sequences,
                     size_t chunks, size_t first, size_t last, BufferPool<E>& pool,
                     Consume&& consume) {
  const size_t n = sequences.size();
#ifdef _OPENMP
  // ParallelFor's team (it forms none for a single job: then the caller runs it).
  pool.resize(std::max(pool.size(), static_cast<size_t>(omp_get_max_threads())));
  const int level = omp_get_level();
#else
  pool.resize(std::max<size_t>(pool.size(), 1));
#endif
  // One job per chunk of consecutive sequences. An error names its
  // sequence; the one of the lowest chunk is rethrown.
  ParallelForOrdered(
      static_cast<int64_t>(last - first), 0,
      [&](int64_t j) {
        const size_t c = first + static_cast<size_t>(j);
        const size_t begin = ChunkBegin(c, n, chunks);
        const size_t end = ChunkBegin(c + 1, n, chunks);
#ifdef _OPENMP
        const auto slot = static_cast<size_t>(omp_get_level() > level ? omp_get_thread_num() : 0);
#else
        const size_t slot = 0;
#endif
        JobBuffers<E>& buffers = pool.at(slot);
        Statistics<E> part(hmm);
        size_t k = begin;
        try {
          for (; k < end; ++k) {
            if (E::SequenceLength(sequences[k]) == 0) throw InvalidArgument("empty sequence");
            hmm.Posterior(sequences[k], buffers.posteriors, buffers.workspace);
            part.Add(sequences[k], buffers.posteriors, buffers.workspace);
          }
        } catch (const Error& e) {
          throw InvalidArgument(fmt::format("sequence {}: {}", k, e.what()));
        }
        return part;
      },
      [&](int64_t, const Statistics<E>& part) { consume(part); });
}

// Expectation on the buffers of `pool` (BaumWelch keeps them across iterations).
template <models::EmissionModel E>
Statistics<E> PooledExpectation(const models::Hmm<E>& hmm,
                                std::span<const typename E::Sequence> sequences,
                                Communicator* communicator, BufferPool<E>& pool) {
  const size_t n = sequences.size();
  if (n == 0) throw InvalidArgument("no training sequences, expected at least one");
  const size_t chunks = ChunkCount(n);
  Statistics<E> total(hmm);
  if (communicator == nullptr || communicator->size() == 1) {
    ChunkStatistics(hmm, sequences, chunks, 0, chunks, pool,
                    [&](const Statistics<E>& part) { total.Merge(part); });
    return total;
  }
  Statistics<E> part(hmm);
  GatherChunks(
      *communicator, chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packed;
        ChunkStatistics(hmm, sequences, chunks, first, last, pool,
                        [&](const Statistics<E>& c) { packed.push_back(c.Pack()); });
        return packed;
      },
      [&](std::string_view bytes) {
        part.Unpack(bytes);
        total.Merge(part);
      });
  return total;
}

}  // namespace

template <models::EmissionModel E>
Statistics<E> Expectation(const models::Hmm<E>& hmm,
                          std::span<const typename E::Sequence> sequences,
                          Communicator* communicator) {
  BufferPool<E> pool;
  return PooledExpectation(hmm, sequences, communicator, pool);
}

template <models::EmissionModel E>
models::Hmm<E> Maximization(const models::Hmm<E>& hmm, const Statistics<E>& stats,
                            const BaumWelchOptions& options) {
  const models::StateChain& old = hmm.chain();
  const Eigen::Index n = hmm.num_states();
  Eigen::VectorXd initial = old.initial();
  Eigen::MatrixXd transitions = old.transitions();
  std::optional<Eigen::VectorXd> exit = old.exit();
  // Rabiner eq. 40a-c (109-110 for several sequences).
  if (options.update_initial && stats.initial.sum() > 0.0)
    initial = stats.initial / stats.initial.sum();
  if (options.update_transitions) {
    // Sigmaxi may come as a matrix (dense chains), on the non-zeros (sparse
    // chains, O(nnz)), or both; each row is normalised over both. With a
    // matrix only this is exactly the dense arithmetic.
    const models::SparseTransitions& sparse = old.sparse_transitions();
    const bool dense_counts = stats.transitions.size() > 0;
    const bool sparse_counts = stats.transition_values.size() > 0;
    if (dense_counts && (stats.transitions.rows() != n || stats.transitions.cols() != n)) {
      throw InvalidArgument(fmt::format("transition statistics are {}×{}, expected {}×{}",
                                        stats.transitions.rows(), stats.transitions.cols(), n, n));
    }
    if (sparse_counts && stats.transition_values.size() != sparse.nonzeros()) {
      throw InvalidArgument(
          fmt::format("{} transition statistics, expected {} (the chain's non-zero transitions)",
                      stats.transition_values.size(), sparse.nonzeros()));
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto begin = sparse.row_offsets[static_cast<size_t>(i)];
      const auto end = sparse.row_offsets[static_cast<size_t>(i + 1)];
      const double ends = exit ? stats.exits(i) : 0.0;
      double counted = dense_counts ? stats.transitions.row(i).sum() : 0.0;
      if (sparse_counts) {
        for (int32_t k = begin; k < end; ++k) counted += stats.transition_values(k);
      }
      const double total = counted + ends;
      if (!(total > 0.0)) continue;  // No data for this row: keep it.
      if (dense_counts) {
        transitions.row(i) = stats.transitions.row(i) / total;
      } else {
        transitions.row(i).setZero();
      }
      if (sparse_counts) {
        for (int32_t k = begin; k < end; ++k) {
          transitions(i, sparse.row_targets[static_cast<size_t>(k)]) +=
              stats.transition_values(k) / total;
        }
      }
      if (exit) (*exit)(i) = ends / total;
    }
  }
  E emission = options.update_emission ? hmm.emission().Maximize(stats.emission, options.emission)
                                       : hmm.emission();
  return models::Hmm<E>(
      models::StateChain(std::move(initial), std::move(transitions), std::move(exit), old.kernel()),
      std::move(emission));
}

template <models::EmissionModel E>
BaumWelchResult<E> BaumWelch(const models::Hmm<E>& start,
                             std::span<const typename E::Sequence> sequences,
                             const BaumWelchOptions& options) {
  if (options.max_iterations < 0) {
    throw InvalidArgument(fmt::format("max_iterations {}, expected ≥ 0", options.max_iterations));
  }
  if (std::isnan(options.tolerance)) {
    throw InvalidArgument("tolerance is NaN, expected a number (negative = never stop early)");
  }
  BaumWelchResult<E> result{start, {}, 0, false, {}};
  BufferPool<E> pool;
  for (int it = 0; it < options.max_iterations; ++it) {
    Statistics<E> stats = PooledExpectation(result.model, sequences, options.communicator, pool);
    const double ll = stats.log_likelihood;
    if (!result.log_likelihoods.empty()) {
      const double previous = result.log_likelihoods.back();
      result.log_likelihoods.push_back(ll);
      if (ll - previous < options.tolerance * std::abs(ll)) {
        result.converged = true;
        break;
      }
    } else {
      result.log_likelihoods.push_back(ll);
    }
    const Eigen::VectorXd weights = stats.emission.state_weights();
    result.states_without_data.clear();
    for (Eigen::Index i = 0; i < weights.size(); ++i) {
      if (!(weights(i) > 0.0)) result.states_without_data.push_back(i);
    }
    result.model = Maximization(result.model, stats, options);
    result.updates += 1;
    ProgressTo(options.reporter, "baum-welch", it + 1, options.max_iterations);
  }
  return result;
}

// Explicit instantiations for the emissions the library ships (compiled once,
// not in every user's translation unit).
#define APPRENTICE_INSTANTIATE_TRAINING(E)                                                      \
  template struct Statistics<E>;                                                                \
  template Statistics<E> Expectation<E>(const models::Hmm<E>&, std::span<const E::Sequence>,    \
                                        Communicator*);                                         \
  template models::Hmm<E> Maximization<E>(const models::Hmm<E>&, const Statistics<E>&,          \
                                          const BaumWelchOptions&);                             \
  template BaumWelchResult<E> BaumWelch<E>(const models::Hmm<E>&, std::span<const E::Sequence>, \
                                           const BaumWelchOptions&);

APPRENTICE_INSTANTIATE_TRAINING(models::CategoricalEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::GaussianDiagEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::GaussianMixtureDiagEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::GaussianFullEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::GaussianMixtureFullEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::ProductCategoricalEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::ClassifierPosteriorEmission)
APPRENTICE_INSTANTIATE_TRAINING(models::ScaledPosteriorEmission)

}  // namespace apprentice::train
