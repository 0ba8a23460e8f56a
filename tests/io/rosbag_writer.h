// SPDX-License-Identifier: Apache-2.0
#pragma once

// A minimal writer of ROS 1 bags (format 2.0, http://wiki.ros.org/Bags/Format/2.0)
// for the tests of io/import_rosbag.cc and the fuzz seed corpus: the tests
// write their own bags, valid ones and ones broken in exactly one place. It
// writes the magic, a bag header, chunks (none, bz2 or lz4) holding
// connection and message records, and no index (the reader does not use it).

#include <bzlib.h>
#include <lz4frame.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace apprentice::io::rosbag_test {

inline std::string U32(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[static_cast<size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xFF);
  return s;
}
inline std::string F64(double v) {
  std::string s(8, '\0');
  std::memcpy(s.data(), &v, 8);
  return s;
}
inline std::string Str(const std::string& s) { return U32(static_cast<uint32_t>(s.size())) + s; }
inline std::string Field(const std::string& name, const std::string& value) {
  return Str(name + "=" + value);
}
inline std::string Record(const std::string& header, const std::string& data) {
  return Str(header) + Str(data);
}
inline std::string Time(uint32_t sec, uint32_t nsec) { return U32(sec) + U32(nsec); }

// A std_msgs/Header.
inline std::string Header(uint32_t sec, uint32_t nsec, const std::string& frame = "") {
  return U32(0) + Time(sec, nsec) + Str(frame);
}
inline std::string JointState(uint32_t sec, uint32_t nsec, const std::vector<std::string>& names,
                              const std::vector<double>& positions) {
  std::string m = Header(sec, nsec) + U32(static_cast<uint32_t>(names.size()));
  for (const std::string& n : names) m += Str(n);
  m += U32(static_cast<uint32_t>(positions.size()));
  for (double p : positions) m += F64(p);
  return m + U32(0) + U32(0);  // no velocity, no effort
}
// position x y z, orientation x y z w (the message's order).
inline std::string PoseStamped(uint32_t sec, uint32_t nsec, const std::vector<double>& v) {
  std::string m = Header(sec, nsec, "world");
  for (double x : v) m += F64(x);
  return m;
}
inline std::string WrenchStamped(uint32_t sec, uint32_t nsec, const std::vector<double>& v) {
  return PoseStamped(sec, nsec, v);
}

inline const char* kJointStateMd5 = "3066dcd76a6cfaef579bd0f34173e9fd";
inline const char* kPoseStampedMd5 = "d3812c3cbc69362b77dc0b19b345f8f5";
inline const char* kWrenchStampedMd5 = "d78d3cb249ce23087ade7e7d0c40cfa7";

inline std::string Connection(uint32_t id, const std::string& topic, const std::string& type,
                              const std::string& md5) {
  return Record(Field("op", "\x07") + Field("conn", U32(id)) + Field("topic", topic),
                Field("topic", topic) + Field("type", type) + Field("md5sum", md5) +
                    Field("message_definition", "(not read)"));
}
inline std::string Message(uint32_t conn, uint32_t sec, uint32_t nsec, const std::string& data) {
  return Record(Field("op", std::string(1, '\x02')) + Field("conn", U32(conn)) +
                    Field("time", Time(sec, nsec)),
                data);
}

inline std::string Compress(const std::string& plain, const std::string& compression) {
  if (compression == "none") return plain;
  std::string out(plain.size() + plain.size() / 100 + 1024, '\0');
  if (compression == "bz2") {
    auto n = static_cast<unsigned>(out.size());
    if (BZ2_bzBuffToBuffCompress(out.data(), &n, const_cast<char*>(plain.data()),
                                 static_cast<unsigned>(plain.size()), 9, 0, 0) != BZ_OK) {
      throw std::runtime_error("bz2 compression failed");
    }
    out.resize(n);
    return out;
  }
  out.resize(LZ4F_compressFrameBound(plain.size(), nullptr));
  const size_t n = LZ4F_compressFrame(out.data(), out.size(), plain.data(), plain.size(), nullptr);
  if (LZ4F_isError(n)) throw std::runtime_error("lz4 compression failed");
  out.resize(n);
  return out;
}

// A chunk of `records`; `declared` overrides its size field (a lying chunk).
inline std::string Chunk(const std::string& records, const std::string& compression,
                         int64_t declared = -1) {
  const auto size = static_cast<uint32_t>(declared >= 0 ? declared : int64_t(records.size()));
  return Record(Field("op", "\x05") + Field("compression", compression) + Field("size", U32(size)),
                Compress(records, compression));
}

inline std::string BagHeader() {
  return Record(Field("op", "\x03") + Field("index_pos", std::string(8, '\0')) +
                    Field("conn_count", U32(0)) + Field("chunk_count", U32(0)),
                std::string(16, ' '));
}

inline std::string Bag(const std::vector<std::string>& top_records) {
  std::string bag = "#ROSBAG V2.0\n" + BagHeader();
  for (const std::string& r : top_records) bag += r;
  return bag;
}

}  // namespace apprentice::io::rosbag_test
