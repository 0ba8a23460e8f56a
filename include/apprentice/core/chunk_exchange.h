// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The bytes of per-chunk sums sent between the ranks of a distributed run
/// (core/distributed.h): sizes and doubles, native byte order (every rank
/// runs the same build on the same kind of machine), and GatherChunks, the
/// merge of per-chunk sums in chunk order that makes a fit the same bits for
/// any number of processes (docs/distributed.md). Used by the E-step and
/// start statistics (train) and the learning steps of feature pipelines
/// (signal fitters, features).

#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/distributed.h"
#include "apprentice/core/error.h"

namespace apprentice {

inline void PutInt(std::string& out, int64_t v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

inline void PutArray(std::string& out, const double* data, Eigen::Index size) {
  PutInt(out, static_cast<int64_t>(size));
  out.append(reinterpret_cast<const char*>(data), static_cast<size_t>(size) * sizeof(double));
}

class ChunkReader {
 public:
  explicit ChunkReader(std::string_view bytes) : bytes_(bytes) {}
  int64_t Int() {
    int64_t v = 0;
    Take(&v, sizeof v);
    return v;
  }
  // An array of exactly `size` doubles.
  void Array(double* data, Eigen::Index size) {
    if (Int() != static_cast<int64_t>(size)) Mismatch();
    Take(data, static_cast<size_t>(size) * sizeof(double));
  }
  // A lazily allocated vector or matrix: resized to what was sent.
  template <class M>
  void Resizable(M& m, int64_t rows, int64_t cols) {
    if (rows < 0 || cols < 0 || rows > (int64_t{1} << 31) || cols > (int64_t{1} << 31)) Mismatch();
    if (rows * cols == 0) {
      m = M();  // empty; resize(0, 0) would assert for a vector type (cols fixed at 1)
    } else {
      m.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
    }
    Array(m.data(), m.size());
  }
  double Double() {
    double v = 0.0;
    Take(&v, sizeof v);
    return v;
  }
  // A length-prefixed block of bytes.
  std::string_view Block() {
    const int64_t n = Int();
    if (n < 0 || static_cast<uint64_t>(n) > bytes_.size() - at_) Mismatch();
    const std::string_view block = bytes_.substr(at_, static_cast<size_t>(n));
    at_ += static_cast<size_t>(n);
    return block;
  }
  bool AtEnd() const { return at_ == bytes_.size(); }
  // Bytes that are not what the reader expects.
  [[noreturn]] static void Mismatch() {
    throw Error(
        "the per-chunk sums received from another process do not fit this one's (every rank "
        "must run the same command on the same data)");
  }

  void End() const {
    if (!AtEnd()) Mismatch();
  }

 private:
  void Take(void* to, size_t n) {
    if (bytes_.size() - at_ < n) Mismatch();
    if (n > 0) std::memcpy(to, bytes_.data() + at_, n);
    at_ += n;
  }
  std::string_view bytes_;
  size_t at_ = 0;
};

// A sum over `chunks` fixed chunks (train/sharding.h): rank r of P packs its
// chunks [r C / P, (r + 1) C / P) (`pack(first, last)`, one string per
// chunk), the packs are all-gathered in rank order, which is chunk order,
// and `merge(bytes)` is called on every rank for every chunk in chunk order,
// so the total does not depend on P (docs/distributed.md).
template <class Pack, class Merge>
void GatherChunks(Communicator& communicator, size_t chunks, Pack&& pack, Merge&& merge) {
  const auto p = static_cast<size_t>(communicator.size());
  const auto r = static_cast<size_t>(communicator.rank());
  const std::vector<std::string> gathered = GatherOrThrow(communicator, [&] {
    std::string bytes;
    for (const std::string& packed : pack(r * chunks / p, (r + 1) * chunks / p)) {
      PutInt(bytes, static_cast<int64_t>(packed.size()));
      bytes += packed;
    }
    return bytes;
  });
  const auto start = std::chrono::steady_clock::now();
  for (const std::string& bytes : gathered) {
    ChunkReader in(bytes);
    while (!in.AtEnd()) merge(in.Block());
  }
  communicator.AddReductionSeconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace apprentice
