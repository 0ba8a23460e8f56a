// SPDX-License-Identifier: Apache-2.0
// Fuzzes the ROS bag importer (io/import_rosbag.cc): the bytes go to a
// temporary .bag file, which ImportRosbag must either import or refuse with
// apprentice::InputError -- never crash, hang or allocate past its documented
// limits (kRosbagMaxRecordBytes, kRosbagMaxChunkBytes: a declared length or
// a bz2/lz4 chunk that inflates past its declared size stops there). The seed
// corpus (corpus/rosbag/) holds bags of tests/io/rosbag_writer.h: the three
// types in every compression, bombs, a wrong md5sum, a wrong type, times out
// of order.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/rosbag.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = apprentice::io;
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("rosbag_fuzz_" + std::to_string(getpid()) + ".bag"))
                                      .string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  for (io::RosbagTime time : {io::RosbagTime::kHeader, io::RosbagTime::kReceive}) {
    try {
      (void)io::ImportRosbag(path, {.time = time});
    } catch (const apprentice::InputError&) {
    }
  }
  std::remove(path.c_str());
  return 0;
}
