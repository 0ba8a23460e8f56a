// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/initialize.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/train/distributed_start.h"
#include "apprentice/train/sharding.h"
#include "chunk_moments.h"

namespace apprentice::train {
namespace {

// Uniform double in [0, 1) from the engine's raw bits, identical across
// standard libraries (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

bool Complete(const double* frame, Eigen::Index dims) {
  for (Eigen::Index d = 0; d < dims; ++d) {
    if (std::isnan(frame[d])) return false;
  }
  return true;
}

Eigen::Index Dimensions(std::span<const ConstFramesView> sequences) {
  if (sequences.empty()) throw InvalidArgument("no sequences, expected at least one");
  const Eigen::Index dims = sequences.front().cols();
  for (size_t k = 0; k < sequences.size(); ++k) {
    if (sequences[k].cols() != dims) {
      throw InvalidArgument(
          fmt::format("sequence {} has {} dimensions, expected {}", k, sequences[k].cols(), dims));
    }
  }
  return dims;
}

// Mean and variance (floored) per group from weighted sums.
models::GaussianDiagEmission FromSums(const Eigen::MatrixXd& count, const Eigen::MatrixXd& sum,
                                      const Eigen::MatrixXd& sum_squares, double floor) {
  Eigen::MatrixXd mean = sum.array() / count.array();
  Eigen::MatrixXd var = (sum_squares.array() / count.array() - mean.array().square()).max(floor);
  return models::GaussianDiagEmission(std::move(mean), std::move(var));
}

}  // namespace

models::StateChain ErgodicChain(Eigen::Index n, double stay) {
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  if (!(stay >= 0.0 && stay <= 1.0))
    throw InvalidArgument(fmt::format("stay probability {}, expected [0, 1]", stay));
  if (n == 1) return models::StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1));
  Eigen::MatrixXd a = Eigen::MatrixXd::Constant(n, n, (1.0 - stay) / static_cast<double>(n - 1));
  a.diagonal().setConstant(stay);
  return models::StateChain(Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n)),
                            std::move(a));
}

models::StateChain LeftToRightChain(Eigen::Index n, int max_jump, double stay) {
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  if (max_jump < 1)
    throw InvalidArgument(fmt::format("maximum jump {}, expected at least 1", max_jump));
  if (!(stay > 0.0 && stay < 1.0))
    throw InvalidArgument(fmt::format("stay probability {}, expected (0, 1)", stay));
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index reach = std::min<Eigen::Index>(max_jump, n - 1 - i);
    if (reach == 0) {
      a(i, i) = 1.0;  // The last state is absorbing.
      continue;
    }
    a(i, i) = stay;
    for (Eigen::Index k = 1; k <= reach; ++k)
      a(i, i + k) = (1.0 - stay) / static_cast<double>(reach);
  }
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  initial(0) = 1.0;
  return models::StateChain(std::move(initial), std::move(a));
}

models::StateChain ConstrainChain(const models::StateChain& chain, const Eigen::MatrixXd& mask,
                                  std::span<const Eigen::Index> initial_states) {
  const Eigen::Index n = chain.num_states();
  Eigen::MatrixXd allowed = Eigen::MatrixXd::Ones(n, n);
  if (mask.size() > 0) {
    if (mask.rows() != n || mask.cols() != n) {
      throw InvalidArgument(fmt::format("transition mask is {}×{}, expected {}×{} (the states)",
                                        mask.rows(), mask.cols(), n, n));
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        if (mask(i, j) != 0.0 && mask(i, j) != 1.0) {
          throw InvalidArgument(
              fmt::format("transition mask ({}, {}) is {}, expected 0 or 1", i, j, mask(i, j)));
        }
      }
    }
    allowed = mask;
  }
  Eigen::MatrixXd a = chain.transitions().cwiseProduct(allowed);
  std::optional<Eigen::VectorXd> exit = chain.exit();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ends = exit ? (*exit)(i) : 0.0;
    double total = a.row(i).sum() + ends;
    if (!(total > 0.0)) {
      // Nothing of the old row survives: spread evenly over the allowed successors.
      const double count = allowed.row(i).sum();
      if (count == 0.0) {
        throw InvalidArgument(
            fmt::format("the transition mask leaves state {} no successor{}, expected at least one",
                        i, exit ? " and its exit probability is 0" : ""));
      }
      a.row(i) = allowed.row(i) / count;
      continue;
    }
    a.row(i) /= total;
    if (exit) (*exit)(i) = ends / total;
  }
  Eigen::VectorXd initial = chain.initial();
  if (!initial_states.empty()) {
    Eigen::VectorXd keep = Eigen::VectorXd::Zero(n);
    for (Eigen::Index s : initial_states) {
      if (s < 0 || s >= n) {
        throw InvalidArgument(fmt::format("initial state {}, expected a state in [0, {})", s, n));
      }
      keep(s) = 1.0;
    }
    initial = initial.cwiseProduct(keep);
    initial = initial.sum() > 0.0 ? Eigen::VectorXd(initial / initial.sum())
                                  : Eigen::VectorXd(keep / keep.sum());
  }
  return models::StateChain(std::move(initial), std::move(a), std::move(exit), chain.kernel());
}

models::GaussianDiagEmission UniformSegmentationGaussian(std::span<const ConstFramesView> sequences,
                                                         Eigen::Index n,
                                                         const EmissionInitOptions& options) {
  return UniformSegmentationGaussian(sequences, n, options, nullptr);
}

models::GaussianDiagEmission UniformSegmentationGaussian(std::span<const ConstFramesView> sequences,
                                                         Eigen::Index n,
                                                         const EmissionInitOptions& options,
                                                         Communicator* communicator) {
  Dimensions(sequences);  // Every sequence with the same dimensions.
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  // Part floor(t n / T) of each sequence.
  const Moments m = GroupMoments(communicator, sequences, n, [&](size_t k, Eigen::Index t) {
    return t * n / std::max<Eigen::Index>(sequences[k].rows(), 1);
  });
  for (Eigen::Index i = 0; i < n; ++i) {
    if (m.count.row(i).minCoeff() == 0.0) {
      throw InvalidArgument(
          fmt::format("state {} receives no observed value from uniform segmentation, expected "
                      "sequences of at least {} frames",
                      i, n));
    }
  }
  return FromSums(m.count, m.sum, m.sum_squares, options.variance_floor);
}

namespace {

// The complete frames of this rank's chunks, numbered in chunk order across
// all ranks (`offset[c]` = the complete frames of the chunks before c).
struct ChunkFrames {
  Shard shard;
  std::vector<std::vector<const double*>> frames;  // per chunk of this rank
  std::vector<int64_t> offset;                     // chunks + 1 entries, every chunk's
  const std::vector<const double*>& of(size_t chunk) const {
    return frames[chunk - shard.first_chunk];
  }
  bool owns(size_t chunk) const { return chunk >= shard.first_chunk && chunk < shard.last_chunk; }
  // The chunk holding complete frame `f` (global number).
  size_t ChunkOf(int64_t f) const {
    return static_cast<size_t>(std::upper_bound(offset.begin(), offset.end(), f) - offset.begin() -
                               1);
  }
};

ChunkFrames CompleteFrames(Communicator& communicator, std::span<const ConstFramesView> sequences,
                           Eigen::Index dims) {
  ChunkFrames out;
  const size_t total = sequences.size();
  out.shard = ShardOf(total, communicator.rank(), communicator.size());
  const size_t chunks = out.shard.chunks;
  for (size_t c = out.shard.first_chunk; c < out.shard.last_chunk; ++c) {
    std::vector<const double*>& frames = out.frames.emplace_back();
    for (size_t k = ChunkBegin(c, total, chunks); k < ChunkBegin(c + 1, total, chunks); ++k) {
      const auto& x = sequences[k];
      for (Eigen::Index t = 0; t < x.rows(); ++t) {
        if (Complete(x.row(t).data(), dims)) frames.push_back(x.row(t).data());
      }
    }
  }
  out.offset.assign(1, 0);
  GatherChunks(
      communicator, chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packed(last - first);
        for (size_t c = first; c < last; ++c)
          PutInt(packed[c - first], static_cast<int64_t>(out.of(c).size()));
        return packed;
      },
      [&](std::string_view bytes) {
        StatisticsReader in(bytes);
        out.offset.push_back(out.offset.back() + in.Int());
      });
  return out;
}

// Every rank's copy of one frame of `chunk`: its owner evaluates `choose()`
// (a frame of its own) and sends it.
template <class Choose>
void ShareFrame(Communicator& communicator, const ChunkFrames& frames, size_t chunk,
                Eigen::Index dims, double* to, Choose&& choose) {
  const std::vector<std::string> parts = GatherOrThrow(communicator, [&] {
    if (!frames.owns(chunk)) return std::string();
    return std::string(reinterpret_cast<const char*>(choose()),
                       static_cast<size_t>(dims) * sizeof(double));
  });
  for (const std::string& part : parts) {
    if (!part.empty()) std::memcpy(to, part.data(), part.size());
  }
}

}  // namespace

models::GaussianDiagEmission KMeansGaussian(std::span<const ConstFramesView> sequences,
                                            Eigen::Index n, const EmissionInitOptions& options) {
  return KMeansGaussian(sequences, n, options, nullptr);
}

models::GaussianDiagEmission KMeansGaussian(std::span<const ConstFramesView> sequences,
                                            Eigen::Index n, const EmissionInitOptions& options,
                                            Communicator* shared) {
  const Eigen::Index dims = Dimensions(sequences);
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  LocalCommunicator local;
  Communicator& communicator = OrLocal(shared, local);
  const ChunkFrames frames = CompleteFrames(communicator, sequences, dims);
  const Shard& shard = frames.shard;
  const int64_t m = frames.offset.back();
  if (m < n)
    throw InvalidArgument(
        fmt::format("{} complete frames for {} states, expected at least as many", m, n));
  auto dist2 = [&](const double* a, const double* b) {
    double s = 0.0;
    for (Eigen::Index d = 0; d < dims; ++d) s += (a[d] - b[d]) * (a[d] - b[d]);
    return s;
  };
  // Every rank's copy of complete frame f (global number) as centre c.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> centres(n, dims);
  auto frame_as_centre = [&](int64_t f, Eigen::Index c) {
    const size_t chunk = frames.ChunkOf(f);
    ShareFrame(communicator, frames, chunk, dims, centres.row(c).data(),
               [&] { return frames.of(chunk)[static_cast<size_t>(f - frames.offset[chunk])]; });
  };
  // k-means++ seeding (Arthur & Vassilvitskii 2007): the next centre is a frame
  // drawn with probability proportional to its squared distance to the nearest
  // centre: first its chunk from the chunks' totals, then the frame in it.
  std::mt19937_64 rng(options.seed);
  std::vector<std::vector<double>> nearest;
  for (const auto& f : frames.frames)
    nearest.emplace_back(f.size(), std::numeric_limits<double>::infinity());
  frame_as_centre(static_cast<int64_t>(Uniform01(rng) * static_cast<double>(m)), 0);
  for (Eigen::Index c = 1; c < n; ++c) {
    std::vector<double> totals;
    GatherChunks(
        communicator, shard.chunks,
        [&](size_t first, size_t last) {
          std::vector<std::string> packed(last - first);
          for (size_t q = first; q < last; ++q) {
            const std::vector<const double*>& of = frames.of(q);
            std::vector<double>& near = nearest[q - shard.first_chunk];
            double sum = 0.0;
            for (size_t f = 0; f < of.size(); ++f) {
              near[f] = std::min(near[f], dist2(of[f], centres.row(c - 1).data()));
              sum += near[f];
            }
            packed[q - first].append(reinterpret_cast<const char*>(&sum), sizeof sum);
          }
          return packed;
        },
        [&](std::string_view bytes) {
          StatisticsReader in(bytes);
          totals.push_back(in.Double());
        });
    double total = 0.0;
    for (double t : totals) total += t;
    if (!(total > 0.0)) {
      frame_as_centre(static_cast<int64_t>(Uniform01(rng) * static_cast<double>(m)), c);
      continue;
    }
    double r = Uniform01(rng) * total;
    size_t chunk = shard.chunks;
    for (size_t q = 0; q < shard.chunks; ++q) {
      if (r - totals[q] < 0.0) {
        chunk = q;
        break;
      }
      r -= totals[q];
    }
    if (chunk == shard.chunks) {  // Rounding left the draw past every chunk.
      frame_as_centre(m - 1, c);
      continue;
    }
    ShareFrame(communicator, frames, chunk, dims, centres.row(c).data(), [&] {
      const std::vector<const double*>& of = frames.of(chunk);
      const std::vector<double>& near = nearest[chunk - shard.first_chunk];
      double left = r;
      for (size_t f = 0; f < of.size(); ++f) {
        left -= near[f];
        if (left < 0.0) return of[f];
      }
      return of.back();  // Rounding: the chunk's last frame.
    });
  }
  // Lloyd iterations; ties go to the lowest centre. An empty cluster keeps its centre.
  std::vector<std::vector<Eigen::Index>> assign;
  for (const auto& f : frames.frames) assign.emplace_back(f.size(), 0);
  auto cluster_moments = [&](bool squares) {
    return MergedMoments(communicator, sequences.size(), n, dims, squares,
                         [&](size_t q, Moments& part) {
                           const std::vector<const double*>& of = frames.of(q);
                           const std::vector<Eigen::Index>& to = assign[q - shard.first_chunk];
                           for (size_t f = 0; f < of.size(); ++f) {
                             for (Eigen::Index d = 0; d < dims; ++d) part.Add(to[f], d, of[f][d]);
                           }
                         });
  };
  for (int it = 0; it <= options.kmeans_iterations; ++it) {
    for (size_t q = 0; q < frames.frames.size(); ++q) {
      for (size_t f = 0; f < frames.frames[q].size(); ++f) {
        double best = std::numeric_limits<double>::infinity();
        for (Eigen::Index c = 0; c < n; ++c) {
          const double d = dist2(frames.frames[q][f], centres.row(c).data());
          if (d < best) {
            best = d;
            assign[q][f] = c;
          }
        }
      }
    }
    if (it == options.kmeans_iterations) break;
    const Moments sums = cluster_moments(false);
    for (Eigen::Index c = 0; c < n; ++c) {
      if (sums.count(c, 0) > 0.0) centres.row(c) = sums.sum.row(c) / sums.count(c, 0);
    }
  }
  Moments final_sums = cluster_moments(true);
  // A cluster that ended empty (duplicate frames) takes its centre and the floor.
  for (Eigen::Index c = 0; c < n; ++c) {
    if (final_sums.count(c, 0) == 0.0) {
      final_sums.count.row(c).setOnes();
      final_sums.sum.row(c) = centres.row(c);
      final_sums.sum_squares.row(c) = centres.row(c).array().square().matrix();
    }
  }
  return FromSums(final_sums.count, final_sums.sum, final_sums.sum_squares, options.variance_floor);
}

std::optional<Overflow> FindOverflow(std::span<const ConstFramesView> sequences,
                                     Communicator* communicator) {
  LocalCommunicator local;
  Communicator& comm = OrLocal(communicator, local);
  const size_t total = sequences.size();
  if (total == 0) return std::nullopt;
  Eigen::Index columns = 0;
  for (const auto& x : sequences) columns = std::max(columns, x.cols());
  const Shard shard = ShardOf(total, comm.rank(), comm.size());
  // Runs the sum of squares of chunk c's values from `sum` on; the first
  // value past the limit, if any.
  auto run = [&](size_t c, std::vector<double>& sum) -> std::optional<Overflow> {
    for (size_t k = ChunkBegin(c, total, shard.chunks); k < ChunkBegin(c + 1, total, shard.chunks);
         ++k) {
      const ConstFramesView& x = sequences[k];
      for (Eigen::Index t = 0; t < x.rows(); ++t) {
        for (Eigen::Index ch = 0; ch < x.cols(); ++ch) {
          const double v = x(t, ch);
          if (std::isnan(v)) continue;
          double& s = sum[static_cast<size_t>(ch)];
          s += v * v;
          if (!(s <= kMaxSumOfSquares)) {
            return Overflow{.sequence = k, .frame = t, .channel = ch, .value = v};
          }
        }
      }
    }
    return std::nullopt;
  };
  // The chunks' own sums first, then each chunk's run from the sum of the
  // chunks before it (added in chunk order).
  const auto width = static_cast<size_t>(columns);
  std::vector<double> before(width, 0.0);
  std::vector<std::vector<double>> prefix;
  GatherChunks(
      comm, shard.chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packed(last - first);
        for (size_t c = first; c < last; ++c) {
          std::vector<double> sum(width, 0.0);
          run(c, sum);
          PutArray(packed[c - first], sum.data(), columns);
        }
        return packed;
      },
      [&](std::string_view bytes) {
        prefix.push_back(before);
        std::vector<double> sum(width, 0.0);
        StatisticsReader in(bytes);
        in.Array(sum.data(), columns);
        for (size_t ch = 0; ch < width; ++ch) before[ch] += sum[ch];
      });
  const std::vector<std::string> found = GatherOrThrow(comm, [&] {
    std::string bytes;
    for (size_t c = shard.first_chunk; c < shard.last_chunk; ++c) {
      if (const auto o = run(c, prefix[c])) {
        PutInt(bytes, static_cast<int64_t>(o->sequence));
        PutInt(bytes, o->frame);
        PutInt(bytes, o->channel);
        bytes.append(reinterpret_cast<const char*>(&o->value), sizeof o->value);
        break;
      }
    }
    return bytes;
  });
  for (const std::string& bytes : found) {
    if (bytes.empty()) continue;
    StatisticsReader in(bytes);
    Overflow o;
    o.sequence = static_cast<size_t>(in.Int());
    o.frame = in.Int();
    o.channel = in.Int();
    o.value = in.Double();
    return o;
  }
  return std::nullopt;
}

std::optional<Overflow> FindOverflow(std::span<const ConstFramesView> sequences) {
  return FindOverflow(sequences, nullptr);
}

void CheckNoOverflow(std::span<const ConstFramesView> sequences) {
  CheckNoOverflow(sequences, nullptr);
}

void CheckNoOverflow(std::span<const ConstFramesView> sequences, Communicator* communicator) {
  if (const auto o = FindOverflow(sequences, communicator)) {
    throw InvalidArgument(fmt::format(
        "sequence {}, frame {}, channel {}: the sum of squares of the channel overflows at {} "
        "(expected values a Gaussian can be fitted to, |x| well below 1e153)",
        o->sequence, o->frame, o->channel, o->value));
  }
}

}  // namespace apprentice::train
