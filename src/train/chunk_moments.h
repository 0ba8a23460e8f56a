// SPDX-License-Identifier: Apache-2.0
#pragma once

// Per-group moments of the start models (k-means, segmentations), summed per
// fixed chunk of sequences and merged in chunk order (train/sharding.h), so a
// start is the same bits for any number of processes, one included. Private
// to src/train.

#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/distributed.h"
#include "apprentice/core/time_series.h"
#include "apprentice/train/sharding.h"
#include "statistics_bytes.h"

namespace apprentice::train {

// Count, sum and (optionally) sum of squares per group (row) and dimension.
struct Moments {
  Moments(Eigen::Index groups, Eigen::Index dims, bool squares)
      : count(Eigen::MatrixXd::Zero(groups, dims)),
        sum(count),
        sum_squares(squares ? count : Eigen::MatrixXd(0, dims)) {}
  // One observed value v of group g, dimension d.
  void Add(Eigen::Index g, Eigen::Index d, double v) {
    count(g, d) += 1.0;
    sum(g, d) += v;
    if (sum_squares.rows() > 0) sum_squares(g, d) += v * v;
  }
  Eigen::MatrixXd count, sum, sum_squares;
};

// The communicator to use: `communicator`, or `local` for a run alone.
inline Communicator& OrLocal(Communicator* communicator, LocalCommunicator& local) {
  return communicator != nullptr ? *communicator : local;
}

// The moments of all chunks of `sequences` sequences, merged in chunk order
// on every rank: `fill(chunk, moments)` adds the values of one of this rank's
// chunks to fresh moments.
template <class Fill>
Moments MergedMoments(Communicator& communicator, size_t sequences, Eigen::Index groups,
                      Eigen::Index dims, bool squares, Fill&& fill) {
  Moments total(groups, dims, squares);
  Moments part(groups, dims, squares);
  const size_t chunks = ChunkCount(sequences);
  GatherChunks(
      communicator, chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packed;
        for (size_t c = first; c < last; ++c) {
          Moments m(groups, dims, squares);
          fill(c, m);
          std::string bytes;
          PutArray(bytes, m.count.data(), m.count.size());
          PutArray(bytes, m.sum.data(), m.sum.size());
          PutArray(bytes, m.sum_squares.data(), m.sum_squares.size());
          packed.push_back(std::move(bytes));
        }
        return packed;
      },
      [&](std::string_view bytes) {
        StatisticsReader in(bytes);
        in.Array(part.count.data(), part.count.size());
        in.Array(part.sum.data(), part.sum.size());
        in.Array(part.sum_squares.data(), part.sum_squares.size());
        in.End();
        total.count += part.count;
        total.sum += part.sum;
        total.sum_squares += part.sum_squares;
      });
  return total;
}

// The moments of the observed (not NaN) values of `sequences` per group, the
// group of frame t of sequence k being `group(k, t)` (< 0: none), summed per
// chunk of the sequences and merged in chunk order over `communicator`
// (nullptr: this process alone).
template <class Group>
Moments GroupMoments(Communicator* communicator, std::span<const ConstFramesView> sequences,
                     Eigen::Index groups, Group&& group) {
  LocalCommunicator local;
  const size_t total = sequences.size();
  const size_t chunks = ChunkCount(total);
  const Eigen::Index dims = sequences.front().cols();
  return MergedMoments(
      OrLocal(communicator, local), total, groups, dims, true, [&](size_t c, Moments& part) {
        for (size_t k = ChunkBegin(c, total, chunks); k < ChunkBegin(c + 1, total, chunks); ++k) {
          const ConstFramesView& x = sequences[k];
          for (Eigen::Index t = 0; t < x.rows(); ++t) {
            const Eigen::Index g = group(k, t);
            if (g < 0) continue;
            for (Eigen::Index d = 0; d < dims; ++d) {
              if (!std::isnan(x(t, d))) part.Add(g, d, x(t, d));
            }
          }
        }
      });
}

}  // namespace apprentice::train
