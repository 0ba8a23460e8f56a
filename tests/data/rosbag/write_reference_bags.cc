// SPDX-License-Identifier: Apache-2.0
// Writes the reference bags of tests/data/rosbag/ with Debian's rosbag_storage
// (librosbag-storage-dev), the ROS 1 library itself, so that the project's own
// reader (src/io/import_rosbag.cc) is checked against bags it did not write
// (tests/io/import_rosbag_test.cc, ReferenceBags). Not part of the build: the
// library is not needed to build or test apprentice. Rebuild the bags with
//   g++ -std=c++17 write_reference_bags.cc -I/usr/include/pluginlib \
//     -I/usr/include/class_loader -I/usr/include/ament_index_cpp \
//     -I/usr/include/rcpputils -I/usr/include/rcutils -lrosbag_storage \
//     -lroscpp_serialization -lrostime -lcpp_common -lconsole_bridge \
//     -lclass_loader -lboost_filesystem -o write_reference_bags
//   ./write_reference_bags        (run with no ROS environment: env -i works)
// Debian's rosbag_storage.pc names a pluginlib.pc that Debian does not ship,
// hence the include paths by hand. The values follow the formulas that the
// test checks: 20 JointState messages at 100 Hz, 10 PoseStamped at 50 Hz, 5
// WrenchStamped at 25 Hz, from header.stamp 1700000000.5 s.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/JointState.h>

#include <string>

namespace {

ros::Time Stamp(int i, int hz) {
  return ros::Time(1700000000, 500000000) + ros::Duration(double(i) / hz);
}

void Write(const std::string& path, rosbag::compression::CompressionType compression) {
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  bag.setCompression(compression);
  for (int i = 0; i < 20; ++i) {
    // Received 3 ms after the stamp.
    const ros::Duration lag(0.003);
    sensor_msgs::JointState js;
    js.header.stamp = Stamp(i, 100);
    js.name = {"thumb", "index"};
    js.position = {0.01 * i, -0.02 * i};
    js.velocity = {1.0, 2.0};
    bag.write("/glove/joints", js.header.stamp + lag, js);
    if (i % 2 == 0) {
      geometry_msgs::PoseStamped p;
      p.header.stamp = Stamp(i / 2, 50);
      p.header.frame_id = "world";
      p.pose.position.x = i;
      p.pose.position.y = 2 * i;
      p.pose.position.z = 3 * i;
      p.pose.orientation.x = 0.1;
      p.pose.orientation.y = 0.2;
      p.pose.orientation.z = 0.3;
      p.pose.orientation.w = 0.9;
      bag.write("/tracker/pose", p.header.stamp + lag, p);
    }
    if (i % 4 == 0) {
      geometry_msgs::WrenchStamped w;
      w.header.stamp = Stamp(i / 4, 25);
      w.wrench.force.x = i;
      w.wrench.force.y = -i;
      w.wrench.force.z = 9.81;
      w.wrench.torque.x = 0.5 * i;
      w.wrench.torque.y = 0;
      w.wrench.torque.z = -0.5;
      bag.write("/ft", w.header.stamp + lag, w);
    }
  }
  bag.close();
}

}  // namespace

int main() {
  Write("reference_none.bag", rosbag::compression::Uncompressed);
  Write("reference_bz2.bag", rosbag::compression::BZ2);
  Write("reference_lz4.bag", rosbag::compression::LZ4);
  return 0;
}
