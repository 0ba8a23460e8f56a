// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The Open MPI implementation of core/distributed.h's Communicator (target
/// apprentice::mpi, built when APPRENTICE_WITH_MPI is on). The header names
/// no MPI type, so its users need no MPI include path.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/distributed.h"

namespace apprentice::mpi {

/// MPI_COMM_WORLD of a run that mpirun started. Construct it once, only when
/// StartedByLauncher() (an ordinary run never initialises MPI); it calls
/// MPI_Init_thread (funnelled: only the calling thread talks to MPI; OpenMP
/// threads inside a rank do not) and its destructor MPI_Finalize.
class MpiCommunicator final : public Communicator {
 public:
  /// @throws Error if MPI cannot be initialised.
  MpiCommunicator(int* argc, char*** argv);
  ~MpiCommunicator() override;
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  /// MPI_Allgather of the sizes, then MPI_Allgatherv of the bytes.
  /// @throws Error if a rank's part is 2^31 bytes or more (MPI counts are
  ///   int; docs/distributed.md).
  std::vector<std::string> AllGather(std::string_view local) override;
  void Barrier() override;

  /// Ends every process of the job with `code` (MPI_Abort): for an error
  /// raised on this rank alone while the others may wait in a collective.
  [[noreturn]] void Abort(int code);

 private:
  int rank_ = 0;
  int size_ = 1;
  int64_t calls_ = 0;
};

}  // namespace apprentice::mpi
