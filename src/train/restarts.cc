// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/restarts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/train/distributed_start.h"
#include "apprentice/train/sharding.h"
#include "chunk_moments.h"

namespace apprentice::train {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Uniform double in [0, 1) from the engine's raw bits, identical across
// standard libraries (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Per sequence, the state of every frame (-1 = none).
using Assignment = std::vector<std::vector<int32_t>>;

void CheckCommon(size_t sequences, Eigen::Index n) {
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  if (sequences == 0) throw InvalidArgument("no sequences, expected at least one");
}

// The (jittered) segmentation of T frames into n parts. Restart 0: frame t
// goes to part floor(t*n/T) (the harness's rule S, as UniformSegmentationGaussian).
// Restarts >= 1: inner boundary i starts at ceil(i*T/n) and moves by a uniform
// draw in +/-jitter*T/n frames, then boundaries are made increasing (every part
// keeps at least one frame when T >= n). Draws are taken for every boundary,
// whatever the clamping, so the stream of draws depends on T and n only.
std::vector<int32_t> Segmentation(Eigen::Index frames, Eigen::Index n, bool jittered, double jitter,
                                  std::mt19937_64& rng) {
  std::vector<Eigen::Index> bound(static_cast<size_t>(n + 1), 0);
  bound[static_cast<size_t>(n)] = frames;
  const double part = static_cast<double>(frames) / static_cast<double>(n);
  for (Eigen::Index i = 1; i < n; ++i) {
    Eigen::Index b = (i * frames + n - 1) / n;  // ceil(i*T/n)
    if (jittered) {
      const double shift = (2.0 * Uniform01(rng) - 1.0) * jitter * part;
      b += static_cast<Eigen::Index>(std::lround(shift));
    }
    const Eigen::Index gap = frames >= n ? 1 : 0;
    b = std::max(b, bound[static_cast<size_t>(i - 1)] + gap);
    b = std::min(b, frames >= n ? frames - (n - i) : frames);
    bound[static_cast<size_t>(i)] = std::max<Eigen::Index>(b, 0);
  }
  std::vector<int32_t> states(static_cast<size_t>(frames), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index t = bound[static_cast<size_t>(i)]; t < bound[static_cast<size_t>(i + 1)];
         ++t) {
      states[static_cast<size_t>(t)] = static_cast<int32_t>(i);
    }
  }
  return states;
}

template <class Sequence>
Assignment SegmentAll(std::span<const Sequence> sequences, Eigen::Index n, int restart,
                      const StartOptions& options, std::mt19937_64& rng) {
  Assignment out;
  out.reserve(sequences.size());
  for (const auto& x : sequences) {
    Eigen::Index frames = 0;
    // Frames and symbol matrices have a frame per row; symbol spans one per entry.
    if constexpr (requires { x.rows(); }) {
      frames = x.rows();
    } else {
      frames = static_cast<Eigen::Index>(x.size());
    }
    out.push_back(Segmentation(frames, n, restart > 0, options.jitter, rng));
  }
  return out;
}

bool Complete(const ConstFramesView& x, Eigen::Index t) {
  for (Eigen::Index d = 0; d < x.cols(); ++d) {
    if (std::isnan(x(t, d))) return false;
  }
  return true;
}

// Each complete frame to the nearest k-means centre (squared Euclidean
// distance, ties to the lowest state, as KMeansGaussian's Lloyd step).
Assignment NearestCentre(std::span<const ConstFramesView> sequences, const Eigen::MatrixXd& means) {
  Assignment out;
  for (const auto& x : sequences) {
    std::vector<int32_t> states(static_cast<size_t>(x.rows()), -1);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (!Complete(x, t)) continue;
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 0; i < means.rows(); ++i) {
        const double d = (x.row(t) - means.row(i)).squaredNorm();
        if (d < best) {
          best = d;
          states[static_cast<size_t>(t)] = static_cast<int32_t>(i);
        }
      }
    }
    out.push_back(std::move(states));
  }
  return out;
}

void CheckDimensions(std::span<const ConstFramesView> sequences) {
  for (size_t k = 0; k < sequences.size(); ++k) {
    if (sequences[k].cols() != sequences.front().cols()) {
      throw InvalidArgument(fmt::format("sequence {} has {} dimensions, expected {}", k,
                                        sequences[k].cols(), sequences.front().cols()));
    }
  }
}

// Mean and (floored) variance per state and dimension from a hard assignment,
// over observed values; summed per chunk and merged in chunk order, spread
// over `communicator` (train/sharding.h; sequences outside this rank's chunks
// may be placeholders, their assignments empty).
models::GaussianDiagEmission GaussianFromAssignment(std::span<const ConstFramesView> sequences,
                                                    const Assignment& states, Eigen::Index n,
                                                    double floor, Communicator* communicator) {
  const Moments m = GroupMoments(communicator, sequences, n, [&](size_t k, Eigen::Index t) {
    return static_cast<Eigen::Index>(states[k][static_cast<size_t>(t)]);
  });
  for (Eigen::Index i = 0; i < n; ++i) {
    if (m.count.row(i).minCoeff() == 0.0) {
      throw InvalidArgument(fmt::format(
          "state {} receives no observed value from the segmentation, expected sequences of at "
          "least {} frames",
          i, n));
    }
  }
  Eigen::MatrixXd mean = m.sum.array() / m.count.array();
  Eigen::MatrixXd var =
      (m.sum_squares.array() / m.count.array() - mean.array().square()).max(floor);
  return models::GaussianDiagEmission(std::move(mean), std::move(var));
}

// Per state, k-means++ (KMeansGaussian) over its complete frames into K
// components with equal weights. The state's frames are kept per fixed chunk
// of the sequences (train/sharding.h) and KMeansGaussian runs over the chunks
// as its sequences (sequence c = the state's frames in chunk c, in order), so
// its sums are per-chunk sums merged in chunk order: spread over
// `communicator` (sequences outside this rank's chunks may be placeholders,
// their assignments empty), the same bits for any number of processes. The
// frames and the draws are those of one running k-means over the state's
// frames in sequence order; only the order of the floating sums differs
// (docs/distributed.md).
models::GaussianMixtureDiagEmission MixtureFromAssignment(
    std::span<const ConstFramesView> sequences, const Assignment& states, Eigen::Index n,
    const StartOptions& options, uint64_t seed, Communicator* communicator) {
  const Eigen::Index dims = sequences.front().cols();
  const Eigen::Index k = options.components;
  if (k < 1) throw InvalidArgument(fmt::format("{} components, expected at least 1", k));
  LocalCommunicator local;
  Communicator& comm = OrLocal(communicator, local);
  const size_t total = sequences.size();
  const Shard shard = ShardOf(total, comm.rank(), comm.size());
  // Each complete frame of this rank's chunks to its state: counted per
  // chunk (whole numbers, exact in any order), the frames per state and chunk.
  auto for_each_frame = [&](size_t c, auto&& f) {
    for (size_t q = ChunkBegin(c, total, shard.chunks); q < ChunkBegin(c + 1, total, shard.chunks);
         ++q) {
      for (Eigen::Index t = 0; t < sequences[q].rows(); ++t) {
        const int32_t s = states[q][static_cast<size_t>(t)];
        if (s >= 0 && Complete(sequences[q], t)) f(static_cast<size_t>(s), sequences[q].row(t));
      }
    }
  };
  const Moments used = MergedMoments(comm, total, n, 1, false, [&](size_t c, Moments& part) {
    for_each_frame(
        c, [&](size_t s, const auto&) { part.count(static_cast<Eigen::Index>(s), 0) += 1.0; });
  });
  for (Eigen::Index i = 0; i < n; ++i) {
    if (used.count(i, 0) < static_cast<double>(k)) {
      throw InvalidArgument(
          fmt::format("state {} receives {} complete frames for {} mixture components, expected "
                      "at least as many",
                      i, static_cast<int64_t>(used.count(i, 0)), k));
    }
  }
  // frames[s][c - first_chunk]: state s's complete frames of chunk c.
  const size_t held = shard.last_chunk - shard.first_chunk;
  std::vector<std::vector<FrameMatrix>> frames(static_cast<size_t>(n),
                                               std::vector<FrameMatrix>(held));
  for (size_t c = shard.first_chunk; c < shard.last_chunk; ++c) {
    std::vector<Eigen::Index> rows(static_cast<size_t>(n), 0);
    for_each_frame(c, [&](size_t s, const auto&) { ++rows[s]; });
    for (size_t s = 0; s < rows.size(); ++s) {
      frames[s][c - shard.first_chunk].resize(rows[s], dims);
      rows[s] = 0;
    }
    for_each_frame(c, [&](size_t s, const auto& row) {
      frames[s][c - shard.first_chunk].row(rows[s]++) = row;
    });
  }
  std::vector<models::GaussianMixtureDiagEmission::ComponentMatrix> means, variances;
  for (Eigen::Index i = 0; i < n; ++i) {
    // Maps are copy-constructible but not assignable: built in chunk order.
    std::vector<ConstFramesView> chunks;
    chunks.reserve(shard.chunks);
    for (size_t c = 0; c < shard.chunks; ++c) {
      if (c < shard.first_chunk || c >= shard.last_chunk) {
        chunks.emplace_back(nullptr, 0, dims);
        continue;
      }
      const FrameMatrix& f = frames[static_cast<size_t>(i)][c - shard.first_chunk];
      chunks.emplace_back(f.data(), f.rows(), f.cols());
    }
    EmissionInitOptions init = options.init;
    init.seed = seed + static_cast<uint64_t>(i);
    const models::GaussianDiagEmission c = KMeansGaussian(chunks, k, init, communicator);
    means.emplace_back(c.means());
    variances.emplace_back(c.variances());
  }
  return models::GaussianMixtureDiagEmission(
      Eigen::MatrixXd::Constant(n, k, 1.0 / static_cast<double>(k)), std::move(means),
      std::move(variances));
}

models::StateChain Chain(Eigen::Index n, const StartOptions& options) {
  models::StateChain chain = options.topology == Topology::kErgodic
                                 ? ErgodicChain(n)
                                 : LeftToRightChain(n, options.max_jump);
  if (options.transition_mask.size() == 0 && options.initial_states.empty()) return chain;
  return ConstrainChain(chain, options.transition_mask, options.initial_states);
}

models::GaussianDiagEmission StartEmission(std::type_identity<models::GaussianDiagEmission>,
                                           std::span<const ConstFramesView> sequences,
                                           Eigen::Index n, const StartOptions& options, int restart,
                                           Communicator* communicator) {
  EmissionInitOptions init = options.init;
  init.seed = RestartSeed(options.init.seed, restart);
  if (options.topology == Topology::kErgodic)
    return KMeansGaussian(sequences, n, init, communicator);
  if (restart == 0) return UniformSegmentationGaussian(sequences, n, init, communicator);
  CheckDimensions(sequences);
  std::mt19937_64 rng(init.seed);
  return GaussianFromAssignment(sequences, SegmentAll(sequences, n, restart, options, rng), n,
                                options.init.variance_floor, communicator);
}

models::GaussianMixtureDiagEmission StartEmission(
    std::type_identity<models::GaussianMixtureDiagEmission>,
    std::span<const ConstFramesView> sequences, Eigen::Index n, const StartOptions& options,
    int restart, Communicator* communicator) {
  CheckDimensions(sequences);
  const uint64_t seed = RestartSeed(options.init.seed, restart);
  Assignment states;
  if (options.topology == Topology::kErgodic) {
    EmissionInitOptions init = options.init;
    init.seed = seed;
    states = NearestCentre(sequences, KMeansGaussian(sequences, n, init, communicator).means());
  } else {
    std::mt19937_64 rng(seed);
    states = SegmentAll(sequences, n, restart, options, rng);
  }
  return MixtureFromAssignment(sequences, states, n, options, seed, communicator);
}

// Full covariances start from the diagonal start of the same restart (the same
// means, the variances on the diagonal): EM then learns the correlations, and
// the start stays positive definite whatever the data's rank.
models::GaussianFullEmission StartEmission(std::type_identity<models::GaussianFullEmission>,
                                           std::span<const ConstFramesView> sequences,
                                           Eigen::Index n, const StartOptions& options, int restart,
                                           Communicator* communicator) {
  const models::GaussianDiagEmission diag =
      StartEmission(std::type_identity<models::GaussianDiagEmission>{}, sequences, n, options,
                    restart, communicator);
  std::vector<Eigen::MatrixXd> covariances;
  for (Eigen::Index i = 0; i < n; ++i) covariances.push_back(diag.variances().row(i).asDiagonal());
  return models::GaussianFullEmission(diag.means(), std::move(covariances));
}

models::GaussianMixtureFullEmission StartEmission(
    std::type_identity<models::GaussianMixtureFullEmission>,
    std::span<const ConstFramesView> sequences, Eigen::Index n, const StartOptions& options,
    int restart, Communicator* communicator) {
  const models::GaussianMixtureDiagEmission diag =
      StartEmission(std::type_identity<models::GaussianMixtureDiagEmission>{}, sequences, n,
                    options, restart, communicator);
  std::vector<models::GaussianMixtureFullEmission::ComponentMatrix> means;
  std::vector<std::vector<Eigen::MatrixXd>> covariances(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    means.emplace_back(diag.means()[static_cast<size_t>(i)]);
    const auto& var = diag.variances()[static_cast<size_t>(i)];
    for (Eigen::Index k = 0; k < var.rows(); ++k) {
      covariances[static_cast<size_t>(i)].push_back(var.row(k).asDiagonal());
    }
  }
  return models::GaussianMixtureFullEmission(diag.weights(), std::move(means),
                                             std::move(covariances));
}

// The categorical start of one symbol channel: add-one counts of its symbols under the hard
// assignment `states` (a zero probability would stay zero under EM), for ergodic restarts >= 1
// every count times a uniform factor in [0.5, 1.5) drawn from `rng` (the segmentation alone barely
// separates ergodic states), then normalised. `symbol(k, t)` reads frame t of sequence k;
// `declared` > 0 fixes the symbol count, 0 takes the largest symbol + 1; `channel` (product
// emissions only) names the channel in errors. Categorical, product and
// classifier starts all count here, so a channel's start is the categorical
// one by construction. Spread over `communicator` (train/sharding.h): the
// largest symbol is the largest of the ranks', the counts are summed per
// chunk and merged in chunk order (whole numbers, so the same bits as one
// running count), and a bad symbol is the lowest chunk's, on every rank.
template <class SymbolAt>
Eigen::MatrixXd CategoricalStart(const Assignment& states, Eigen::Index n, Eigen::Index declared,
                                 SymbolAt symbol, std::optional<Eigen::Index> channel,
                                 const StartOptions& options, int restart, std::mt19937_64 rng,
                                 Communicator* communicator) {
  const std::string in_channel = channel ? fmt::format(" in channel {}", *channel) : "";
  const std::string of_channel = channel ? fmt::format(" channel {}", *channel) : "";
  LocalCommunicator local;
  Communicator& comm = OrLocal(communicator, local);
  const size_t total = states.size();
  const Shard shard = ShardOf(total, comm.rank(), comm.size());
  Eigen::Index symbols = declared;
  if (symbols == 0) {
    int64_t largest = -1;
    for (const std::string& part : GatherOrThrow(comm, [&] {
           int64_t mine = -1;
           for (size_t k = shard.begin; k < shard.end; ++k) {
             for (size_t t = 0; t < states[k].size(); ++t) {
               mine = std::max<int64_t>(mine, symbol(k, t));
             }
           }
           std::string bytes;
           PutInt(bytes, mine);
           return bytes;
         })) {
      StatisticsReader in(part);
      largest = std::max(largest, in.Int());
    }
    if (largest < 0) {
      throw InvalidArgument(fmt::format("no observed symbol{}, expected at least one", in_channel));
    }
    symbols = largest + 1;
  }
  if (symbols < 1) {
    throw InvalidArgument(fmt::format("{} symbols{}, expected at least 1", symbols, in_channel));
  }
  const Moments m = MergedMoments(comm, total, n, symbols, false, [&](size_t c, Moments& part) {
    for (size_t k = ChunkBegin(c, total, shard.chunks); k < ChunkBegin(c + 1, total, shard.chunks);
         ++k) {
      for (size_t t = 0; t < states[k].size(); ++t) {
        const int32_t v = symbol(k, t);
        if (v == models::CategoricalEmission::kMissing) continue;
        if (v < 0 || v >= symbols) {
          throw InvalidArgument(
              fmt::format("sequence {} frame {}{} has symbol {}, expected [-1, {})", k, t,
                          of_channel, v, symbols));
        }
        part.count(states[k][t], v) += 1.0;
      }
    }
  });
  Eigen::MatrixXd counts = (m.count.array() + 1.0).matrix();
  if (options.topology == Topology::kErgodic && restart > 0) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index v = 0; v < symbols; ++v) counts(i, v) *= 0.5 + Uniform01(rng);
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) counts.row(i) /= counts.row(i).sum();
  return counts;
}

models::CategoricalEmission StartEmission(std::type_identity<models::CategoricalEmission>,
                                          std::span<const std::span<const int32_t>> sequences,
                                          Eigen::Index n, const StartOptions& options, int restart,
                                          Communicator* communicator) {
  std::mt19937_64 rng(RestartSeed(options.init.seed, restart));
  const Assignment states = SegmentAll(sequences, n, restart, options, rng);
  return models::CategoricalEmission(CategoricalStart(
      states, n, options.symbols, [&](size_t k, size_t t) { return sequences[k][t]; }, std::nullopt,
      options, restart, rng, communicator));
}

// Every channel gets exactly the categorical start of that channel alone: one
// segmentation for all (the channels are streams of one recording, seed 001
// Table 1, and share its hidden state),
// and each channel's factors from a copy of the generator as it stands after
// the segmentation. The channels' parameters are independent, so equal factor
// streams couple nothing, and a one-channel product starts bit for bit like
// the categorical emission (a test checks both).
models::ProductCategoricalEmission StartEmission(
    std::type_identity<models::ProductCategoricalEmission>,
    std::span<const models::ConstSymbolsView> sequences, Eigen::Index n,
    const StartOptions& options, int restart, Communicator* communicator) {
  const Eigen::Index channels = sequences.front().cols();
  if (channels < 1) {
    throw InvalidArgument(fmt::format("{} channels, expected at least 1", channels));
  }
  for (size_t k = 0; k < sequences.size(); ++k) {
    if (sequences[k].cols() != channels) {
      throw InvalidArgument(fmt::format("sequence {} has {} channels, expected {} (as sequence 0)",
                                        k, sequences[k].cols(), channels));
    }
  }
  const auto declared = static_cast<Eigen::Index>(options.channel_symbols.size());
  if (declared != 0 && declared != channels) {
    throw InvalidArgument(fmt::format(
        "{} channel symbol counts, expected {} (one per channel) or none", declared, channels));
  }
  std::mt19937_64 rng(RestartSeed(options.init.seed, restart));
  const Assignment states = SegmentAll(sequences, n, restart, options, rng);
  std::vector<Eigen::MatrixXd> probabilities;
  for (Eigen::Index c = 0; c < channels; ++c) {
    const Eigen::Index symbols =
        declared == 0 ? options.symbols : options.channel_symbols[static_cast<size_t>(c)];
    probabilities.push_back(CategoricalStart(
        states, n, symbols,
        [&](size_t k, size_t t) { return sequences[k](static_cast<Eigen::Index>(t), c); }, c,
        options, restart, rng, communicator));
  }
  return models::ProductCategoricalEmission(std::move(probabilities));
}

// The classifier's confusion starts as the categorical start over its output
// labels, and is trainable: with trainable = false Maximize returns the
// emission unchanged (seed 001 section 3.3, for a confusion measured on labelled
// data), so Baum-Welch would keep the segmentation's counts as B forever and
// only the chain would learn. A measured confusion is fixed by building the
// model from it instead of starting from the data.
models::ClassifierPosteriorEmission StartEmission(
    std::type_identity<models::ClassifierPosteriorEmission>,
    std::span<const std::span<const int32_t>> sequences, Eigen::Index n,
    const StartOptions& options, int restart, Communicator* communicator) {
  models::CategoricalEmission start =
      StartEmission(std::type_identity<models::CategoricalEmission>{}, sequences, n, options,
                    restart, communicator);
  return models::ClassifierPosteriorEmission(start.probabilities(), /*trainable=*/true);
}

}  // namespace

uint64_t RestartSeed(uint64_t seed, int restart) {
  if (restart == 0) return seed;
  uint64_t z = seed + static_cast<uint64_t>(restart) * 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

template <models::EmissionModel E>
models::Hmm<E> StartModel(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                          const StartOptions& options, int restart) {
  return StartModel<E>(sequences, n, options, restart, nullptr);
}

template <models::EmissionModel E>
models::Hmm<E> StartModel(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                          const StartOptions& options, int restart, Communicator* communicator) {
  CheckCommon(sequences.size(), n);
  if (restart < 0) throw InvalidArgument(fmt::format("restart {}, expected ≥ 0", restart));
  return models::Hmm<E>(Chain(n, options), StartEmission(std::type_identity<E>{}, sequences, n,
                                                         options, restart, communicator));
}

template <models::EmissionModel E>
RestartResult<E> FitWithRestarts(std::span<const typename E::Sequence> sequences, Eigen::Index n,
                                 const RestartOptions& options) {
  if (options.restarts < 1) {
    throw InvalidArgument(fmt::format("{} restarts, expected at least 1", options.restarts));
  }
  if constexpr (std::is_same_v<typename E::Sequence, ConstFramesView>) {
    CheckNoOverflow(sequences, options.training.communicator);
  }
  std::optional<RestartResult<E>> result;
  std::vector<RestartTrace> traces;
  for (int r = 0; r < options.restarts; ++r) {
    // The start is spread over the E-steps' processes (train/distributed_start.h).
    BaumWelchResult<E> fit =
        BaumWelch(StartModel<E>(sequences, n, options.start, r, options.training.communicator),
                  sequences, options.training);
    // A converged run's last E-step scored the returned model; otherwise the
    // model was updated after its last E-step and is scored once more.
    const double ll =
        fit.converged && !fit.log_likelihoods.empty()
            ? fit.log_likelihoods.back()
            : Expectation(fit.model, sequences, options.training.communicator).log_likelihood;
    traces.push_back({.restart = r,
                      .seed = RestartSeed(options.start.init.seed, r),
                      .log_likelihoods = fit.log_likelihoods,
                      .updates = fit.updates,
                      .converged = fit.converged,
                      .final_log_likelihood = ll});
    // Strictly better only: ties keep the lowest restart.
    if (!result || ll > result->log_likelihood) {
      result.emplace(RestartResult<E>{std::move(fit), r, ll, {}});
    }
  }
  result->restarts = std::move(traces);
  return std::move(*result);
}

#define APPRENTICE_INSTANTIATE_RESTARTS(E)                                                 \
  template models::Hmm<E> StartModel<E>(std::span<const E::Sequence>, Eigen::Index,        \
                                        const StartOptions&, int);                         \
  template models::Hmm<E> StartModel<E>(std::span<const E::Sequence>, Eigen::Index,        \
                                        const StartOptions&, int, Communicator*);          \
  template RestartResult<E> FitWithRestarts<E>(std::span<const E::Sequence>, Eigen::Index, \
                                               const RestartOptions&);

APPRENTICE_INSTANTIATE_RESTARTS(models::CategoricalEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::GaussianDiagEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::GaussianMixtureDiagEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::GaussianFullEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::GaussianMixtureFullEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::ProductCategoricalEmission)
APPRENTICE_INSTANTIATE_RESTARTS(models::ClassifierPosteriorEmission)

}  // namespace apprentice::train
