// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The communicator of a run spread over several processes (`mpirun -np N
/// apprentice ...`, docs/distributed.md): rank, size, an all-gather of byte
/// buffers in rank order and a barrier. The maths modules take a
/// Communicator*, never MPI: LocalCommunicator is the one process of an
/// ordinary run, mpi/mpi_communicator.h the Open MPI one (its own target,
/// built with APPRENTICE_WITH_MPI).
///
/// Every collective step is a GatherOrThrow: a rank whose part throws sends
/// its error instead of its bytes, and then every rank rethrows the error of
/// the lowest failing rank (same type, same message, same diagnostics), so
/// every process reports and exits alike and none waits for a rank that gave
/// up.

#include <cstdint>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

namespace apprentice {

/// A group of processes that exchange byte buffers.
class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;  ///< This process, in [0, size).
  virtual int size() const = 0;  ///< Processes of the run, >= 1.
  /// Every rank's `local` bytes, in rank order, on every rank. Collective:
  /// every rank calls it the same number of times.
  virtual std::vector<std::string> AllGather(std::string_view local) = 0;
  /// Returns when every rank has called it.
  virtual void Barrier() = 0;

  /// Wall-clock seconds spent inside AllGather (waiting for the slowest rank
  /// included), the number of calls and the bytes they returned to this
  /// rank: the communication of a run (docs/benchmarks.md, distributed).
  double exchange_seconds() const { return exchange_seconds_; }
  int64_t exchanges() const { return exchanges_; }
  int64_t exchanged_bytes() const { return exchanged_bytes_; }
  /// Seconds the callers spent merging what AllGather returned (the
  /// reduction's own arithmetic, AddReductionSeconds).
  double reduction_seconds() const { return reduction_seconds_; }
  void AddReductionSeconds(double seconds) { reduction_seconds_ += seconds; }

  /// Whether a GatherOrThrow of this communicator threw an error every rank
  /// agreed on. An error that reaches the top of a run without that was
  /// thrown on this rank alone (the other ranks may be waiting in a
  /// collective): the program must then end the whole job (MPI_Abort)
  /// rather than return.
  bool failure_agreed() const { return failure_agreed_; }

 protected:
  void CountExchange(double seconds, int64_t bytes) {
    exchange_seconds_ += seconds;
    exchanges_ += 1;
    exchanged_bytes_ += bytes;
  }

 private:
  double exchange_seconds_ = 0.0;
  double reduction_seconds_ = 0.0;
  int64_t exchanges_ = 0;
  int64_t exchanged_bytes_ = 0;
  bool failure_agreed_ = false;
  friend std::vector<std::string> internal_AgreedParts(Communicator&, std::vector<std::string>);
};

/// The one process of an ordinary run: rank 0 of 1.
class LocalCommunicator final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::string> AllGather(std::string_view local) override;
  void Barrier() override {}
};

/// The processes the launcher started, read from the environment that
/// mpirun (Open MPI: OMPI_COMM_WORLD_SIZE) or a PMI launcher (PMI_SIZE) sets
/// before the program runs; 1 when neither is set.
int LaunchedProcesses();

/// Whether a launcher started this process: one of OMPI_COMM_WORLD_SIZE,
/// PMI_SIZE or PMIX_RANK is set. Only then is MPI initialised (an ordinary
/// run or test never starts an MPI singleton).
bool StartedByLauncher();

/// Encodes the exception `e` (an apprentice::Error subclass keeps its type
/// and diagnostics; anything else becomes an Error with its what()).
std::string EncodeError(const std::exception_ptr& e);
/// The exception EncodeError encoded, ready to rethrow.
std::exception_ptr DecodeError(std::string_view bytes);

/// Runs `part()` (returning this rank's bytes) and all-gathers the result.
/// When any rank's part threw, every rank throws the lowest failing rank's
/// error (its original type); `communicator.AllGather` was still called
/// exactly once on every rank, so no rank waits for another.
template <class Part>
std::vector<std::string> GatherOrThrow(Communicator& communicator, Part&& part);

/// GatherOrThrow with nothing to exchange: every rank agrees on whether
/// `body()` succeeded everywhere, and throws the lowest failing rank's error
/// if not.
template <class Body>
void AgreeOnOutcome(Communicator& communicator, Body&& body) {
  GatherOrThrow(communicator, [&] {
    body();
    return std::string();
  });
}

/// The agreed outcome of the gathered `parts` (each a status byte then the
/// payload or an encoded error): throws the lowest failing rank's error
/// (marking the communicator's failure agreed), or strips the status bytes.
/// Internal to GatherOrThrow.
std::vector<std::string> internal_AgreedParts(Communicator& communicator,
                                              std::vector<std::string> parts);

template <class Part>
std::vector<std::string> GatherOrThrow(Communicator& communicator, Part&& part) {
  std::string local;
  try {
    local = std::string(1, '\1') + part();
  } catch (...) {
    local = std::string(1, '\0') + EncodeError(std::current_exception());
  }
  return internal_AgreedParts(communicator, communicator.AllGather(local));
}

}  // namespace apprentice
