// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The ROS 1 bag importer (`apprentice dataset import rosbag`, docs/formats.md
/// section 12.5): the project's own reader of the bag 2.0 format
/// (http://wiki.ros.org/Bags/Format/2.0) for sensor_msgs/JointState,
/// geometry_msgs/PoseStamped and geometry_msgs/WrenchStamped. Debian's
/// rosbag_storage trusts the lengths a file declares (it allocates them, and
/// aborts on a failed allocation), so it is not used to read.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"

namespace apprentice::io {

/// The most bytes one record (header and data, compressed for a chunk) may
/// declare: 64 MiB. rosbag record writes chunks of 768 KiB.
inline constexpr int64_t kRosbagMaxRecordBytes = int64_t{64} << 20;
/// The most bytes a chunk may declare or inflate to (a bz2/lz4 bomb is
/// refused at this size): 64 MiB.
inline constexpr int64_t kRosbagMaxChunkBytes = int64_t{64} << 20;
/// The most messages of the selected topics one import reads (2^24: 4.6 hours
/// of one topic at 1 kHz).
inline constexpr int64_t kRosbagMaxMessages = int64_t{1} << 24;
/// The most numbers the streams may hold together (2^26, 512 MiB as doubles).
inline constexpr int64_t kRosbagMaxValues = int64_t{1} << 26;

/// The message types the importer reads.
enum class RosbagType { kJointState, kPoseStamped, kWrenchStamped };

/// The ROS name of a type (`sensor_msgs/JointState`, ...).
std::string_view RosbagTypeName(RosbagType type);
/// The md5sum a connection of the type must declare (its message definition,
/// as Debian's libsensor-msgs-dev / libgeometry-msgs-dev generate it).
std::string_view RosbagTypeMd5(RosbagType type);

/// One topic to import, as `--topics` names it: `TOPIC` or `TOPIC=STREAM`.
struct RosbagTopic {
  std::string topic;   ///< `/glove`.
  std::string stream;  ///< The stream name; empty = from the topic (`/a/b` -> `a_b`).
};

/// Parses `--topics`: comma-separated `TOPIC[=STREAM]`.
/// @throws InvalidArgument for an empty entry, a topic that does not start
///   with `/`, or a topic named twice.
std::vector<RosbagTopic> ParseRosbagTopics(std::string_view spec);

/// Where each message's time comes from.
enum class RosbagTime {
  kHeader,   ///< header.stamp (the sensor's time of the sample).
  kReceive,  ///< The time the recorder received the message.
};

/// Options of ImportRosbag.
struct RosbagImportOptions {
  /// The topics in stream order (the first is the primary stream); empty =
  /// every topic of a supported type, in the order of the bag's connections.
  std::vector<RosbagTopic> topics;
  RosbagTime time = RosbagTime::kHeader;
};

/// Imports one bag: dataset `rosbag`, one demonstration named after the file
/// (its stem, other characters than letters, digits, `_ - .` made `_`), one
/// timestamped stream per topic (JointState: one channel per joint name,
/// the positions; PoseStamped: pos_x, pos_y, pos_z, quat_w, quat_x, quat_y,
/// quat_z; WrenchStamped: force_x..z, torque_x..z), times in seconds from the
/// earliest time of any selected message (metadata time_origin).
/// @throws InputError naming the file and the byte offset for a malformed
///   bag, a limit passed, an unknown topic or one of another type (naming the
///   type found), a wrong md5sum, a message that does not parse, a zero stamp
///   under kHeader, or times that are not strictly increasing within a topic.
Dataset ImportRosbag(const std::string& path, const RosbagImportOptions& options = {});

}  // namespace apprentice::io
