// SPDX-License-Identifier: Apache-2.0
// The ROS 1 bag importer (docs/formats.md section 12.5): the project's own
// reader of the bag 2.0 format (http://wiki.ros.org/Bags/Format/2.0).
//
// Why not Debian's rosbag_storage (librosbag-storage-dev 1.15): it does work
// outside a ROS environment (no ROS_* variable, no roscore; its pluginlib
// encryptor lookup walks /usr/share for package.xml files, finds no ament
// index entry and fails on nothing, and an unencrypted bag loads no plugin),
// and it wrote the reference bags of tests/data/rosbag. But it trusts the
// lengths a file declares: a record header length of 0xFFFFFF00 makes it
// allocate 4 GiB, and when that allocation fails it aborts (buffer.cpp:78
// `Assertion buffer_ failed`), so a hostile file crashes the process or takes
// unbounded memory. Its pkg-config file also names a pluginlib.pc that Debian
// does not ship. Here every declared length is checked against the bytes left
// and the limits of io/rosbag.h before anything is allocated; chunks inflate
// (bz2, lz4) into a buffer of their declared size, which is itself bounded, so
// a compression bomb stops there.
//
// The file is read sequentially, record by record, and the index records are
// skipped, so an unindexed bag (index_pos 0: its recorder stopped before
// writing the index) reads the same way if it ends on a whole record.
// Messages are decoded from their ROS serialization (little-endian, uint32
// lengths), and a connection's md5sum must be the one of the message
// definition decoded here.
#include <bzlib.h>
#include <lz4frame.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/paths.h"
#include "apprentice/io/rosbag.h"

namespace apprentice::io {
namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
// The record ops of the format (field `op`).
enum Op : uint8_t {
  kOpMessage = 0x02,
  kOpBagHeader,
  kOpIndex,
  kOpChunk,
  kOpChunkInfo,
  kOpConnection
};

uint32_t LoadU32(const char* p) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<uint8_t>(p[i]);
  return v;
}

// Where a record is, for messages: its byte in the file, or its offset in
// the uncompressed data of the chunk at byte `chunk`.
struct Where {
  int64_t offset = 0;
  int64_t chunk = -1;
  std::string Text() const {
    return chunk < 0 ? fmt::format("byte {}", offset)
                     : fmt::format("byte {} of the uncompressed data of the chunk at byte {}",
                                   offset, chunk);
  }
};

// Sequential bytes: the file or a chunk's uncompressed data.
class Input {
 public:
  virtual ~Input() = default;
  virtual int64_t Remaining() const = 0;
  virtual int64_t Offset() const = 0;
  virtual void Read(char* out, int64_t n) = 0;
  virtual void Skip(int64_t n) = 0;
};

class FileInput : public Input {
 public:
  FileInput(const std::string& path, int64_t size) : in_(path, std::ios::binary), size_(size) {}
  bool ok() const { return static_cast<bool>(in_); }
  int64_t Remaining() const override { return size_ - offset_; }
  int64_t Offset() const override { return offset_; }
  void Read(char* out, int64_t n) override {
    in_.read(out, n);
    if (in_.gcount() != n) throw IoError("read failed");
    offset_ += n;
  }
  void Skip(int64_t n) override {
    offset_ += n;
    in_.seekg(offset_);
    if (!in_) throw IoError("seek failed");
  }

 private:
  std::ifstream in_;
  int64_t size_ = 0;
  int64_t offset_ = 0;
};

class MemoryInput : public Input {
 public:
  explicit MemoryInput(std::string_view data) : data_(data) {}
  int64_t Remaining() const override { return static_cast<int64_t>(data_.size()) - offset_; }
  int64_t Offset() const override { return offset_; }
  void Read(char* out, int64_t n) override {
    std::memcpy(out, data_.data() + offset_, static_cast<size_t>(n));
    offset_ += n;
  }
  void Skip(int64_t n) override { offset_ += n; }

 private:
  std::string_view data_;
  int64_t offset_ = 0;
};

// One supported type: its names and how a message becomes a frame.
struct TypeInfo {
  RosbagType type;
  std::string_view name;
  std::string_view md5;
};
constexpr TypeInfo kTypes[] = {
    {RosbagType::kJointState, "sensor_msgs/JointState", "3066dcd76a6cfaef579bd0f34173e9fd"},
    {RosbagType::kPoseStamped, "geometry_msgs/PoseStamped", "d3812c3cbc69362b77dc0b19b345f8f5"},
    {RosbagType::kWrenchStamped, "geometry_msgs/WrenchStamped", "d78d3cb249ce23087ade7e7d0c40cfa7"},
};

std::optional<RosbagType> FindType(std::string_view name) {
  for (const TypeInfo& t : kTypes) {
    if (t.name == name) return t.type;
  }
  return std::nullopt;
}

// A message's ROS serialization, read with bounds checks.
class Cursor {
 public:
  explicit Cursor(std::string_view data) : data_(data) {}
  size_t left() const { return data_.size() - pos_; }
  // nullptr = the message is shorter than its definition.
  const char* Take(size_t n) {
    if (n > left()) return nullptr;
    const char* p = data_.data() + pos_;
    pos_ += n;
    return p;
  }

 private:
  std::string_view data_;
  size_t pos_ = 0;
};

// A decoded message: header.stamp and the frame's values.
struct Decoded {
  uint32_t sec = 0;
  uint32_t nsec = 0;
  std::vector<std::string> names;  // JointState only
  std::vector<double> values;
};

// What a message did not satisfy ("" = parsed).
class MessageParser {
 public:
  explicit MessageParser(std::string_view data) : c_(data) {}
  std::string problem;

  bool U32(uint32_t* v) {
    const char* p = c_.Take(4);
    if (p == nullptr) return Short("a uint32");
    *v = LoadU32(p);
    return true;
  }
  bool F64(double* v) {
    const char* p = c_.Take(8);
    if (p == nullptr) return Short("a float64");
    std::memcpy(v, p, 8);  // the x86/ARM little-endian IEEE double of the bag
    if (std::isinf(*v)) return Bad(fmt::format("an infinite value ({})", *v));
    return true;
  }
  bool String(std::string* s) {
    uint32_t n = 0;
    if (!U32(&n)) return false;
    const char* p = c_.Take(n);
    if (p == nullptr) return Short(fmt::format("a string of {} bytes", n));
    s->assign(p, n);
    return true;
  }
  // An array length, checked against the bytes left (each element takes at
  // least `min_bytes`), so that a huge count allocates nothing.
  bool Count(uint32_t* n, size_t min_bytes, std::string_view what) {
    if (!U32(n)) return false;
    if (static_cast<uint64_t>(*n) * min_bytes > c_.left()) {
      return Bad(fmt::format("{} elements of {}, more than the {} bytes left can hold", *n, what,
                             c_.left()));
    }
    return true;
  }
  bool Header(Decoded* d) {
    uint32_t seq = 0;
    std::string frame;
    if (!U32(&seq) || !U32(&d->sec) || !U32(&d->nsec) || !String(&frame)) return false;
    if (d->nsec >= 1000000000u) {
      return Bad(fmt::format("header.stamp nanoseconds below 1e9, found {}", d->nsec));
    }
    return true;
  }
  bool Doubles(int n, std::vector<double>* out) {
    for (int i = 0; i < n; ++i) {
      double v = 0;
      if (!F64(&v)) return false;
      out->push_back(v);
    }
    return true;
  }
  bool End() {
    if (c_.left() != 0)
      return Bad(fmt::format("{} bytes after the message's last field", c_.left()));
    return true;
  }

 private:
  bool Short(std::string_view what) {
    problem = fmt::format("the message ends where {} was expected", what);
    return false;
  }
  bool Bad(std::string what) {
    problem = std::move(what);
    return false;
  }
  Cursor c_;
};

// Decodes a message of `type`; returns "" or what is wrong.
std::string Decode(RosbagType type, std::string_view data, Decoded* d) {
  MessageParser p(data);
  if (!p.Header(d)) return p.problem;
  switch (type) {
    case RosbagType::kJointState: {
      uint32_t n = 0;
      if (!p.Count(&n, 4, "name")) return p.problem;
      d->names.resize(n);
      for (uint32_t i = 0; i < n; ++i) {
        if (!p.String(&d->names[i])) return p.problem;
      }
      uint32_t positions = 0;
      if (!p.Count(&positions, 8, "position")) return p.problem;
      if (positions != n) {
        return fmt::format("as many positions as names ({}), found {}", n, positions);
      }
      if (!p.Doubles(static_cast<int>(n), &d->values)) return p.problem;
      // velocity and effort: parsed for the message's length, not imported.
      for (const char* what : {"velocity", "effort"}) {
        uint32_t m = 0;
        std::vector<double> skip;
        if (!p.Count(&m, 8, what) || !p.Doubles(static_cast<int>(m), &skip)) return p.problem;
      }
      break;
    }
    case RosbagType::kPoseStamped: {
      // Point x y z, then Quaternion x y z w; stored as w x y z (our order).
      std::vector<double> v;
      if (!p.Doubles(7, &v)) return p.problem;
      d->values = {v[0], v[1], v[2], v[6], v[3], v[4], v[5]};
      break;
    }
    case RosbagType::kWrenchStamped:
      if (!p.Doubles(6, &d->values)) return p.problem;
      break;
  }
  if (!p.End()) return p.problem;
  return "";
}

std::vector<Channel> FixedChannels(RosbagType type) {
  if (type == RosbagType::kPoseStamped) {
    return {{"pos_x", "m"},  {"pos_y", "m"},  {"pos_z", "m"}, {"quat_w", "1"},
            {"quat_x", "1"}, {"quat_y", "1"}, {"quat_z", "1"}};
  }
  return {{"force_x", "N"},    {"force_y", "N"},    {"force_z", "N"},
          {"torque_x", "N m"}, {"torque_y", "N m"}, {"torque_z", "N m"}};
}

// `/a/b c` -> `a_b_c`: letters, digits, `_ - .` kept, a leading `-` or `.` made `_`.
std::string Sanitize(std::string_view text) {
  std::string out;
  for (char c : text) {
    const bool ok =
        std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
    out += ok ? c : '_';
  }
  if (!out.empty() && (out[0] == '-' || out[0] == '.')) out[0] = '_';
  return out.substr(0, kMaxIdLength);
}

std::string StreamFromTopic(std::string_view topic) {
  while (!topic.empty() && topic.front() == '/') topic.remove_prefix(1);
  const std::string s = Sanitize(topic);
  return s.empty() ? "topic" : s;
}

// One selected topic and what was read of it.
struct TopicData {
  std::string topic;
  std::string stream;
  std::optional<RosbagType> type;  // set by its first connection record
  std::vector<Channel> channels;
  std::vector<std::string> joint_names;
  std::vector<double> values;
  std::vector<int64_t> times_ns;
};

struct Connection {
  std::string topic;
  std::string type;
  TopicData* data = nullptr;  // nullptr = not imported
};

class BagReader {
 public:
  BagReader(std::string path, const RosbagImportOptions& options)
      : path_(std::move(path)), options_(options) {
    for (const RosbagTopic& t : options.topics) {
      auto d = std::make_unique<TopicData>();
      d->topic = t.topic;
      d->stream = t.stream.empty() ? StreamFromTopic(t.topic) : t.stream;
      topics_.push_back(std::move(d));
    }
  }

  void Read() {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path_, ec)) {
      Fail("the file does not exist or is not a regular file, expected a ROS bag");
    }
    const auto size = static_cast<int64_t>(std::filesystem::file_size(path_, ec));
    if (ec) Fail("cannot read the file size: " + ec.message());
    FileInput in(path_, size);
    if (!in.ok()) Fail("cannot open the file");
    std::string magic(std::min<int64_t>(size, static_cast<int64_t>(kMagic.size())), '\0');
    in.Read(magic.data(), static_cast<int64_t>(magic.size()));
    if (magic != kMagic) {
      const bool v1 = magic.starts_with("#ROSBAG V1");
      Fail(fmt::format("expected the bag 2.0 magic \"#ROSBAG V2.0\\n\", found {}{}",
                       QuoteFound(magic),
                       v1 ? " (a bag 1.x file: run rosbag reindex or rosbag "
                            "fix to write it as 2.0)"
                          : ""));
    }
    Records(in, -1);
  }

  Dataset Build() const;

 private:
  [[noreturn]] void Fail(std::string message) const {
    ThrowInputError(Location{.file = path_}, std::move(message));
  }
  [[noreturn]] void Fail(const Where& w, std::string message) const {
    Fail(fmt::format("{}: {}", w.Text(), message));
  }

  using Fields = std::map<std::string, std::string, std::less<>>;

  Fields ParseFields(std::string_view header, const Where& w) const {
    Fields fields;
    size_t pos = 0;
    while (pos < header.size()) {
      if (header.size() - pos < 4) {
        Fail(w, fmt::format("record header: expected a 4-byte field length, found {} bytes",
                            header.size() - pos));
      }
      const uint32_t n = LoadU32(header.data() + pos);
      pos += 4;
      if (n > header.size() - pos) {
        Fail(w, fmt::format("record header: a field of {} bytes, longer than the {} bytes left "
                            "in the header",
                            n, header.size() - pos));
      }
      const std::string_view field = header.substr(pos, n);
      pos += n;
      const size_t eq = field.find('=');
      if (eq == std::string_view::npos || eq == 0) {
        Fail(w, fmt::format("record header: expected a field name=value, found {}",
                            QuoteFound(field)));
      }
      if (!fields.emplace(std::string(field.substr(0, eq)), std::string(field.substr(eq + 1)))
               .second) {
        Fail(w, fmt::format("record header: field {} repeated", QuoteFound(field.substr(0, eq))));
      }
    }
    return fields;
  }

  const std::string& Field(const Fields& f, std::string_view name, size_t bytes,
                           const Where& w) const {
    const auto it = f.find(name);
    if (it == f.end()) Fail(w, fmt::format("record header: no field {}", name));
    if (bytes > 0 && it->second.size() != bytes) {
      Fail(w, fmt::format("record header: field {}: expected {} bytes, found {}", name, bytes,
                          it->second.size()));
    }
    return it->second;
  }

  uint32_t FieldU32(const Fields& f, std::string_view name, const Where& w) const {
    return LoadU32(Field(f, name, 4, w).data());
  }

  uint32_t Length(Input& in, std::string_view what, const Where& w) const {
    if (in.Remaining() < 4) {
      Fail(w, fmt::format("truncated: expected the 4-byte {} length, found {} bytes", what,
                          in.Remaining()));
    }
    char b[4];
    in.Read(b, 4);
    const uint32_t n = LoadU32(b);
    if (n > kRosbagMaxRecordBytes) {
      Fail(w, fmt::format("a record {} of {} bytes, more than the limit of {} bytes "
                          "(io::kRosbagMaxRecordBytes)",
                          what, n, kRosbagMaxRecordBytes));
    }
    if (n > in.Remaining()) {
      Fail(w, fmt::format("truncated: a record {} of {} bytes, but {} bytes are left", what, n,
                          in.Remaining()));
    }
    return n;
  }

  // Reads records to the end of `in` (the file, or a chunk's data when
  // `chunk` >= 0: connections and messages only).
  void Records(Input& in, int64_t chunk) {
    while (in.Remaining() > 0) {
      const Where w{in.Offset(), chunk};
      const uint32_t header_length = Length(in, "header", w);
      std::string header(header_length, '\0');
      in.Read(header.data(), header_length);
      const Fields fields = ParseFields(header, w);
      const uint32_t data_length = Length(in, "data", w);
      const std::string& op_field = Field(fields, "op", 1, w);
      const auto op = static_cast<uint8_t>(op_field[0]);
      const bool top = chunk < 0;
      if (op == kOpConnection || op == kOpMessage || (top && op == kOpChunk)) {
        std::string data(data_length, '\0');
        in.Read(data.data(), data_length);
        if (op == kOpConnection) {
          OnConnection(fields, data, w);
        } else if (op == kOpMessage) {
          OnMessage(fields, data, w);
        } else {
          OnChunk(fields, data, w);
        }
      } else if (top && (op == kOpBagHeader || op == kOpIndex || op == kOpChunkInfo)) {
        in.Skip(data_length);
      } else {
        Fail(w,
             fmt::format("expected a record op {}, found 0x{:02x}",
                         top ? "0x02-0x07" : "0x02 (message) or 0x07 (connection) in a chunk", op));
      }
    }
  }

  void OnChunk(const Fields& fields, const std::string& data, const Where& w) {
    const std::string& compression = Field(fields, "compression", 0, w);
    const uint32_t size = FieldU32(fields, "size", w);
    if (size > kRosbagMaxChunkBytes) {
      Fail(w, fmt::format("a chunk of {} uncompressed bytes, more than the limit of {} bytes "
                          "(io::kRosbagMaxChunkBytes)",
                          size, kRosbagMaxChunkBytes));
    }
    std::string plain;
    if (compression == "none") {
      if (data.size() != size) {
        Fail(w,
             fmt::format("an uncompressed chunk of {} bytes declares size {}", data.size(), size));
      }
      MemoryInput mi(data);
      Records(mi, w.offset);
      return;
    }
    // One byte more than declared: a chunk that fills it inflates past its size.
    plain.resize(static_cast<size_t>(size) + 1);
    size_t produced = 0;
    if (compression == "bz2") {
      produced = InflateBz2(data, plain, w);
    } else if (compression == "lz4") {
      produced = InflateLz4(data, plain, w);
    } else {
      Fail(w, fmt::format("chunk compression: expected none, bz2 or lz4, found {}",
                          QuoteFound(compression)));
    }
    if (produced != size) {
      Fail(w, fmt::format("the chunk inflates to {}{} bytes, but declares size {}",
                          produced > size ? "more than " : "", produced > size ? size : produced,
                          size));
    }
    MemoryInput mi(std::string_view(plain).substr(0, size));
    Records(mi, w.offset);
  }

  size_t InflateBz2(const std::string& data, std::string& out, const Where& w) const {
    bz_stream s{};
    if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) throw IoError("bz2: cannot start decompression");
    s.next_in = const_cast<char*>(data.data());
    s.avail_in = static_cast<unsigned>(data.size());
    s.next_out = out.data();
    s.avail_out = static_cast<unsigned>(out.size());
    int rc = BZ_OK;
    while (rc == BZ_OK && s.avail_out > 0) {
      const unsigned in_before = s.avail_in;
      const unsigned out_before = s.avail_out;
      rc = BZ2_bzDecompress(&s);
      if (rc == BZ_OK && s.avail_in == in_before && s.avail_out == out_before) break;
    }
    const size_t produced = out.size() - s.avail_out;
    BZ2_bzDecompressEnd(&s);
    if (rc != BZ_OK && rc != BZ_STREAM_END) {
      Fail(w, fmt::format("bz2 chunk: the compressed data is corrupt (libbz2 error {})", rc));
    }
    if (rc == BZ_OK && s.avail_out > 0) Fail(w, "bz2 chunk: the compressed data is truncated");
    return produced;
  }

  size_t InflateLz4(const std::string& data, std::string& out, const Where& w) const {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
      throw IoError("lz4: cannot start decompression");
    }
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(
        ctx, &LZ4F_freeDecompressionContext);
    size_t in_pos = 0;
    size_t out_pos = 0;
    size_t rc = 1;
    while (rc != 0 && out_pos < out.size()) {
      size_t in_n = data.size() - in_pos;
      size_t out_n = out.size() - out_pos;
      rc = LZ4F_decompress(ctx, out.data() + out_pos, &out_n, data.data() + in_pos, &in_n, nullptr);
      if (LZ4F_isError(rc)) {
        Fail(w,
             fmt::format("lz4 chunk: the compressed data is corrupt ({})", LZ4F_getErrorName(rc)));
      }
      in_pos += in_n;
      out_pos += out_n;
      if (in_n == 0 && out_n == 0) break;
    }
    if (rc != 0 && out_pos < out.size()) Fail(w, "lz4 chunk: the compressed data is truncated");
    return out_pos;
  }

  TopicData* Select(const std::string& topic) {
    for (auto& t : topics_) {
      if (t->topic == topic) return t.get();
    }
    return nullptr;
  }

  void OnConnection(const Fields& fields, const std::string& data, const Where& w) {
    const uint32_t id = FieldU32(fields, "conn", w);
    const std::string& topic = Field(fields, "topic", 0, w);
    const Fields header = ParseFields(data, w);
    const std::string& type = Field(header, "type", 0, w);
    const std::string& md5 = Field(header, "md5sum", 0, w);
    const auto known = connections_.find(id);
    if (known != connections_.end()) {
      // The index section repeats every connection: it must say the same.
      if (known->second.topic != topic || known->second.type != type) {
        Fail(w, fmt::format("connection {}: topic {} of type {}, but an earlier record gave it "
                            "topic {} of type {}",
                            id, QuoteFound(topic), QuoteFound(type),
                            QuoteFound(known->second.topic), QuoteFound(known->second.type)));
      }
      return;
    }
    Connection c{topic, type, nullptr};
    if (!topic_types_.contains(topic)) topic_order_.push_back(topic);
    topic_types_.emplace(topic, type);
    const std::optional<RosbagType> t = FindType(type);
    if (options_.topics.empty() && t && Select(topic) == nullptr) {
      auto d = std::make_unique<TopicData>();
      d->topic = topic;
      d->stream = StreamFromTopic(topic);
      topics_.push_back(std::move(d));
    }
    c.data = Select(topic);
    if (c.data != nullptr) {
      if (!t) {
        Fail(w, fmt::format("topic {}: expected sensor_msgs/JointState, "
                            "geometry_msgs/PoseStamped or geometry_msgs/WrenchStamped, found "
                            "type {}",
                            topic, QuoteFound(type)));
      }
      const std::string_view want = RosbagTypeMd5(*t);
      if (md5 != want) {
        Fail(w, fmt::format("topic {} ({}): expected md5sum {}, found {} (the bag was recorded "
                            "with another definition of the message)",
                            topic, type, want, QuoteFound(md5)));
      }
      if (c.data->type && *c.data->type != *t) {
        Fail(w, fmt::format("topic {}: a connection of type {}, but an earlier one is {}", topic,
                            type, RosbagTypeName(*c.data->type)));
      }
      c.data->type = t;
    }
    connections_.emplace(id, std::move(c));
  }

  void OnMessage(const Fields& fields, const std::string& data, const Where& w) {
    const uint32_t id = FieldU32(fields, "conn", w);
    const std::string& time = Field(fields, "time", 8, w);
    const auto it = connections_.find(id);
    if (it == connections_.end()) {
      Fail(w, fmt::format("a message of connection {}, which no connection record before it "
                          "declares",
                          id));
    }
    TopicData* t = it->second.data;
    if (t == nullptr) return;
    const int64_t index = static_cast<int64_t>(t->times_ns.size()) + 1;
    if (++messages_ > kRosbagMaxMessages) {
      Fail(w, fmt::format("more than {} messages on the selected topics, the limit "
                          "(io::kRosbagMaxMessages)",
                          kRosbagMaxMessages));
    }
    Decoded d;
    const std::string problem = Decode(*t->type, data, &d);
    const auto fail = [&](const std::string& what) {
      Fail(w, fmt::format("message {} of topic {} ({}): {}", index, t->topic,
                          RosbagTypeName(*t->type), what));
    };
    if (!problem.empty()) fail("expected " + problem);
    if (*t->type == RosbagType::kJointState) {
      if (t->channels.empty()) {
        if (d.names.empty()) fail("expected joint names, found none");
        std::set<std::string_view> seen;  // a set: a message may name a million joints
        for (const std::string& name : d.names) {
          const std::string why = IdProblem(name);
          if (!why.empty() || name == "time") {
            fail(fmt::format("joint name: {}", why.empty() ? "found \"time\", reserved" : why));
          }
          if (!seen.insert(name).second) {
            fail(fmt::format("joint name {} repeated", QuoteFound(name)));
          }
          t->channels.push_back({name, ""});
        }
        t->joint_names = d.names;
      } else if (d.names != t->joint_names) {
        fail(
            fmt::format("expected the joint names of the topic's first message ({} names), found "
                        "other names ({} names)",
                        t->joint_names.size(), d.names.size()));
      }
    } else if (t->channels.empty()) {
      t->channels = FixedChannels(*t->type);
    }
    values_ += static_cast<int64_t>(d.values.size());
    if (values_ > kRosbagMaxValues) {
      Fail(w, fmt::format("more than {} values on the selected topics, the limit "
                          "(io::kRosbagMaxValues)",
                          kRosbagMaxValues));
    }
    uint32_t sec = d.sec;
    uint32_t nsec = d.nsec;
    if (options_.time == RosbagTime::kReceive) {
      sec = LoadU32(time.data());
      nsec = LoadU32(time.data() + 4);
      if (nsec >= 1000000000u) fail(fmt::format("receive time nanoseconds {} >= 1e9", nsec));
    } else if (sec == 0 && nsec == 0) {
      fail("expected a header.stamp, found 0 (an unset stamp: use --time receive)");
    }
    const int64_t ns = int64_t{sec} * 1000000000 + nsec;
    if (!t->times_ns.empty() && ns <= t->times_ns.back()) {
      fail(
          fmt::format("expected a time after the previous message's {}, found {} (times of a "
                      "topic must increase)",
                      Stamp(t->times_ns.back()), Stamp(ns)));
    }
    t->times_ns.push_back(ns);
    t->values.insert(t->values.end(), d.values.begin(), d.values.end());
  }

  static std::string Stamp(int64_t ns) {
    return fmt::format("{}.{:09}", ns / 1000000000, ns % 1000000000);
  }

  std::string path_;
  RosbagImportOptions options_;
  std::vector<std::unique_ptr<TopicData>> topics_;
  std::map<uint32_t, Connection> connections_;
  std::map<std::string, std::string> topic_types_;
  std::vector<std::string> topic_order_;
  int64_t messages_ = 0;
  int64_t values_ = 0;
};

Dataset BagReader::Build() const {
  std::string found;
  for (const std::string& topic : topic_order_) {
    found += fmt::format("{}{} ({})", found.empty() ? "" : ", ", topic, topic_types_.at(topic));
  }
  if (found.empty()) found = "none";
  if (topics_.empty()) {
    Fail(
        fmt::format("expected a topic of type sensor_msgs/JointState, geometry_msgs/PoseStamped "
                    "or geometry_msgs/WrenchStamped, found topics: {}",
                    found));
  }
  int64_t origin = -1;
  for (const auto& t : topics_) {
    if (!t->type) Fail(fmt::format("topic {}: not in the bag, found topics: {}", t->topic, found));
    if (t->times_ns.empty()) Fail(fmt::format("topic {}: no messages", t->topic));
    if (origin < 0 || t->times_ns.front() < origin) origin = t->times_ns.front();
  }
  Demonstration demo;
  const std::filesystem::path p(path_);
  demo.id = Sanitize(p.stem().string());
  if (!IdProblem(demo.id).empty()) demo.id = "bag_" + demo.id;
  demo.metadata["source"] = p.filename().string();
  demo.metadata["time_source"] = options_.time == RosbagTime::kHeader ? "header" : "receive";
  demo.metadata["time_origin"] = Stamp(origin);
  std::vector<StreamDefinition> defs;
  for (const auto& t : topics_) {
    for (const StreamDefinition& d : defs) {
      if (d.name == t->stream) {
        Fail(
            fmt::format("topics {} and another both give stream {}, expected distinct streams "
                        "(name them with TOPIC=STREAM)",
                        t->topic, t->stream));
      }
    }
    const std::string why = IdProblem(t->stream);
    if (!why.empty()) Fail(fmt::format("topic {}: stream name: {}", t->topic, why));
    const auto rows = static_cast<Eigen::Index>(t->times_ns.size());
    const auto cols = static_cast<Eigen::Index>(t->channels.size());
    FrameMatrix frames = Eigen::Map<const FrameMatrix>(t->values.data(), rows, cols);
    std::vector<double> times;
    times.reserve(t->times_ns.size());
    for (int64_t ns : t->times_ns) {
      // Nanoseconds apart, far from the origin, two times may round to one double.
      const double time = static_cast<double>(ns - origin) * 1e-9;
      if (!times.empty() && time <= times.back()) {
        Fail(
            fmt::format("topic {}: messages {} and {} are {} ns apart at {} s from the time "
                        "origin, closer than a time in seconds can tell apart there",
                        t->topic, times.size(), times.size() + 1,
                        ns - t->times_ns[times.size() - 1], times.back()));
      }
      times.push_back(time);
    }
    demo.streams.emplace_back(t->stream,
                              TimeSeries::WithTimestamps(std::move(frames), t->channels, times));
    demo.metadata["topic_" + t->stream] = t->topic;
    demo.metadata["type_" + t->stream] = std::string(RosbagTypeName(*t->type));
    defs.push_back({t->stream, t->channels, std::nullopt});
  }
  std::vector<Demonstration> demos;
  demos.push_back(std::move(demo));
  return Dataset("rosbag", std::move(defs), {}, std::move(demos));
}

}  // namespace

std::string_view RosbagTypeName(RosbagType type) {
  for (const TypeInfo& t : kTypes) {
    if (t.type == type) return t.name;
  }
  return "";
}

std::string_view RosbagTypeMd5(RosbagType type) {
  for (const TypeInfo& t : kTypes) {
    if (t.type == type) return t.md5;
  }
  return "";
}

std::vector<RosbagTopic> ParseRosbagTopics(std::string_view spec) {
  std::vector<RosbagTopic> out;
  size_t pos = 0;
  while (pos <= spec.size()) {
    const size_t comma = std::min(spec.find(',', pos), spec.size());
    const std::string_view entry = spec.substr(pos, comma - pos);
    pos = comma + 1;
    const size_t eq = entry.find('=');
    RosbagTopic t{std::string(entry.substr(0, eq)),
                  eq == std::string_view::npos ? "" : std::string(entry.substr(eq + 1))};
    if (t.topic.empty() || t.topic[0] != '/') {
      throw InvalidArgument(
          fmt::format("--topics: expected TOPIC[=STREAM] with a topic starting with '/', found {}",
                      QuoteFound(entry)));
    }
    if (eq != std::string_view::npos) {
      const std::string why = IdProblem(t.stream);
      if (!why.empty())
        throw InvalidArgument(fmt::format("--topics: stream of {}: {}", t.topic, why));
    }
    for (const RosbagTopic& o : out) {
      if (o.topic == t.topic) {
        throw InvalidArgument(fmt::format("--topics: topic {} named twice", t.topic));
      }
    }
    out.push_back(std::move(t));
  }
  return out;
}

Dataset ImportRosbag(const std::string& path, const RosbagImportOptions& options) {
  BagReader reader(path, options);
  reader.Read();
  return reader.Build();
}

}  // namespace apprentice::io
