// SPDX-License-Identifier: Apache-2.0
// Tests of the background worker (core/worker.h): jobs run in posting order
// on one thread other than the caller's, a job's exception reaches its
// future, and destruction waits for the running job (a job still queued then
// either ran or reports a broken promise: never a hang).

#include "apprentice/core/worker.h"

#include <chrono>
#include <future>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace apprentice {
namespace {

TEST(SerialWorker, RunsJobsInOrderOnOneOtherThread) {
  SerialWorker<int> worker;
  std::vector<int> order;  // Written by the worker only, read after the last get().
  std::vector<std::thread::id> threads;
  std::vector<std::future<int>> results;
  for (int i = 0; i < 50; ++i) {
    std::packaged_task<int()> task([i, &order, &threads] {
      order.push_back(i);
      threads.push_back(std::this_thread::get_id());
      return i * i;
    });
    results.push_back(task.get_future());
    worker.Post(std::move(task));
  }
  for (int i = 0; i < 50; ++i) EXPECT_EQ(results[static_cast<size_t>(i)].get(), i * i);
  ASSERT_EQ(order.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[static_cast<size_t>(i)], i);
  for (const std::thread::id id : threads) {
    EXPECT_EQ(id, threads.front());
    EXPECT_NE(id, std::this_thread::get_id());
  }
}

TEST(SerialWorker, AnExceptionReachesItsFutureAndLaterJobsStillRun) {
  SerialWorker<int> worker;
  std::packaged_task<int()> bad([]() -> int { throw std::runtime_error("job 0 failed"); });
  std::packaged_task<int()> good([] { return 7; });
  std::future<int> first = bad.get_future();
  std::future<int> second = good.get_future();
  worker.Post(std::move(bad));
  worker.Post(std::move(good));
  EXPECT_THROW(first.get(), std::runtime_error);
  EXPECT_EQ(second.get(), 7);
}

TEST(SerialWorker, DestructionWaitsForTheRunningJob) {
  std::promise<void> started;
  std::future<void> running = started.get_future();
  std::promise<void> release;
  std::shared_future<void> go = release.get_future().share();
  std::future<int> first;
  std::future<int> second;
  auto finished = std::make_shared<bool>(false);
  std::thread releaser;
  {
    SerialWorker<int> worker;
    std::packaged_task<int()> slow([&started, go, finished] {
      started.set_value();
      go.wait();
      *finished = true;
      return 1;
    });
    std::packaged_task<int()> never([] { return 2; });
    first = slow.get_future();
    second = never.get_future();
    worker.Post(std::move(slow));
    worker.Post(std::move(never));
    running.wait();  // The first job runs; the second is queued.
    releaser = std::thread([&release] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      release.set_value();
    });
  }  // Joins the worker only after the first job returned.
  releaser.join();
  EXPECT_TRUE(*finished);
  EXPECT_EQ(first.get(), 1);
  // Dropped unless the worker took it before it saw the stop (a slow caller).
  try {
    EXPECT_EQ(second.get(), 2);
  } catch (const std::future_error& e) {
    EXPECT_EQ(e.code(), std::future_errc::broken_promise);
  }
}

TEST(SerialWorker, AWorkerWithoutJobsIsDestroyedAtOnce) {
  // No thread was started: nothing to join, nothing to wait for.
  SerialWorker<int> worker;
}

}  // namespace
}  // namespace apprentice
