// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// One long-lived background thread that runs jobs in submission order, for
/// work a real-time caller hands off and collects later (seed 004's delayed
/// tree insert, assist/online_learner.h). Why not std::async: it starts a
/// thread per job, and on the 2-vCPU virtual machine of docs/benchmarks.md
/// the start of the new thread cost the caller 0.1-0.2 ms of CPU and stalled
/// it for up to one scheduler tick (2-4.5 ms of wall time inside the
/// std::async call) in 2-4 of 90 closing frames per run. Here a thread that
/// sleeps on a condition variable between jobs is woken, not created, and it
/// runs under SCHED_BATCH (Linux): the same share of the CPU as any thread
/// (so it is never starved on a loaded machine), but a wake-up of it never
/// preempts the thread that posted the job (1.3-3.5 ms stalls inside the
/// notify without it). The thread starts with the first job, so an owner
/// that never posts one costs no thread. Header-only: a template over the
/// result.

#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <thread>
#include <utility>

#include <pthread.h>
#include <sched.h>

namespace apprentice {

template <class Result>
class SerialWorker {
 public:
  SerialWorker() = default;
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;
  /// Waits for the job running, if any; jobs not started are dropped (their
  /// futures report std::future_errc::broken_promise).
  ~SerialWorker() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

  /// Queues `task` (its future taken by the caller before: an exception the
  /// job throws is rethrown by the future's get()).
  /// @throws std::system_error if the thread cannot be started.
  void Post(std::packaged_task<Result()> task) {
    {
      std::lock_guard lock(mutex_);
      jobs_.push_back(std::move(task));
      if (!thread_.joinable()) thread_ = std::thread([this] { Run(); });
    }
    wake_.notify_one();
  }

 private:
  void Run() {
#ifdef SCHED_BATCH
    // A hint: where the policy cannot be set the thread runs as it is.
    sched_param param{};
    param.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_BATCH, &param);
#endif
    for (;;) {
      std::packaged_task<Result()> task;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (stop_) return;
        task = std::move(jobs_.front());
        jobs_.pop_front();
      }
      task();  // Stores the result or the exception in the future.
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::packaged_task<Result()>> jobs_;
  bool stop_ = false;
  std::thread thread_;  // Last: started after the members it reads.
};

}  // namespace apprentice
