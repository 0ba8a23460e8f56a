// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/recording.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

// Two hand-made streams and three steps: every number below is read off
// these definitions.
primitives::PrimitiveStreams Streams() {
  primitives::PrimitiveStreams s;
  primitives::PrimitiveStream gesture;
  gesture.name = "hand_gesture";
  gesture.vocabulary = primitives::VariableVocabulary("hand_gesture");
  gesture.events = {{.frame = 0, .time = 0.5, .symbol = 0},
                    {.frame = 3, .time = 0.95, .symbol = 2}};
  primitives::PrimitiveStream contact;
  contact.name = "hand_contact";
  contact.vocabulary = primitives::VariableVocabulary("hand_contact");
  contact.events = {{.frame = 0, .time = 0.5, .symbol = 0}, {.frame = 9, .time = 1.4, .symbol = 1}};
  s.streams = {gesture, contact};
  s.steps = 3;
  return s;
}

primitives::SampledHand Hand() {
  primitives::SampledHand h;
  h.frames = {0, 3, 6};
  h.times = {0.5, 0.65, 0.8};
  h.samples.position.resize(3, 3);
  h.samples.position << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9;
  return h;
}

TEST(ToRecording, CopiesEventsAndHandSteps) {
  const PrimitiveRecording r = ToRecording("d1", "s2", Streams(), Hand());
  EXPECT_EQ(r.id, "d1");
  EXPECT_EQ(r.subject, "s2");
  ASSERT_EQ(r.variables.size(), 2u);
  EXPECT_EQ(r.variable("hand_gesture").symbols, (std::vector<int32_t>{0, 2}));
  EXPECT_EQ(r.variable("hand_gesture").times, (std::vector<double>{0.5, 0.95}));
  EXPECT_EQ(r.variable("hand_contact").symbols, (std::vector<int32_t>{0, 1}));
  EXPECT_EQ(r.variable("hand_contact").size(), 2u);
  EXPECT_EQ(r.hand_times, (std::vector<double>{0.5, 0.65, 0.8}));
  ASSERT_EQ(r.hand_positions.size(), 3u);
  EXPECT_EQ(r.hand_positions[1], Eigen::Vector3d(0.4, 0.5, 0.6));
  // The span: first observation 0.5 s (step and events), last the contact
  // event at 1.4 s, after the last step (0.8 s).
  EXPECT_EQ(r.start_s, 0.5);
  EXPECT_EQ(r.end_s, 1.4);
}

TEST(ToRecording, RefusesInconsistentInput) {
  primitives::SampledHand h = Hand();
  h.samples.position.resize(2, 3);
  EXPECT_THROW((void)ToRecording("d", "", Streams(), h), InvalidArgument);
  primitives::PrimitiveStreams twice = Streams();
  twice.streams[1].name = "hand_gesture";
  EXPECT_THROW((void)ToRecording("d", "", twice, Hand()), InvalidArgument);
}

TEST(PrimitiveRecording, UnknownVariableNamesThePresentOnes) {
  const PrimitiveRecording r = ToRecording("d1", "", Streams(), Hand());
  APPRENTICE_EXPECT_THROW_WITH((void)r.variable("hand_z"), InvalidArgument,
                               "hand_contact, hand_gesture");
}

TEST(DefaultModelVariables, AreTheSeedsEightInItsOrder) {
  // Seed 003 section 4: hand_xyz, hand_z, hand_rotation, hand_orientation,
  // finger_bending, finger_pressure, demo_long, demo_short.
  EXPECT_EQ(
      DefaultModelVariables(),
      (std::vector<std::string>{"hand_xyz", "hand_z", "hand_rotation", "hand_orientation",
                                "finger_bending", "finger_pressure", "demo_long", "demo_short"}));
}

TEST(ToRecording, NoHandCoordinatesWithoutAPositionSensor) {
  primitives::SampledHand h = Hand();
  h.sensors.position = false;
  const PrimitiveRecording r = ToRecording("d1", "", Streams(), h);
  EXPECT_TRUE(r.hand_times.empty());
  EXPECT_TRUE(r.hand_positions.empty());
  // The span still comes from the steps and events.
  EXPECT_EQ(r.start_s, 0.5);
  EXPECT_EQ(r.end_s, 1.4);
}

TEST(SetUpVariables, LeaveOutTheVariablesOfAbsentSensors) {
  primitives::StreamOptions o;
  EXPECT_EQ(SetUpVariables(o, DefaultModelVariables()), DefaultModelVariables());
  o.sensors = {.glove = true, .orientation = true, .position = false};
  EXPECT_EQ(SetUpVariables(o, DefaultModelVariables()),
            (std::vector<std::string>{"hand_rotation", "hand_orientation", "finger_bending",
                                      "finger_pressure", "demo_long"}));
  o.sensors = {.glove = false, .orientation = false, .position = true};
  EXPECT_EQ(SetUpVariables(o, DefaultModelVariables()),
            (std::vector<std::string>{"hand_xyz", "hand_z", "demo_long", "demo_short"}));
}

}  // namespace
}  // namespace apprentice::pbd
