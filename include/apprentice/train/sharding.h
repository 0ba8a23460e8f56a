// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The fixed chunking of training sequences, and the share of them that one
/// process of a distributed run holds (docs/distributed.md). Every sum over
/// the sequences that ends up in a model -- the E-step statistics, the
/// k-means and segmentation starts -- is taken per chunk and the chunks'
/// sums merged in chunk order, so the model depends on the data only, never
/// on the number of threads or processes.

#include <algorithm>
#include <cstddef>

namespace apprentice::train {

/// Chunks at most: C = min(sequences, kMaxChunks).
inline constexpr size_t kMaxChunks = 64;

/// The number of chunks of `sequences` sequences.
inline size_t ChunkCount(size_t sequences) { return std::min(sequences, kMaxChunks); }

/// The first sequence of chunk `c` of `chunks` over `sequences` (chunk c is
/// sequences [ChunkBegin(c), ChunkBegin(c + 1))).
inline size_t ChunkBegin(size_t c, size_t sequences, size_t chunks) {
  return c * sequences / chunks;
}

/// What rank `rank` of `processes` holds: chunks [first_chunk, last_chunk),
/// i.e. sequences [begin, end) of `sequences`.
struct Shard {
  size_t chunks = 0;
  size_t first_chunk = 0, last_chunk = 0;
  size_t begin = 0, end = 0;
};

inline Shard ShardOf(size_t sequences, int rank, int processes) {
  Shard s;
  s.chunks = ChunkCount(sequences);
  const auto r = static_cast<size_t>(rank);
  const auto p = static_cast<size_t>(processes);
  s.first_chunk = r * s.chunks / p;
  s.last_chunk = (r + 1) * s.chunks / p;
  s.begin = s.chunks == 0 ? 0 : ChunkBegin(s.first_chunk, sequences, s.chunks);
  s.end = s.chunks == 0 ? 0 : ChunkBegin(s.last_chunk, sequences, s.chunks);
  return s;
}

}  // namespace apprentice::train
