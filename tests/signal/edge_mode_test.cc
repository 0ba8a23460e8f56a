// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/edge_mode.h"
#include "test_util.h"

#include <gtest/gtest.h>

namespace apprentice::signal {
namespace {

using apprentice::testing::InvalidArgumentMessage;

TEST(SignalEdgeMode, NamesAreScipys) {
  for (EdgeMode mode : {EdgeMode::kReflect, EdgeMode::kNearest, EdgeMode::kMirror,
                        EdgeMode::kConstant, EdgeMode::kWrap, EdgeMode::kInterp}) {
    EXPECT_EQ(ParseEdgeMode(ToString(mode)), mode);
  }
  EXPECT_EQ(ToString(EdgeMode::kReflect), "reflect");
  EXPECT_EQ(ToString(EdgeMode::kMirror), "mirror");
  EXPECT_EQ(ToString(EdgeMode::kInterp), "interp");
  EXPECT_EQ(InvalidArgumentMessage([] { ParseEdgeMode("symmetric"); }),
            "edge mode: expected one of reflect, nearest, mirror, constant, wrap, interp, found "
            "\"symmetric\"");
}

TEST(SignalEdgeMode, NanPolicyNames) {
  EXPECT_EQ(ParseNanPolicy("ignore"), NanPolicy::kIgnore);
  EXPECT_EQ(ParseNanPolicy("propagate"), NanPolicy::kPropagate);
  EXPECT_EQ(ToString(NanPolicy::kIgnore), "ignore");
  EXPECT_EQ(ToString(NanPolicy::kPropagate), "propagate");
  EXPECT_EQ(InvalidArgumentMessage([] { ParseNanPolicy("skip"); }),
            "NaN policy: expected ignore or propagate, found \"skip\"");
}

}  // namespace
}  // namespace apprentice::signal
