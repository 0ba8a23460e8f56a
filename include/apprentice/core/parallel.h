// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The one parallel loop of the library: independent jobs over OpenMP whose
/// results do not depend on the thread count. Each job writes only its own
/// output slot (callers reduce the slots in index order afterwards, or
/// ParallelForOrdered hands them over in index order as they complete), so the
/// schedule never changes a result; an exception thrown by a job is kept and
/// the one of the lowest index is rethrown after the loop (exceptions must not
/// leave an OpenMP region). Progress, when asked for, is reported only on the
/// calling thread (the rule of core/reporter.h). Header-only: it compiles to a
/// plain loop in a translation unit built without OpenMP.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "apprentice/core/reporter.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace apprentice {

/// Runs `body(i)` for i in [0, n) with a dynamic schedule (jobs differ in
/// cost; jobs are handed out in index order) on `threads` threads (<= 0 =
/// OpenMP's default). With n <= 1 no team is formed, so parallel regions
/// inside `body` get the threads. `progress(done)` is called on the calling
/// thread only (the team's thread 0), after jobs it ran, with the number of
/// jobs finished so far (never twice the same), and with n after the loop if
/// that was not the last call; it must not
/// throw. An exception thrown by `body` is rethrown after the loop, the one
/// of the lowest index first.
template <class Body, class Progress>
void ParallelFor(int64_t n, int threads, Body&& body, Progress&& progress) {
  if (n <= 0) return;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  std::atomic<int64_t> done{0};
  int64_t reported = 0;  // touched by the calling thread only
#ifdef _OPENMP
  const int team = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(team) if (n > 1)
#else
  (void)threads;
#endif
  for (int64_t i = 0; i < n; ++i) {
    try {
      body(i);
    } catch (...) {
      errors[static_cast<size_t>(i)] = std::current_exception();
    }
    const int64_t finished = done.fetch_add(1, std::memory_order_relaxed) + 1;
#ifdef _OPENMP
    if (omp_get_thread_num() != 0) continue;
#endif
    if (finished > reported) {
      reported = finished;
      progress(finished);
    }
  }
  if (reported < n) progress(n);
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

/// The loop without progress.
template <class Body>
void ParallelFor(int64_t n, int threads, Body&& body) {
  ParallelFor(n, threads, std::forward<Body>(body), [](int64_t) {});
}

/// ParallelFor over `produce(i)` whose results are handed to `consume(i,
/// result)` in index order: each result as soon as all before it have been
/// consumed, by the thread that completed that prefix, one consume at a time
/// (under a lock). So an in-order reduction keeps only the results that
/// finished ahead of their turn alive, not all n (the E-step's per-chunk
/// statistics: 50 alive at once on W2 of the peer harness were 1.2 MB freed
/// and trimmed each update, page-faulted back in by the next: 12 % of the
/// fit). After an exception in produce(i), nothing from i on is consumed;
/// the exception is rethrown as ParallelFor does.
template <class Produce, class Consume>
void ParallelForOrdered(int64_t n, int threads, Produce&& produce, Consume&& consume) {
  using Result = std::invoke_result_t<Produce&, int64_t>;
  std::vector<std::optional<Result>> pending(static_cast<size_t>(std::max<int64_t>(n, 0)));
  std::mutex mutex;
  int64_t next = 0;  // guarded by mutex
  ParallelFor(n, threads, [&](int64_t i) {
    Result result = produce(i);
    const std::lock_guard lock(mutex);
    pending[static_cast<size_t>(i)].emplace(std::move(result));
    while (next < n && pending[static_cast<size_t>(next)]) {
      consume(next, *pending[static_cast<size_t>(next)]);
      pending[static_cast<size_t>(next)].reset();
      ++next;
    }
  });
}

/// A progress hook for ParallelFor that forwards to `reporter` (nullptr =
/// silent) as `task`, `done` of `total`; the task string must outlive the loop.
inline auto ProgressOf(Reporter* reporter, std::string_view task, int64_t total) {
  return [reporter, task, total](int64_t done) { ProgressTo(reporter, task, done, total); };
}

}  // namespace apprentice
