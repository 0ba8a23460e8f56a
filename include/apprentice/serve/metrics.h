// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The server's counters, gauges and latency histogram, and their Prometheus
/// text exposition (format 0.0.4) for /metrics. Thread-safe: every value is an
/// atomic, written by the session threads and read by the /metrics handler.

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

namespace apprentice::serve {

/// The upper bounds of the per-frame latency histogram, seconds (from a
/// frame's arrival to its outputs queued): 0.1 ms to 1 s, then +Inf.
inline constexpr std::array<double, 11> kLatencyBuckets = {
    0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.1, 0.25, 1.0};

class Metrics {
 public:
  /// A session started (+1) or ended (-1).
  void SessionStarted() {
    ++sessions_;
    ++sessions_total_;
  }
  void SessionEnded() { --sessions_; }
  /// A frame arrived (counted whether or not it was decoded).
  void FrameIn() { ++frames_in_; }
  /// A frame was not decoded: refused (error message) or arrived at a session
  /// being dropped.
  void FrameDropped() { ++frames_dropped_; }
  void MessageOut() { ++messages_out_; }
  void ClientError() { ++errors_; }
  /// A client was dropped for reading too slowly (queue limit).
  void SlowClientDropped() { ++slow_drops_; }
  void ConnectionAccepted() { ++connections_; }
  /// Records one frame's processing latency, seconds.
  void ObserveLatency(double seconds);
  /// The queue depth of one client changed by `delta` messages.
  void QueueDelta(int64_t delta);

  int64_t sessions() const { return sessions_.load(); }
  int64_t frames_in() const { return frames_in_.load(); }
  int64_t frames_dropped() const { return frames_dropped_.load(); }
  int64_t queued() const { return queued_.load(); }
  int64_t max_queued() const { return max_queued_.load(); }

  /// The Prometheus text: apprentice_sessions, apprentice_sessions_total,
  /// apprentice_connections_total, apprentice_frames_in_total,
  /// apprentice_frames_dropped_total, apprentice_messages_out_total,
  /// apprentice_client_errors_total, apprentice_slow_clients_dropped_total,
  /// apprentice_queue_depth, apprentice_queue_depth_max,
  /// apprentice_frame_latency_seconds (histogram).
  std::string Prometheus() const;

 private:
  std::atomic<int64_t> sessions_{0}, sessions_total_{0}, connections_{0};
  std::atomic<int64_t> frames_in_{0}, frames_dropped_{0}, messages_out_{0}, errors_{0};
  std::atomic<int64_t> slow_drops_{0}, queued_{0}, max_queued_{0};
  std::array<std::atomic<int64_t>, kLatencyBuckets.size() + 1> buckets_{};
  std::atomic<int64_t> latency_count_{0};
  std::atomic<int64_t> latency_sum_ns_{0};
};

}  // namespace apprentice::serve
