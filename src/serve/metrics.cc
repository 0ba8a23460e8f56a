// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/metrics.h"

#include <fmt/format.h>

namespace apprentice::serve {

void Metrics::ObserveLatency(double seconds) {
  size_t b = 0;
  while (b < kLatencyBuckets.size() && seconds > kLatencyBuckets[b]) ++b;
  ++buckets_[b];
  ++latency_count_;
  latency_sum_ns_ += static_cast<int64_t>(seconds * 1e9);
}

void Metrics::QueueDelta(int64_t delta) {
  const int64_t now = queued_ += delta;
  int64_t seen = max_queued_.load();
  while (now > seen && !max_queued_.compare_exchange_weak(seen, now)) {
  }
}

std::string Metrics::Prometheus() const {
  std::string out;
  auto metric = [&out](const char* name, const char* type, const char* help, int64_t value) {
    out += fmt::format("# HELP {0} {1}\n# TYPE {0} {2}\n{0} {3}\n", name, help, type, value);
  };
  metric("apprentice_sessions", "gauge", "Sessions open now.", sessions_.load());
  metric("apprentice_sessions_total", "counter", "Sessions started.", sessions_total_.load());
  metric("apprentice_connections_total", "counter", "Connections accepted (HTTP, WebSocket, TCP).",
         connections_.load());
  metric("apprentice_frames_in_total", "counter", "Frames received.", frames_in_.load());
  metric("apprentice_frames_dropped_total", "counter",
         "Frames received but not decoded (refused, or at a session being dropped).",
         frames_dropped_.load());
  metric("apprentice_messages_out_total", "counter", "Server messages queued to clients.",
         messages_out_.load());
  metric("apprentice_client_errors_total", "counter", "Client messages answered with an error.",
         errors_.load());
  metric("apprentice_slow_clients_dropped_total", "counter",
         "Clients dropped for reading too slowly.", slow_drops_.load());
  metric("apprentice_queue_depth", "gauge", "Output messages queued, all clients.", queued_.load());
  metric("apprentice_queue_depth_max", "gauge", "Largest total of queued output messages seen.",
         max_queued_.load());
  out +=
      "# HELP apprentice_frame_latency_seconds From a frame's arrival to its outputs queued.\n"
      "# TYPE apprentice_frame_latency_seconds histogram\n";
  int64_t cumulative = 0;
  for (size_t b = 0; b <= kLatencyBuckets.size(); ++b) {
    cumulative += buckets_[b].load();
    const std::string le =
        b < kLatencyBuckets.size() ? fmt::format("{}", kLatencyBuckets[b]) : "+Inf";
    out += fmt::format("apprentice_frame_latency_seconds_bucket{{le=\"{}\"}} {}\n", le, cumulative);
  }
  out += fmt::format("apprentice_frame_latency_seconds_sum {}\n",
                     static_cast<double>(latency_sum_ns_.load()) * 1e-9);
  out += fmt::format("apprentice_frame_latency_seconds_count {}\n", latency_count_.load());
  return out;
}

}  // namespace apprentice::serve
