// SPDX-License-Identifier: Apache-2.0
// Tests of io/import_rosbag.cc: on reference bags written by Debian's
// rosbag_storage (tests/data/rosbag/write_reference_bags.cc) and on bags the
// tests write themselves (rosbag_writer.h), valid and broken in one place.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "apprentice/io/dataset_io.h"
#include "apprentice/io/rosbag.h"
#include "import_test_util.h"
#include "rosbag_writer.h"

namespace apprentice::io {
namespace {

using namespace import_test;
using namespace rosbag_test;
using apprentice::testing::InvalidArgumentMessage;

const std::string kReference = apprentice::testing::TestDataDir() + "/rosbag";

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Names(const TimeSeries& s) {
  std::vector<std::string> names;
  for (const Channel& c : s.channels()) names.push_back(c.name);
  return names;
}

// The formulas of write_reference_bags.cc, read back through the library's bags.
TEST(ImportRosbagTest, ReferenceBagsOfTheRosLibrary) {
  for (const char* compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    const std::string file = kReference + "/reference_" + compression + ".bag";
    const Dataset d = ImportRosbag(file);
    EXPECT_EQ(d.name(), "rosbag");
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].id, std::string("reference_") + compression);
    EXPECT_EQ(d[0].metadata.at("time_origin"), "1700000000.500000000");
    EXPECT_EQ(d[0].metadata.at("time_source"), "header");
    EXPECT_EQ(d[0].metadata.at("topic_tracker_pose"), "/tracker/pose");
    EXPECT_EQ(d[0].metadata.at("type_ft"), "geometry_msgs/WrenchStamped");
    ASSERT_EQ(d.streams().size(), 3u);  // in the order of the bag's connections
    const TimeSeries& glove = d[0].stream("glove_joints");
    EXPECT_EQ(Names(glove), (std::vector<std::string>{"thumb", "index"}));
    ASSERT_EQ(glove.num_frames(), 20);
    for (int i = 0; i < 20; ++i) {
      EXPECT_NEAR(glove.Time(i), i / 100.0, 1e-9);
      EXPECT_DOUBLE_EQ(glove.frames()(i, 0), 0.01 * i);
      EXPECT_DOUBLE_EQ(glove.frames()(i, 1), -0.02 * i);
    }
    const TimeSeries& pose = d[0].stream("tracker_pose");
    EXPECT_EQ(Names(pose), (std::vector<std::string>{"pos_x", "pos_y", "pos_z", "quat_w", "quat_x",
                                                     "quat_y", "quat_z"}));
    ASSERT_EQ(pose.num_frames(), 10);
    EXPECT_NEAR(pose.Time(9), 9 / 50.0, 1e-9);
    const Eigen::RowVectorXd p9 = pose.frames().row(9);
    EXPECT_EQ(p9, (Eigen::RowVectorXd(7) << 18, 36, 54, 0.9, 0.1, 0.2, 0.3).finished());
    const TimeSeries& ft = d[0].stream("ft");
    ASSERT_EQ(ft.num_frames(), 5);
    EXPECT_NEAR(ft.Time(4), 4 / 25.0, 1e-9);
    EXPECT_EQ(ft.channels()[3], (Channel{"torque_x", "N m"}));
    const Eigen::RowVectorXd w4 = ft.frames().row(4);
    EXPECT_EQ(w4, (Eigen::RowVectorXd(6) << 16, -16, 9.81, 8, 0, -0.5).finished());
  }
}

TEST(ImportRosbagTest, ReceiveTimeAndSelectedTopics) {
  const Dataset d = ImportRosbag(kReference + "/reference_lz4.bag",
                                 {.topics = ParseRosbagTopics("/ft=wrench,/glove/joints=glove"),
                                  .time = RosbagTime::kReceive});
  ASSERT_EQ(d.streams().size(), 2u);
  EXPECT_EQ(d.streams()[0].name, "wrench");  // --topics order: the primary stream first
  EXPECT_EQ(d.streams()[1].name, "glove");
  EXPECT_EQ(d[0].metadata.at("time_origin"), "1700000000.503000000");  // received 3 ms late
  EXPECT_EQ(d[0].metadata.at("time_source"), "receive");
  EXPECT_NEAR(d[0].stream("glove").Time(19), 0.19, 1e-9);
}

// Three topics at 100, 50 and 20 Hz in two chunks, in every compression; the
// dataset folder keeps each stream's own times to the nanosecond.
std::string ThreeTopicBag(const std::string& compression) {
  std::string first = Connection(0, "/glove", "sensor_msgs/JointState", kJointStateMd5) +
                      Connection(1, "/tracker", "geometry_msgs/PoseStamped", kPoseStampedMd5) +
                      Connection(2, "/ft", "geometry_msgs/WrenchStamped", kWrenchStampedMd5);
  std::string second;
  for (uint32_t i = 0; i < 50; ++i) {
    std::string& chunk = i < 25 ? first : second;
    const uint32_t ns = i * 10000000;  // 100 Hz from t = 5 s
    chunk += Message(0, 5, ns, JointState(5, ns, {"a", "b", "c"}, {i * 1.0, i * 2.0, -1.0 * i}));
    if (i % 2 == 0) chunk += Message(1, 5, ns, PoseStamped(5, ns, {1, 2, 3, 0, 0, 0, 1}));
    if (i % 5 == 0) chunk += Message(2, 5, ns, WrenchStamped(5, ns, {i * 0.5, 0, 0, 0, 0, 1}));
  }
  return Bag({Chunk(first, compression), Chunk(second, compression)});
}

TEST(ImportRosbagTest, OwnBagsInEveryCompressionRoundTripThroughTheFolder) {
  for (const char* compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    TempDir dir;
    dir.Write("three.bag", ThreeTopicBag(compression));
    const Dataset d = ImportRosbag(dir / "three.bag");
    ASSERT_EQ(d.streams().size(), 3u);
    EXPECT_EQ(d[0].stream("glove").num_frames(), 50);
    EXPECT_EQ(d[0].stream("tracker").num_frames(), 25);
    EXPECT_EQ(d[0].stream("ft").num_frames(), 10);
    EXPECT_EQ(d[0].stream("tracker").frames()(3, 3), 1.0);  // quat_w
    EXPECT_EQ(d[0].metadata.at("time_origin"), "5.000000000");
    SaveDatasetFolder(d, dir / "out");
    const Dataset back = LoadDataset(dir / "out");
    for (const char* s : {"glove", "tracker", "ft"}) {
      const TimeSeries& a = d[0].stream(s);
      const TimeSeries& b = back[0].stream(s);
      ASSERT_EQ(a.num_frames(), b.num_frames()) << s;
      EXPECT_EQ(a.frames(), b.frames()) << s;
      for (int64_t t = 0; t < a.num_frames(); ++t) EXPECT_NEAR(a.Time(t), b.Time(t), 1e-9) << s;
    }
    EXPECT_NEAR(back[0].stream("ft").Time(9), 0.45, 1e-9);
  }
}

std::string ErrorOfBag(const std::string& bag, const RosbagImportOptions& options = {}) {
  TempDir dir;
  dir.Write("x.bag", bag);
  return InputErrorOf([&] { ImportRosbag(dir / "x.bag", options); });
}

std::string GloveChunk(const std::string& messages, const std::string& md5 = kJointStateMd5) {
  return Chunk(Connection(0, "/glove", "sensor_msgs/JointState", md5) + messages, "none");
}

TEST(ImportRosbagTest, TruncatedAnywhereIsAnInputError) {
  const std::string bag = ReadBytes(kReference + "/reference_bz2.bag");
  // Every cut inside the magic, a header, a chunk or the index.
  for (size_t cut : {size_t{5}, size_t{20}, size_t{100}, size_t{4200}, size_t{6000},
                     bag.size() - 40, bag.size() - 1}) {
    SCOPED_TRACE(cut);
    const std::string m = ErrorOfBag(bag.substr(0, cut));
    EXPECT_NE(m.find("x.bag"), std::string::npos) << m;
  }
  EXPECT_NE(ErrorOfBag(bag.substr(0, 4200)).find("truncated"), std::string::npos);
}

TEST(ImportRosbagTest, MalformedRecordsNameTheByte) {
  EXPECT_NE(ErrorOfBag("#ROSBAG V1.2\nxx").find("a bag 1.x file"), std::string::npos);
  EXPECT_NE(ErrorOfBag("PK\x03\x04").find("expected the bag 2.0 magic"), std::string::npos);
  // A header field without '=', at the first byte after the bag header.
  const size_t first = 13 + BagHeader().size();
  EXPECT_NE(ErrorOfBag(Bag({Record(Str("op"), "")}))
                .find("byte " + std::to_string(first) +
                      ": record header: expected a field name=value, found \"op\""),
            std::string::npos);
  // An unknown op, and a chunk inside a chunk.
  EXPECT_NE(ErrorOfBag(Bag({Record(Field("op", "\x09"), "")})).find("found 0x09"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({Chunk(Chunk("", "none"), "none")})).find("in a chunk, found 0x05"),
            std::string::npos);
  // A declared length of 4 GiB is refused before any allocation.
  std::string huge = Bag({GloveChunk("")});
  huge.replace(first, 4, U32(0xFFFFFF00u));
  EXPECT_NE(ErrorOfBag(huge).find("a record header of 4294967040 bytes, more than the limit of "
                                  "67108864 bytes (io::kRosbagMaxRecordBytes)"),
            std::string::npos);
  // A field longer than its header; a compression nobody writes.
  EXPECT_NE(ErrorOfBag(Bag({Record(U32(99) + "op=\x05", "")})).find("a field of 99 bytes"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({Chunk("", "zstd")})).find("expected none, bz2 or lz4, found \"zstd\""),
            std::string::npos);
}

TEST(ImportRosbagTest, ChunkBombsStopAtTheDeclaredSize) {
  const std::string records =
      Connection(0, "/glove", "sensor_msgs/JointState", kJointStateMd5) + std::string(1000, '\0');
  for (const char* compression : {"bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    // Declares 100 bytes, inflates to more: stopped at byte 101.
    EXPECT_NE(ErrorOfBag(Bag({Chunk(records, compression, 100)}))
                  .find("the chunk inflates to more than 100 bytes, but declares size 100"),
              std::string::npos);
    // Declares more than it holds.
    EXPECT_NE(ErrorOfBag(Bag({Chunk(records, compression, 5000)})).find("declares size 5000"),
              std::string::npos);
    // Declares more than the limit: refused before inflating.
    EXPECT_NE(ErrorOfBag(Bag({Chunk(records, compression, kRosbagMaxChunkBytes + 1)}))
                  .find("more than the limit of 67108864 bytes (io::kRosbagMaxChunkBytes)"),
              std::string::npos);
    // Corrupt compressed bytes.
    std::string corrupt = Bag({Chunk(records, compression)});
    corrupt[corrupt.size() - 20] ^= 0x5A;
    EXPECT_NE(ErrorOfBag(corrupt).find("chunk"), std::string::npos);
  }
}

TEST(ImportRosbagTest, TopicsTypesAndMd5) {
  const std::string msg = Message(0, 1, 0, JointState(1, 0, {"a"}, {1.0}));
  const std::string string_topic = Chunk(
      Connection(1, "/chatter", "std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"), "none");
  const std::string bag = Bag({GloveChunk(msg), string_topic});
  EXPECT_NE(ErrorOfBag(bag, {.topics = ParseRosbagTopics("/tracker")})
                .find("topic /tracker: not in the bag, found topics: /glove "
                      "(sensor_msgs/JointState), /chatter (std_msgs/String)"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(bag, {.topics = ParseRosbagTopics("/chatter")})
                .find("topic /chatter: expected sensor_msgs/JointState, geometry_msgs/PoseStamped "
                      "or geometry_msgs/WrenchStamped, found type \"std_msgs/String\""),
            std::string::npos);
  // By default the topics of a supported type; /chatter is left out.
  TempDir dir;
  dir.Write("b.bag", bag);
  EXPECT_EQ(ImportRosbag(dir / "b.bag").streams().size(), 1u);
  EXPECT_NE(ErrorOfBag(Bag({string_topic})).find("found topics: /chatter (std_msgs/String)"),
            std::string::npos);
  EXPECT_NE(
      ErrorOfBag(Bag({GloveChunk(msg, "0123456789abcdef0123456789abcdef")}))
          .find("topic /glove (sensor_msgs/JointState): expected md5sum "
                "3066dcd76a6cfaef579bd0f34173e9fd, found \"0123456789abcdef0123456789abcdef\""),
      std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({Chunk(msg, "none")}))
                .find("a message of connection 0, which no connection record before it declares"),
            std::string::npos);
  // The index section repeats the connections: a repetition must agree.
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(msg),
                            Connection(0, "/other", "sensor_msgs/JointState", kJointStateMd5)}))
                .find("connection 0: topic \"/other\" of type \"sensor_msgs/JointState\", but an "
                      "earlier record gave it topic \"/glove\""),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk("")}), {.topics = ParseRosbagTopics("/glove")})
                .find("topic /glove: no messages"),
            std::string::npos);
}

TEST(ImportRosbagTest, MessagesAndTimes) {
  const auto js = [](uint32_t sec, uint32_t nsec) {
    return Message(0, 9, 0, JointState(sec, nsec, {"a", "b"}, {1, 2}));
  };
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(js(2, 0) + js(1, 500))}))
                .find("message 2 of topic /glove (sensor_msgs/JointState): expected a time after "
                      "the previous message's 2.000000000, found 1.000000500"),
            std::string::npos);
  EXPECT_NE(
      ErrorOfBag(Bag({GloveChunk(js(2, 0) + js(2, 0))})).find("times of a topic must increase"),
      std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(js(0, 0))}))
                .find("found 0 (an unset stamp: use --time "
                      "receive)"),
            std::string::npos);
  // Under --time receive the same stamps are fine: all were received at 9 s, so
  // two messages are not increasing, one is.
  TempDir dir;
  dir.Write("r.bag", Bag({GloveChunk(js(0, 0))}));
  EXPECT_EQ(
      ImportRosbag(dir / "r.bag", {.time = RosbagTime::kReceive})[0].metadata.at("time_origin"),
      "9.000000000");
  // 1 ns apart 4e9 s after the first message: one double.
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(js(1, 0) + js(4000000000u, 0) + js(4000000000u, 1))}))
                .find("topic /glove: messages 2 and 3 are 1 ns apart at 3999999999"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(js(1, 1000000000))})).find("nanoseconds below 1e9"),
            std::string::npos);
  // Joint names that change, positions that do not match them, a short and a long message.
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(js(1, 0) +
                                       Message(0, 9, 0, JointState(2, 0, {"a", "c"}, {1, 2})))}))
                .find("message 2 of topic /glove (sensor_msgs/JointState): expected the joint "
                      "names of the topic's first message"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(Message(0, 9, 0, JointState(1, 0, {"a", "b"}, {1})))}))
                .find("as many positions as names (2), found 1"),
            std::string::npos);
  const std::string full = JointState(1, 0, {"a"}, {1});
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(Message(0, 9, 0, full.substr(0, full.size() - 4)))}))
                .find("the message ends where a uint32 was expected"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(Message(0, 9, 0, full + "x"))}))
                .find("1 bytes after the message's last field"),
            std::string::npos);
  // NaN is a missing value, kept.
  TempDir nan_dir;
  nan_dir.Write(
      "n.bag",
      Bag({GloveChunk(
          Message(0, 9, 0, JointState(1, 0, {"a"}, {std::numeric_limits<double>::quiet_NaN()})))}));
  EXPECT_TRUE(std::isnan(ImportRosbag(nan_dir / "n.bag")[0].stream("glove").frames()(0, 0)));
  // A name count of 4 billion allocates nothing.
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(Message(0, 9, 0, Header(1, 0) + U32(0xFFFFFFFFu)))}))
                .find("4294967295 elements of name, more than the 0 bytes left can hold"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(
                Bag({GloveChunk(Message(
                    0, 9, 0, JointState(1, 0, {"a"}, {std::numeric_limits<double>::infinity()})))}))
                .find("an infinite value"),
            std::string::npos);
  EXPECT_NE(ErrorOfBag(Bag({GloveChunk(Message(0, 9, 0, JointState(1, 0, {"time"}, {1})))}))
                .find("joint name: found \"time\", reserved"),
            std::string::npos);
}

TEST(ImportRosbagTest, ParseTopics) {
  const std::vector<RosbagTopic> t = ParseRosbagTopics("/a/b,/c=glove");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].topic, "/a/b");
  EXPECT_EQ(t[0].stream, "");
  EXPECT_EQ(t[1].stream, "glove");
  EXPECT_NE(InvalidArgumentMessage([] {
              ParseRosbagTopics("glove");
            }).find("expected TOPIC[=STREAM] with a topic starting with '/', found \"glove\""),
            std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([] { ParseRosbagTopics("/a,"); }).find("found \"\""),
            std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([] { ParseRosbagTopics("/a,/a=x"); }).find("named twice"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([] { ParseRosbagTopics("/a=../x"); }).find("stream of /a"),
            std::string::npos);
}

}  // namespace
}  // namespace apprentice::io
