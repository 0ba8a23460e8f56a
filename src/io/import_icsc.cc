// SPDX-License-Identifier: Apache-2.0
// The ICSC-HMM kinesthetic-demonstration importer (docs/formats.md section
// 12.4): MAT v5 files read with libmatio. libmatio trusts a file's
// dimensions and byte counts (it allocates what they claim, and reads a cell's
// data already while listing the variables), so before it opens the file the
// file's own headers are walked here: format and version, then every
// variable and every array nested in it (cells, struct fields), each variable
// inflated into at most kMaxVariableBytes; dimensions, data sizes and class are
// checked, so memory stays bounded by kIcscMaxElements whatever the file claims.
#include <matio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <utility>

#include <fmt/format.h>
#include <zlib.h>

#include "apprentice/core/error.h"
#include "apprentice/io/importers.h"
#include "import_text.h"

namespace apprentice::io {
namespace {

// MAT-file format (MathWorks, "MAT-File Format", 2019), section 1: the data
// element types that hold a variable.
constexpr uint32_t kMiInt8 = 1;
constexpr uint32_t kMiInt32 = 5;
constexpr uint32_t kMiUint32 = 6;
constexpr uint32_t kMiMatrix = 14;
constexpr uint32_t kMiCompressed = 15;
constexpr size_t kHeaderBytes = 128;

[[noreturn]] void Fail(const std::string& file, std::string message) {
  ThrowInputError(Location{.file = file}, std::move(message));
}

// ---------------------------------------------------------------------------
// libmatio's log: into the calling thread's sink, never to stderr.

thread_local std::string* log_sink = nullptr;

void LogToSink(int level, char* message) {
  if (log_sink == nullptr || message == nullptr || level > MATIO_LOG_LEVEL_WARNING) return;
  if (!log_sink->empty()) log_sink->append("; ");
  log_sink->append(message);
}

class MatioLog {
 public:
  MatioLog() {
    static std::once_flag once;
    std::call_once(once, [] { Mat_LogInitFunc("apprentice", &LogToSink); });
    previous_ = log_sink;
    log_sink = &messages_;
  }
  ~MatioLog() { log_sink = previous_; }
  MatioLog(const MatioLog&) = delete;
  MatioLog& operator=(const MatioLog&) = delete;
  std::string Why() const { return messages_.empty() ? "" : ": " + messages_; }

 private:
  std::string messages_;
  std::string* previous_ = nullptr;
};

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

// ---------------------------------------------------------------------------
// The file's own headers.

struct Bytes {
  const unsigned char* data;
  size_t size;
  bool swap;
  uint32_t U32(size_t at) const {
    uint32_t v = 0;
    std::memcpy(&v, data + at, 4);
    return swap ? __builtin_bswap32(v) : v;
  }
};

// One data element's tag (long or small format, section 1.3) at `at`.
struct Tag {
  uint32_t type = 0;
  uint32_t nbytes = 0;
  size_t payload = 0;  // Offset of the data.
  size_t next = 0;     // Offset of the next element (8-byte aligned).
};

std::optional<Tag> ReadTag(const Bytes& b, size_t at) {
  if (at + 8 > b.size) return std::nullopt;
  const uint32_t first = b.U32(at);
  if ((first >> 16) != 0) {  // small element: bytes in the upper half, data in the tag
    return Tag{first & 0xFFFF, first >> 16, at + 4, at + 8};
  }
  const uint32_t n = b.U32(at + 4);
  const size_t padded = (static_cast<size_t>(n) + 7) / 8 * 8;
  return Tag{first, n, at + 8, at + 8 + padded};
}

// The most bytes one variable may take, inflated or not: kIcscMaxElements
// doubles and their headers.
constexpr uint64_t kMaxVariableBytes = 8 * static_cast<uint64_t>(kIcscMaxElements) + (1u << 20);

// Walks the matrix element at `at` (inside [at, end)) and every array nested
// in it (cells, struct fields), adding their element counts to `total`: the
// dimensions libmatio would allocate for, checked before it sees them.
// `what` names the array as the messages do (`proc_data{2}.X`). Returns the
// offset past the element.
size_t CheckMatrix(const Bytes& b, size_t at, size_t end, const std::string& what, int64_t& total,
                   int depth, const std::string& file) {
  const auto bad = [&](const char* part) {
    Fail(file, fmt::format("variable {}: expected {}, found a malformed header", what, part));
  };
  if (depth > 8) Fail(file, fmt::format("variable {}: expected at most 8 levels of nesting", what));
  auto tag = ReadTag(b, at);
  if (!tag || tag->payload > end || tag->nbytes > end - tag->payload) {
    Fail(file,
         fmt::format("variable {}: expected a matrix element, found the end of the data", what));
  }
  if (tag->type != kMiMatrix) {
    Fail(file, fmt::format("variable {}: expected a MAT v5 matrix element (type 14), found type {}",
                           what, tag->type));
  }
  const size_t vend = tag->payload + tag->nbytes;
  const size_t next = std::min(tag->next, end);
  if (tag->nbytes == 0) return next;  // an empty array
  auto flags = ReadTag(b, tag->payload);
  if (!flags || flags->type != kMiUint32 || flags->nbytes != 8 || flags->payload + 8 > vend) {
    bad("the array flags");
  }
  const uint32_t cls = b.U32(flags->payload) & 0xFF;
  auto dims = ReadTag(b, flags->next);
  if (!dims || dims->type != kMiInt32 || dims->nbytes < 8 || dims->nbytes % 4 != 0 ||
      dims->nbytes > 4 * 32 || dims->payload + dims->nbytes > vend) {
    bad("the dimensions");
  }
  auto name = ReadTag(b, dims->next);
  if (!name || name->type != kMiInt8 || name->payload + name->nbytes > vend) bad("the name");
  const std::string label =
      depth > 0 || name->nbytes == 0 || name->nbytes > 63
          ? what
          : QuoteFound(std::string_view(reinterpret_cast<const char*>(b.data + name->payload),
                                        name->nbytes));
  int64_t count = 1;
  std::string shown;
  for (uint32_t k = 0; k < dims->nbytes / 4; ++k) {
    const auto d = static_cast<int32_t>(b.U32(dims->payload + 4 * k));
    shown += (k ? "x" : "") + std::to_string(d);
    if (d < 0) count = -1;
    if (count >= 0) count = std::min<int64_t>(count * d, kIcscMaxElements + 1);
  }
  if (count < 0) {
    Fail(file,
         fmt::format("variable {}: expected non-negative dimensions, found {}", label, shown));
  }
  if (count > kIcscMaxElements) {
    Fail(file, fmt::format("variable {}: expected at most {} elements, found dimensions {} "
                           "(the import's limit, docs/formats.md section 12.4)",
                           label, kIcscMaxElements, shown));
  }
  // A cell or struct array's elements are headers libmatio allocates one by one.
  if ((cls == 1 || cls == 2) && count > kIcscMaxDemonstrations) {
    Fail(file, fmt::format("variable {}: expected at most {} cells, found dimensions {} "
                           "(the import's limit, docs/formats.md section 12.4)",
                           label, kIcscMaxDemonstrations, shown));
  }
  total += count;
  if (total > kIcscMaxElements) {
    Fail(file, fmt::format("expected at most {} numbers in the file, found more at variable {} "
                           "(dimensions {}; the import's limit, docs/formats.md section 12.4)",
                           kIcscMaxElements, label, shown));
  }
  // The classes libmatio reads that these files use: cell, struct, char, numeric.
  if (cls == 0 || cls == 3 || cls == 5 || cls > 15) {
    Fail(file, fmt::format("variable {}: expected a cell, struct, char or numeric array, found "
                           "MAT class {}",
                           label, cls));
  }
  const std::string base = depth == 0 && label != what ? label.substr(1, label.size() - 2) : what;
  size_t pos = name->next;
  if (cls == 1) {  // cell: `count` matrix elements
    for (int64_t i = 0; i < count; ++i) {
      pos = CheckMatrix(b, pos, vend, fmt::format("{}{{{}}}", base, i + 1), total, depth + 1, file);
    }
  } else if (cls == 2) {  // struct: field-name length, the names, then count x fields matrices
    auto length = ReadTag(b, pos);
    if (!length || length->type != kMiInt32 || length->nbytes != 4 || length->payload + 4 > vend) {
      bad("the struct's field-name length");
    }
    const uint32_t width = b.U32(length->payload);
    auto names = ReadTag(b, length->next);
    if (width == 0 || width > 64 || !names || names->type != kMiInt8 ||
        names->payload + names->nbytes > vend || names->nbytes % width != 0) {
      bad("the struct's field names");
    }
    const int64_t fields = names->nbytes / width;
    total += count * fields;
    if (total > kIcscMaxElements) {
      Fail(file, fmt::format("expected at most {} numbers in the file, found more at variable {}",
                             kIcscMaxElements, label));
    }
    pos = names->next;
    for (int64_t i = 0; i < count * fields; ++i) {
      const char* f = reinterpret_cast<const char*>(b.data + names->payload + (i % fields) * width);
      const std::string field(f, strnlen(f, width));
      pos = CheckMatrix(b, pos, vend, fmt::format("{}.{}", base, field), total, depth + 1, file);
    }
  } else if (cls == 4 || (cls >= 6 && cls <= 15)) {  // char, numeric: the data hold every element
    auto data = ReadTag(b, pos);
    const uint32_t type = data ? data->type : 0;
    // Bytes per element of the data types 1-18 (section 1.3, table 1-1; 0 = none);
    // text (miUTF8, 16) may take up to 4 bytes per character.
    static constexpr std::array<uint32_t, 19> kSize = {0, 1, 1, 2, 2, 4, 4, 4, 0, 8,
                                                       0, 0, 8, 8, 0, 0, 1, 2, 4};
    const uint32_t size = type < kSize.size() ? kSize[type] : 0;
    const bool utf8 = cls == 4 && type == 16;
    const bool fits = data && data->payload + data->nbytes <= vend &&
                      (utf8 ? data->nbytes <= 4 * static_cast<uint64_t>(count)
                            : data->nbytes == static_cast<uint64_t>(count) * size);
    if (size == 0 || !fits) {
      Fail(file, fmt::format("variable {}: expected {} values ({}), found {}", label, count, shown,
                             data && size != 0
                                 ? fmt::format("{} bytes of {}-byte values", data->nbytes, size)
                                 : fmt::format("data of type {}", type)));
    }
  }
  return next;
}

// A compressed element (the zlib stream at `in`), inflated to at most
// kMaxVariableBytes.
std::string Inflate(const unsigned char* in, size_t size, const std::string& file, int index) {
  std::string out;
  z_stream z{};
  if (inflateInit(&z) != Z_OK) Fail(file, "zlib cannot start");
  z.next_in = const_cast<unsigned char*>(in);
  z.avail_in = static_cast<uInt>(size);
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (out.size() >= kMaxVariableBytes) {
      inflateEnd(&z);
      Fail(file, fmt::format("variable {}: expected at most {} bytes once inflated, found more "
                             "(the import's limit, docs/formats.md section 12.4)",
                             index, kMaxVariableBytes));
    }
    const size_t done = out.size();
    out.resize(std::min<uint64_t>(kMaxVariableBytes, std::max<size_t>(4096, 2 * done)));
    z.next_out = reinterpret_cast<unsigned char*>(out.data() + done);
    z.avail_out = static_cast<uInt>(out.size() - done);
    rc = inflate(&z, Z_NO_FLUSH);
    out.resize(z.total_out);
    if (rc == Z_BUF_ERROR && z.avail_in == 0) break;  // the stream ends early: libmatio says so
    if (rc == Z_BUF_ERROR) rc = Z_OK;
  }
  const std::string why = z.msg != nullptr ? z.msg : zError(rc);
  inflateEnd(&z);
  if (rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
    Fail(file, fmt::format("variable {}: expected zlib-compressed data, found data that does not "
                           "inflate ({})",
                           index, why));
  }
  return out;
}

// Checks the 128-byte header (MAT v5, not v4 or v7.3) and the dimensions of
// every variable and every array nested in one (CheckMatrix).
void CheckFile(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail(file, "cannot open the file");
  std::array<unsigned char, kHeaderBytes> header{};
  in.read(reinterpret_cast<char*>(header.data()), kHeaderBytes);
  const std::string_view text(reinterpret_cast<const char*>(header.data()), 116);
  const bool im = header[126] == 'I' && header[127] == 'M';
  const bool mi = header[126] == 'M' && header[127] == 'I';
  if (in.gcount() != static_cast<std::streamsize>(kHeaderBytes) || !text.starts_with("MATLAB") ||
      (!im && !mi)) {
    Fail(file,
         "expected a MAT v5 file (a 128-byte header starting \"MATLAB\", ending \"IM\"), "
         "found another file");
  }
  const Bytes hb{header.data(), header.size(), mi};
  const uint32_t version = (hb.U32(124) & 0xFFFF);
  const uint32_t v = mi ? ((version >> 8) | ((version & 0xFF) << 8)) : version;
  if (v == 0x0200 || text.starts_with("MATLAB 7.3")) {
    Fail(file,
         "expected a MAT v5 file, found MAT v7.3 (HDF5), which this import does not read: "
         "save it with save(..., '-v7')");
  }
  if (v != 0x0100) Fail(file, fmt::format("expected MAT version 0x0100, found 0x{:04x}", v));
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(file, ec);
  if (ec) Fail(file, "cannot read the file size");
  size_t at = kHeaderBytes;
  int index = 0;
  int64_t total = 0;
  std::string element;
  while (at < file_size) {
    ++index;
    std::array<unsigned char, 8> raw{};
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(raw.data()), 8);
    if (in.gcount() != 8) Fail(file, fmt::format("variable {}: the file ends in its tag", index));
    const Bytes tb{raw.data(), raw.size(), mi};
    const uint32_t type = tb.U32(0);
    const uint64_t nbytes = tb.U32(4);
    if (at + 8 + nbytes > file_size) {
      Fail(file, fmt::format("variable {}: expected {} bytes at offset {}, the file ends after {}",
                             index, nbytes, at + 8, file_size - at - 8));
    }
    if (nbytes > kMaxVariableBytes) {
      Fail(file, fmt::format("variable {}: expected at most {} bytes, found {} (the import's "
                             "limit, docs/formats.md section 12.4)",
                             index, kMaxVariableBytes, nbytes));
    }
    std::string stored(nbytes, '\0');
    in.read(stored.data(), static_cast<std::streamsize>(nbytes));
    if (type == kMiCompressed) {
      element = Inflate(reinterpret_cast<const unsigned char*>(stored.data()), stored.size(), file,
                        index);
    } else {
      element.assign(reinterpret_cast<const char*>(raw.data()), 8);
      element += stored;
    }
    CheckMatrix(Bytes{reinterpret_cast<const unsigned char*>(element.data()), element.size(), mi},
                0, element.size(), fmt::format("{} of the file", index), total, 0, file);
    at += 8 + (type == kMiCompressed ? nbytes : (nbytes + 7) / 8 * 8);
  }
}

// ---------------------------------------------------------------------------
// libmatio's arrays.

int64_t Count(const matvar_t* v) {
  int64_t n = 1;
  for (int k = 0; k < v->rank; ++k) {
    n = std::min<int64_t>(n * static_cast<int64_t>(v->dims[k]), kIcscMaxElements + 1);
  }
  return v->rank > 0 ? n : 0;
}

std::string Dims(const matvar_t* v) {
  std::string s;
  for (int k = 0; k < v->rank; ++k) s += (k ? "x" : "") + std::to_string(v->dims[k]);
  return s.empty() ? "none" : s;
}

// ---------------------------------------------------------------------------
// Values.

const char* ClassName(matio_classes c) {
  static constexpr std::array<const char*, 18> names = {
      "empty", "cell",  "struct", "object", "char",   "sparse", "double", "single",   "int8",
      "uint8", "int16", "uint16", "int32",  "uint32", "int64",  "uint64", "function", "opaque"};
  const auto i = static_cast<size_t>(c);
  return i < names.size() ? names[i] : "unknown";
}

bool IsNumeric(matio_classes c) { return c >= MAT_C_DOUBLE && c <= MAT_C_UINT64; }

template <typename T>
void CopyAs(const void* data, int64_t n, std::vector<double>& out) {
  const T* p = static_cast<const T*>(data);
  for (int64_t i = 0; i < n; ++i) out[static_cast<size_t>(i)] = static_cast<double>(p[i]);
}

// A real numeric matrix (column-major, as MATLAB stores it).
struct Matrix {
  int64_t rows = 0, cols = 0;
  std::vector<double> values;
  double operator()(int64_t r, int64_t c) const {
    return values[static_cast<size_t>(c * rows + r)];
  }
};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  [[noreturn]] void Wrong(const std::string& what, const std::string& expected,
                          const matvar_t* v) const {
    Fail(file_,
         fmt::format("variable {}: expected {}, found {}", what, expected,
                     v == nullptr ? std::string("nothing")
                                  : fmt::format("{} {}", Dims(v), ClassName(v->class_type))));
  }

  // The cells of a 1xN or Nx1 cell array.
  std::vector<const matvar_t*> Cells(const matvar_t* v, const std::string& what) const {
    if (v == nullptr || v->class_type != MAT_C_CELL || v->rank != 2 ||
        (v->dims[0] != 1 && v->dims[1] != 1) || Count(v) < 1 || v->data == nullptr) {
      Wrong(what, "a 1xN cell array", v);
    }
    if (Count(v) > kIcscMaxDemonstrations) {
      Fail(file_, fmt::format("variable {}: expected at most {} demonstrations, found {}", what,
                              kIcscMaxDemonstrations, Count(v)));
    }
    auto* cells = static_cast<matvar_t* const*>(v->data);
    return std::vector<const matvar_t*>(cells, cells + Count(v));
  }

  // A real numeric 2-D matrix with `rows` rows (or any when -1), finite.
  Matrix Numbers(const matvar_t* v, const std::string& what, int64_t rows, int64_t cols,
                 const std::string& expected) const {
    if (v == nullptr || !IsNumeric(v->class_type) || v->isComplex || v->rank != 2 ||
        (rows >= 0 && static_cast<int64_t>(v->dims[0]) != rows) ||
        (cols >= 0 && static_cast<int64_t>(v->dims[1]) != cols) || Count(v) < 1 ||
        v->data == nullptr) {
      Wrong(what, expected, v);
    }
    Matrix m{static_cast<int64_t>(v->dims[0]), static_cast<int64_t>(v->dims[1]), {}};
    const int64_t n = m.rows * m.cols;
    m.values.resize(static_cast<size_t>(n));
    switch (v->class_type) {
      case MAT_C_DOUBLE:
        CopyAs<double>(v->data, n, m.values);
        break;
      case MAT_C_SINGLE:
        CopyAs<float>(v->data, n, m.values);
        break;
      case MAT_C_INT8:
        CopyAs<int8_t>(v->data, n, m.values);
        break;
      case MAT_C_UINT8:
        CopyAs<uint8_t>(v->data, n, m.values);
        break;
      case MAT_C_INT16:
        CopyAs<int16_t>(v->data, n, m.values);
        break;
      case MAT_C_UINT16:
        CopyAs<uint16_t>(v->data, n, m.values);
        break;
      case MAT_C_INT32:
        CopyAs<int32_t>(v->data, n, m.values);
        break;
      case MAT_C_UINT32:
        CopyAs<uint32_t>(v->data, n, m.values);
        break;
      case MAT_C_INT64:
        CopyAs<int64_t>(v->data, n, m.values);
        break;
      default:
        CopyAs<uint64_t>(v->data, n, m.values);
        break;
    }
    for (int64_t c = 0; c < m.cols; ++c) {
      for (int64_t r = 0; r < m.rows; ++r) {
        if (!std::isfinite(m(r, c))) {
          Fail(file_, fmt::format("variable {}: expected finite numbers, found {} at row {}, "
                                  "column {}",
                                  what, m(r, c), r + 1, c + 1));
        }
      }
    }
    return m;
  }

  const matvar_t* Field(const matvar_t* s, const char* name, const std::string& what) const {
    const matvar_t* f = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(s), name, 0);
    if (f == nullptr)
      Fail(file_, fmt::format("variable {}: expected a field {}, found none", what, name));
    return f;
  }

 private:
  std::string file_;
};

// ---------------------------------------------------------------------------
// Channels.

std::vector<Channel> Xyz(const std::string& prefix, const std::string& unit) {
  return {{prefix + "_x", unit}, {prefix + "_y", unit}, {prefix + "_z", unit}};
}

void Append(std::vector<Channel>& to, std::vector<Channel> more) {
  to.insert(to.end(), more.begin(), more.end());
}

// ORIG_README: x = {pos_x, pos_y, pos_z, q_i, q_j, q_k, q_w[, f, tau]}.
std::vector<Channel> PoseChannels(const std::string& prefix, bool wrench) {
  std::vector<Channel> c = Xyz(prefix + "pos", "m");
  Append(c, {{prefix + "quat_x", "1"},
             {prefix + "quat_y", "1"},
             {prefix + "quat_z", "1"},
             {prefix + "quat_w", "1"}});
  if (wrench) {
    Append(c, Xyz(prefix + "force", "N"));
    Append(c, Xyz(prefix + "torque", "N m"));
  }
  return c;
}

std::string KindName(IcscKind k) {
  switch (k) {
    case IcscKind::kWiping:
      return "wiping";
    case IcscKind::kGrating:
      return "grating";
    case IcscKind::kPeeling:
      return "peeling";
    default:
      return "auto";
  }
}

struct Demo {
  FrameMatrix frames;
  double rate_hz = 0.0;
  std::string name;
};

std::string CharText(const matvar_t* v) {
  if (v == nullptr || v->class_type != MAT_C_CHAR || v->data == nullptr) return {};
  // The ASCII of the name (file names of the recordings); libmatio keeps UTF-8
  // text as bytes, fewer than the characters, so `nbytes` bounds the reading.
  std::string s;
  const size_t width = v->data_size == 2 ? 2 : 1;
  const auto n = static_cast<int64_t>(std::min<size_t>(v->nbytes / width, 200));
  for (int64_t i = 0; i < n; ++i) {
    const uint32_t c = v->data_size == 2 ? static_cast<const uint16_t*>(v->data)[i]
                                         : static_cast<const uint8_t*>(v->data)[i];
    if (c >= 0x20 && c < 0x7F) s += static_cast<char>(c);
  }
  return s;
}

}  // namespace

IcscKind ParseIcscKind(std::string_view kind) {
  const std::string k = import::Lower(kind);
  if (k == "auto") return IcscKind::kAuto;
  if (k == "wiping") return IcscKind::kWiping;
  if (k == "grating") return IcscKind::kGrating;
  if (k == "peeling") return IcscKind::kPeeling;
  throw InvalidArgument(fmt::format(
      "expected the kind as one of auto, wiping, grating, peeling, found {}", QuoteFound(kind)));
}

const std::vector<std::string>& IcscSeed004Channels() {
  static const std::vector<std::string> names = {"pos_x",     "pos_y",     "pos_z",    "ang_vel_x",
                                                 "ang_vel_y", "ang_vel_z", "force_x",  "force_y",
                                                 "force_z",   "torque_x",  "torque_y", "torque_z"};
  return names;
}

Dataset ImportIcsc(const std::string& path, const IcscImportOptions& options) {
  if (!(options.rate_hz > 0.0) || !std::isfinite(options.rate_hz)) {
    throw InvalidArgument(fmt::format("expected a positive rate, found {}", options.rate_hz));
  }
  CheckFile(path);
  const Reader rd(path);
  MatioLog log;
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) Fail(path, "libmatio cannot open the file" + log.Why());
  if (Mat_GetVersion(mat.get()) != MAT_FT_MAT5) Fail(path, "expected a MAT v5 file");
  // The variables' names (CheckFile has checked every header already).
  std::vector<std::string> names;
  while (VarPtr info{Mat_VarReadNextInfo(mat.get())}) {
    if (info->name != nullptr) names.emplace_back(info->name);
  }
  if (!log.Why().empty()) Fail(path, "libmatio cannot read the variables" + log.Why());
  const auto has = [&](const char* n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  IcscKind kind = options.kind;
  if (kind == IcscKind::kAuto) {
    if (has("proc_data")) {
      kind = IcscKind::kWiping;
    } else if (has("Data_noObj")) {
      kind = IcscKind::kPeeling;
    } else if (has("Data")) {
      kind = IcscKind::kGrating;
    } else {
      Fail(path, fmt::format("expected a variable proc_data (wiping), Data (grating) or "
                             "Data_noObj (peeling), found {}",
                             names.empty() ? "no variable" : import::Join(names, ", ")));
    }
  }
  if (options.seed004_channels && kind != IcscKind::kWiping) {
    throw InvalidArgument(fmt::format("the seed004 channel set needs wiping data, found {} in {}",
                                      KindName(kind), path));
  }
  const char* data_name = kind == IcscKind::kWiping    ? "proc_data"
                          : kind == IcscKind::kPeeling ? "Data_noObj"
                                                       : "Data";
  const char* label_name = kind == IcscKind::kPeeling ? "True_states_noObj" : "True_states";
  const auto read = [&](const char* name) {
    VarPtr v{Mat_VarRead(mat.get(), name)};
    if (!v) Fail(path, fmt::format("libmatio cannot read variable {}{}", name, log.Why()));
    return v;
  };
  if (!has(data_name)) {
    Fail(path, fmt::format("expected a variable {} ({} data), found {}", data_name, KindName(kind),
                           names.empty() ? "no variable" : import::Join(names, ", ")));
  }
  const VarPtr data = read(data_name);
  const std::vector<const matvar_t*> cells = rd.Cells(data.get(), data_name);

  std::vector<Channel> channels;
  std::vector<Demo> demos;
  if (kind == IcscKind::kWiping) {
    channels = Xyz("pos", "m");
    if (options.seed004_channels) {
      Append(channels, Xyz("ang_vel", "rad/s"));
      Append(channels, Xyz("force", "N"));
      Append(channels, Xyz("torque", "N m"));
    } else {
      channels = PoseChannels("", true);
      Append(channels, Xyz("lin_vel", "m/s"));
      Append(channels, Xyz("ang_vel", "rad/s"));
      for (int j = 1; j <= 7; ++j) channels.push_back({fmt::format("joint_{}", j), "rad"});
    }
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string what = fmt::format("{}{{{}}}", data_name, i + 1);
      const matvar_t* s = cells[i];
      if (s == nullptr || s->class_type != MAT_C_STRUCT || Count(s) != 1) {
        rd.Wrong(what, "a 1x1 struct {name, dt, X, X_dot, H, J}", s);
      }
      const Matrix x = rd.Numbers(rd.Field(s, "X", what), what + ".X", 13, -1, "13xT numbers");
      const int64_t t = x.cols;
      const Matrix xd = rd.Numbers(rd.Field(s, "X_dot", what), what + ".X_dot", 6, t,
                                   fmt::format("6x{} numbers (as X)", t));
      const Matrix dt =
          rd.Numbers(rd.Field(s, "dt", what), what + ".dt", 1, 1, "a 1x1 number (seconds)");
      if (!(dt(0, 0) > 0.0)) {
        Fail(path, fmt::format("variable {}.dt: expected a positive time step, found {}", what,
                               dt(0, 0)));
      }
      Matrix j;
      if (!options.seed004_channels) {
        j = rd.Numbers(rd.Field(s, "J", what), what + ".J", 7, t,
                       fmt::format("7x{} numbers (as X)", t));
      }
      Demo d{FrameMatrix(t, static_cast<Eigen::Index>(channels.size())), 1.0 / dt(0, 0),
             CharText(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(s), "name", 0))};
      for (int64_t f = 0; f < t; ++f) {
        // Seed 004 section III: position (X 1-3), angular velocity (X_dot 4-6),
        // force and torque (X 8-13); 1-based rows as the readme writes them.
        std::vector<double> row;
        if (options.seed004_channels) {
          for (int r : {0, 1, 2}) row.push_back(x(r, f));
          for (int r : {3, 4, 5}) row.push_back(xd(r, f));
          for (int r = 7; r < 13; ++r) row.push_back(x(r, f));
        } else {
          for (int r = 0; r < 13; ++r) row.push_back(x(r, f));
          for (int r = 0; r < 6; ++r) row.push_back(xd(r, f));
          for (int r = 0; r < 7; ++r) row.push_back(j(r, f));
        }
        for (size_t c = 0; c < row.size(); ++c) d.frames(f, static_cast<Eigen::Index>(c)) = row[c];
      }
      demos.push_back(std::move(d));
    }
  } else {
    const bool peeling = kind == IcscKind::kPeeling;
    channels = peeling ? PoseChannels("active_", true) : PoseChannels("", false);
    if (peeling) Append(channels, PoseChannels("passive_", true));
    const auto dim = static_cast<int64_t>(channels.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string what = fmt::format("{}{{{}}}", data_name, i + 1);
      // Grating stores frames as rows (T x 7), peeling as columns (26 x T).
      const Matrix m = peeling ? rd.Numbers(cells[i], what, dim, -1, "26xT numbers")
                               : rd.Numbers(cells[i], what, -1, dim, "Tx7 numbers");
      const int64_t t = peeling ? m.cols : m.rows;
      Demo d{FrameMatrix(t, dim), options.rate_hz, {}};
      for (int64_t f = 0; f < t; ++f) {
        for (int64_t c = 0; c < dim; ++c) d.frames(f, c) = peeling ? m(c, f) : m(f, c);
      }
      demos.push_back(std::move(d));
    }
  }

  // Labels: one integer phase id per frame, 1..K.
  std::map<std::string, LabelVocabulary> vocabularies;
  std::vector<std::vector<int32_t>> tracks;
  if (has(label_name)) {
    const VarPtr labels = read(label_name);
    const std::vector<const matvar_t*> lc = rd.Cells(labels.get(), label_name);
    if (lc.size() != demos.size()) {
      Fail(path, fmt::format("variable {}: expected {} cells (as {}), found {}", label_name,
                             demos.size(), data_name, lc.size()));
    }
    int32_t k = 0;
    for (size_t i = 0; i < lc.size(); ++i) {
      const std::string what = fmt::format("{}{{{}}}", label_name, i + 1);
      const int64_t t = demos[i].frames.rows();
      const matvar_t* v = lc[i];
      const bool row = v != nullptr && v->rank == 2 && v->dims[0] == 1;
      const Matrix m = rd.Numbers(
          v, what, row ? 1 : t, row ? t : 1,
          fmt::format("{} labels as a vector (the frames of {}{{{}}})", t, data_name, i + 1));
      std::vector<int32_t> track(static_cast<size_t>(t));
      for (int64_t f = 0; f < t; ++f) {
        const double l = m.values[static_cast<size_t>(f)];
        if (l != std::floor(l) || l < 1 || l > 255) {
          Fail(path, fmt::format("variable {}: expected a phase 1-255, found {} at row {}, "
                                 "column {}",
                                 what, l, row ? 1 : f + 1, row ? f + 1 : 1));
        }
        track[static_cast<size_t>(f)] = static_cast<int32_t>(l) - 1;
        k = std::max(k, static_cast<int32_t>(l));
      }
      tracks.push_back(std::move(track));
    }
    std::vector<std::string> phases;
    for (int32_t p = 1; p <= k; ++p) phases.push_back(fmt::format("phase{}", p));
    vocabularies.emplace("phase", LabelVocabulary(std::move(phases)));
  }

  const std::string kind_name = KindName(kind);
  const std::string source = std::filesystem::path(path).filename().string();
  std::vector<Demonstration> out;
  for (size_t i = 0; i < demos.size(); ++i) {
    Demonstration d;
    d.id = fmt::format("{}_{:02}", kind_name, i + 1);
    d.metadata["source"] = source;
    d.metadata["kind"] = kind_name;
    d.metadata["demonstration"] = std::to_string(i + 1);
    if (!demos[i].name.empty()) d.metadata["name"] = demos[i].name;
    d.streams.emplace_back(
        "robot", TimeSeries::WithRate(std::move(demos[i].frames), channels, demos[i].rate_hz));
    if (!tracks.empty()) d.labels.emplace("phase", LabelTrack(std::move(tracks[i])));
    out.push_back(std::move(d));
  }
  StreamDefinition def{
      "robot", std::move(channels),
      kind == IcscKind::kWiping ? std::nullopt : std::optional<double>(options.rate_hz)};
  return Dataset("icsc-" + kind_name, {std::move(def)}, std::move(vocabularies), std::move(out));
}

}  // namespace apprentice::io
