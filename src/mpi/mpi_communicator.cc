// SPDX-License-Identifier: Apache-2.0
#include "apprentice/mpi/mpi_communicator.h"

#include <mpi.h>

#include <chrono>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <string>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::mpi {
namespace {

// Test hook (tests/mpi, docs/distributed.md): APPRENTICE_MPI_TEST_KILL=R:K
// makes rank R kill itself (SIGKILL, no MPI_Finalize) on entering its K-th
// exchange, as a crashed or OOM-killed process would; mpirun must then end
// the job with an error instead of leaving the other ranks waiting.
void KillIfAsked(int rank, int64_t call) {
  const char* hook = std::getenv("APPRENTICE_MPI_TEST_KILL");
  if (hook == nullptr) return;
  int r = -1;
  long long k = -1;
  if (std::sscanf(hook, "%d:%lld", &r, &k) == 2 && r == rank && k == call) std::raise(SIGKILL);
}

void Check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(fmt::format("{} failed: {}", what, std::string(text, static_cast<size_t>(length))));
}

}  // namespace

MpiCommunicator::MpiCommunicator(int* argc, char*** argv) {
  int provided = 0;
  Check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  // Errors come back as codes (Check) rather than aborting inside MPI.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  Check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  Check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
}

MpiCommunicator::~MpiCommunicator() { MPI_Finalize(); }

std::vector<std::string> MpiCommunicator::AllGather(std::string_view local) {
  KillIfAsked(rank_, ++calls_);
  const auto start = std::chrono::steady_clock::now();
  // MPI counts are int: a part of 2 GiB or more is refused on every rank
  // (each sees every size before any byte moves).
  long long mine = static_cast<long long>(local.size());
  std::vector<long long> sizes(static_cast<size_t>(size_));
  Check(MPI_Allgather(&mine, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD),
        "MPI_Allgather");
  std::vector<int> counts(sizes.size()), offsets(sizes.size());
  long long total = 0;
  for (size_t r = 0; r < sizes.size(); ++r) {
    if (sizes[r] > INT_MAX || total + sizes[r] > INT_MAX) {
      throw Error(fmt::format(
          "rank {} would send {} bytes in one exchange (at most {} in all, MPI counts are int; "
          "docs/distributed.md)",
          r, sizes[r], INT_MAX));
    }
    counts[r] = static_cast<int>(sizes[r]);
    offsets[r] = static_cast<int>(total);
    total += sizes[r];
  }
  std::string all(static_cast<size_t>(total), '\0');
  Check(MPI_Allgatherv(local.data(), counts[static_cast<size_t>(rank_)], MPI_BYTE, all.data(),
                       counts.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD),
        "MPI_Allgatherv");
  std::vector<std::string> parts;
  parts.reserve(sizes.size());
  for (size_t r = 0; r < sizes.size(); ++r)
    parts.push_back(all.substr(static_cast<size_t>(offsets[r]), static_cast<size_t>(counts[r])));
  CountExchange(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                static_cast<int64_t>(total));
  return parts;
}

void MpiCommunicator::Barrier() { Check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }

void MpiCommunicator::Abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; this is for the compiler.
}

}  // namespace apprentice::mpi
