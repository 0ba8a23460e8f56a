// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apprentice::serve {
namespace {

using ::testing::HasSubstr;

TEST(Metrics, PrometheusTextWithCumulativeBuckets) {
  Metrics m;
  m.SessionStarted();
  m.SessionStarted();
  m.SessionEnded();
  for (int i = 0; i < 3; ++i) m.FrameIn();
  m.FrameDropped();
  m.ObserveLatency(0.00005);  // first bucket
  m.ObserveLatency(0.003);    // 0.005
  m.ObserveLatency(5.0);      // +Inf only
  m.QueueDelta(4);
  m.QueueDelta(-3);
  const std::string text = m.Prometheus();
  EXPECT_THAT(text, HasSubstr("# TYPE apprentice_sessions gauge\napprentice_sessions 1\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frames_in_total 3\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frames_dropped_total 1\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_queue_depth 1\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_queue_depth_max 4\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frame_latency_seconds_bucket{le=\"0.0001\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frame_latency_seconds_bucket{le=\"0.005\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frame_latency_seconds_bucket{le=\"1\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frame_latency_seconds_bucket{le=\"+Inf\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("apprentice_frame_latency_seconds_count 3\n"));
}

}  // namespace
}  // namespace apprentice::serve
