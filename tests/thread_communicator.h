// SPDX-License-Identifier: Apache-2.0
#pragma once

// The ranks of a distributed run as threads of one test process
// (core/distributed.h): a Communicator whose AllGather meets the other
// threads' calls of the same round.

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "apprentice/core/distributed.h"

namespace apprentice {

// P ranks as threads of this process: AllGather waits until every rank has
// posted its bytes for this round, then hands everyone the same list.
class ThreadGroup {
 public:
  explicit ThreadGroup(int size) : size_(size), posted_(static_cast<size_t>(size)) {}
  std::vector<std::string> Exchange(int rank, std::string_view local) {
    std::unique_lock lock(mutex_);
    const int64_t round = round_;
    posted_[static_cast<size_t>(rank)] = std::string(local);
    if (++arrived_ == size_) {
      result_ = posted_;
      arrived_ = 0;
      ++round_;
      done_.notify_all();
    } else {
      done_.wait(lock, [&] { return round_ != round; });
    }
    return result_;
  }
  int size() const { return size_; }

 private:
  int size_;
  std::mutex mutex_;
  std::condition_variable done_;
  std::vector<std::string> posted_, result_;
  int arrived_ = 0;
  int64_t round_ = 0;
};

class ThreadCommunicator final : public Communicator {
 public:
  ThreadCommunicator(ThreadGroup& group, int rank) : group_(group), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return group_.size(); }
  std::vector<std::string> AllGather(std::string_view local) override {
    CountExchange(0.0, static_cast<int64_t>(local.size()));
    return group_.Exchange(rank_, local);
  }
  void Barrier() override { group_.Exchange(rank_, ""); }

 private:
  ThreadGroup& group_;
  int rank_;
};

// Runs body(communicator) on `ranks` threads; returns what each returned.
template <class T, class Body>
std::vector<T> OnRanks(int ranks, Body body) {
  ThreadGroup group(ranks);
  std::vector<T> out(static_cast<size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r) {
    threads.emplace_back([&, r] {
      ThreadCommunicator c(group, r);
      out[static_cast<size_t>(r)] = body(c);
    });
  }
  for (auto& t : threads) t.join();
  return out;
}

}  // namespace apprentice
