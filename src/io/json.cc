// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/json.h"

#include <cctype>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"

namespace apprentice::io {

std::string JoinPointer(const std::string& pointer, std::string_view token) {
  std::string out = pointer;
  out += '/';
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

void JsonValue::Fail(std::string message) const {
  Location where{.file = *file_};
  where.json_pointer = pointer_.empty() ? "/" : pointer_;
  ThrowInputError(std::move(where), std::move(message));
}

std::string JsonValue::TypeName() const {
  switch (value_->type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return fmt::format("the string {}", QuoteFound(value_->get_ref<const std::string&>()));
    case Json::value_t::boolean:
      return value_->get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return fmt::format("the number {}", value_->dump());
    default:
      return "a value of another type";
  }
}

JsonValue JsonValue::At(std::string_view key) const {
  if (!value_->is_object())
    Fail(fmt::format("expected an object with member \"{}\", found {}", key, TypeName()));
  auto it = value_->find(key);
  if (it == value_->end()) Fail(fmt::format("missing member \"{}\"", key));
  return JsonValue(&*it, file_, JoinPointer(pointer_, key));
}

std::optional<JsonValue> JsonValue::Find(std::string_view key) const {
  if (!value_->is_object()) Fail(fmt::format("expected an object, found {}", TypeName()));
  auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) return std::nullopt;
  return JsonValue(&*it, file_, JoinPointer(pointer_, key));
}

JsonValue JsonValue::At(size_t i) const {
  if (!value_->is_array()) Fail(fmt::format("expected an array, found {}", TypeName()));
  if (i >= value_->size())
    Fail(fmt::format("expected at least {} elements, found {}", i + 1, value_->size()));
  return JsonValue(&(*value_)[i], file_, fmt::format("{}/{}", pointer_, i));
}

size_t JsonValue::ArraySize(std::optional<size_t> expected) const {
  if (!value_->is_array()) Fail(fmt::format("expected an array, found {}", TypeName()));
  if (expected && value_->size() != *expected) {
    Fail(fmt::format("expected an array of {} elements, found {}", *expected, value_->size()));
  }
  return value_->size();
}

std::vector<std::string> JsonValue::Keys() const {
  if (!value_->is_object()) Fail(fmt::format("expected an object, found {}", TypeName()));
  std::vector<std::string> keys;
  for (auto it = value_->begin(); it != value_->end(); ++it) keys.push_back(it.key());
  return keys;
}

void JsonValue::CheckKeys(std::initializer_list<std::string_view> allowed) const {
  for (const auto& key : Keys()) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", a);
      JsonValue(&value_->at(key), file_, JoinPointer(pointer_, key))
          .Fail(fmt::format("unknown member \"{}\", expected one of {}", key, list));
    }
  }
}

std::string JsonValue::String() const {
  if (!value_->is_string()) Fail(fmt::format("expected a string, found {}", TypeName()));
  return value_->get<std::string>();
}

std::string JsonValue::Name() const {
  std::string s = String();
  if (s.empty()) Fail("expected a non-empty string, found \"\"");
  return s;
}

bool JsonValue::Bool() const {
  if (!value_->is_boolean()) Fail(fmt::format("expected true or false, found {}", TypeName()));
  return value_->get<bool>();
}

int64_t JsonValue::Int(int64_t min, int64_t max) const {
  int64_t v = 0;
  if (value_->is_number_integer() && !value_->is_number_unsigned()) {
    v = value_->get<int64_t>();
  } else if (value_->is_number_unsigned()) {
    auto u = value_->get<uint64_t>();
    if (u > static_cast<uint64_t>(INT64_MAX))
      Fail(fmt::format("expected an integer ≤ {}, found {}", max, u));
    v = static_cast<int64_t>(u);
  } else if (value_->is_number_float()) {
    double d = value_->get<double>();
    if (!(std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9e15)) {
      Fail(fmt::format("expected an integer, found {}", TypeName()));
    }
    v = static_cast<int64_t>(d);
  } else {
    Fail(fmt::format("expected an integer, found {}", TypeName()));
  }
  if (v < min || v > max) {
    if (max == INT64_MAX) Fail(fmt::format("expected an integer ≥ {}, found {}", min, v));
    Fail(fmt::format("expected an integer in [{}, {}], found {}", min, max, v));
  }
  return v;
}

double JsonValue::Number() const {
  if (!value_->is_number()) Fail(fmt::format("expected a number, found {}", TypeName()));
  double d = value_->get<double>();
  if (!std::isfinite(d)) Fail(fmt::format("expected a finite number, found {}", value_->dump()));
  return d;
}

double JsonValue::Positive() const {
  double d = Number();
  if (!(d > 0)) Fail(fmt::format("expected a positive number, found {}", value_->dump()));
  return d;
}

Eigen::VectorXd JsonValue::Vector(std::optional<Eigen::Index> n) const {
  size_t size = ArraySize(n ? std::optional<size_t>(static_cast<size_t>(*n)) : std::nullopt);
  Eigen::VectorXd v(static_cast<Eigen::Index>(size));
  for (size_t i = 0; i < size; ++i) v(static_cast<Eigen::Index>(i)) = At(i).Number();
  return v;
}

Eigen::MatrixXd JsonValue::Matrix(Eigen::Index rows, Eigen::Index cols) const {
  ArraySize(static_cast<size_t>(rows));
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    m.row(r) = At(static_cast<size_t>(r)).Vector(cols).transpose();
  return m;
}

Eigen::MatrixXd JsonValue::PositiveMatrix(Eigen::Index rows, Eigen::Index cols) const {
  Eigen::MatrixXd m = Matrix(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      if (!(m(r, c) > 0)) {
        At(static_cast<size_t>(r))
            .At(static_cast<size_t>(c))
            .Fail(fmt::format("expected a positive number, found {}", m(r, c)));
      }
    }
  }
  return m;
}

Eigen::VectorXd JsonValue::ProbabilityVector(Eigen::Index n, double tolerance) const {
  Eigen::VectorXd v = Vector(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (v(i) < 0 || v(i) > 1) {
      At(static_cast<size_t>(i))
          .Fail(fmt::format("probability {}, expected a value in [0, 1]", v(i)));
    }
  }
  // Summed in index order so the check is reproducible.
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) sum += v(i);
  if (std::abs(sum - 1.0) > tolerance) {
    Fail(fmt::format("probabilities sum to {:.12g}, expected 1 (within {:g})", sum, tolerance));
  }
  return v;
}

Eigen::MatrixXd JsonValue::StochasticMatrix(Eigen::Index rows, Eigen::Index cols,
                                            double tolerance) const {
  ArraySize(static_cast<size_t>(rows));
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    JsonValue row = At(static_cast<size_t>(r));
    Eigen::VectorXd v = row.Vector(cols);
    for (Eigen::Index c = 0; c < cols; ++c) {
      if (v(c) < 0 || v(c) > 1)
        row.At(static_cast<size_t>(c))
            .Fail(fmt::format("probability {}, expected a value in [0, 1]", v(c)));
    }
    double sum = 0;
    for (Eigen::Index c = 0; c < cols; ++c) sum += v(c);
    if (std::abs(sum - 1.0) > tolerance) {
      row.Fail(fmt::format("row sums to {:.12g}, expected 1 (within {:g})", sum, tolerance));
    }
    m.row(r) = v.transpose();
  }
  return m;
}

std::vector<std::string> JsonValue::Strings() const {
  size_t n = ArraySize();
  std::vector<std::string> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(At(i).String());
  return out;
}

namespace {

// Finds where in `text` a duplicated key sits, for the error message: the
// parser callback knows the key but not the position.
struct DuplicateKey {
  std::string pointer;
  std::string key;
};

// Thrown by the parser callback when a container opens deeper than
// kMaxJsonDepth; ParseJson turns it into an InputError at that bracket.
struct TooDeep {};

// Byte offset of the first '[' or '{' (outside strings) that opens a
// container at depth `limit` + 1, or npos. Called only after the parser got
// that far, so everything before it is valid JSON and a lexical scan agrees
// with the parser.
size_t FindTooDeep(std::string_view text, size_t limit) {
  size_t depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return std::string_view::npos;
}

}  // namespace

JsonDocument ParseJson(std::string_view text, std::string file) {
  const uint64_t max_bytes = JsonReadLimits().max_bytes;
  if (text.size() > max_bytes) {
    ThrowInputError(Location{.file = file},
                    fmt::format("the JSON document is {} bytes, larger than the limit of {} bytes "
                                "(set {} to raise it)",
                                text.size(), max_bytes, kMaxJsonEnv));
  }
  const size_t start = CheckUtf8Text(text, file);
  text.remove_prefix(start);
  // Track the keys seen per open object to reject duplicates, which
  // nlohmann::json would otherwise silently overwrite. Each frame keeps only
  // its own key or index (not the whole JSON pointer, which made memory grow
  // with the square of the depth); the pointer is built for an error only.
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    size_t next_index = 0;
    std::string last_key;
  };
  std::vector<Frame> stack;
  std::optional<DuplicateKey> duplicate;
  // The pointer of the container stack[depth]: the path of keys and indices
  // through the frames above it.
  auto pointer_of = [&](size_t depth) {
    std::string pointer;
    for (size_t k = 0; k < depth; ++k) {
      const Frame& f = stack[k];
      pointer = f.is_object ? JoinPointer(pointer, f.last_key)
                            : fmt::format("{}/{}", pointer, f.next_index);
    }
    return pointer;
  };
  auto value_done = [&] {
    if (!stack.empty() && !stack.back().is_object) ++stack.back().next_index;
  };
  Json::parser_callback_t cb = [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    if (duplicate) return false;
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (stack.size() >= kMaxJsonDepth) throw TooDeep{};
        stack.push_back(Frame{event == Json::parse_event_t::object_start, {}});
        break;
      case Json::parse_event_t::key: {
        std::string k = parsed.get<std::string>();
        if (!stack.back().keys.insert(k).second) {
          duplicate = DuplicateKey{pointer_of(stack.size() - 1), k};
        }
        stack.back().last_key = std::move(k);
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        stack.pop_back();
        value_done();
        break;
      case Json::parse_event_t::value:
        value_done();
        break;
    }
    return true;
  };
  Json root;
  try {
    root = Json::parse(text.begin(), text.end(), cb, /*allow_exceptions=*/true,
                       /*ignore_comments=*/false);
  } catch (const Json::parse_error& e) {
    // e.byte is the 1-based count of bytes read when the error was found.
    size_t offset = e.byte == 0 ? 0 : static_cast<size_t>(e.byte - 1);
    if (offset > text.size()) offset = text.size();
    // nlohmann points at the last byte of the offending token; report where the
    // token starts: back to the opening quote of a string, or over the
    // characters of a number or literal.
    if (offset < text.size()) {
      auto in_word = [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
      };
      if (text[offset] == '"' && offset > 0) {
        size_t k = offset;
        while (k > 0) {
          --k;
          if (text[k] == '"' && (k == 0 || text[k - 1] != '\\')) break;
        }
        offset = k;
      } else if (in_word(text[offset])) {
        while (offset > 0 && in_word(text[offset - 1])) --offset;
      }
    }
    TextPosition p = PositionOf(text, offset);
    std::string what = e.what();
    // Keep nlohmann's explanation, drop its "[json.exception.parse_error.101] parse error at ...: "
    // prefix.
    auto colon = what.find("syntax error");
    std::string message = colon == std::string::npos ? what : what.substr(colon);
    ThrowInputError(Location{.file = file, .line = p.line, .column = p.column},
                    "invalid JSON: " + message);
  } catch (const Json::out_of_range& e) {
    // The lexer throws out_of_range (406) for numbers beyond a double, without a
    // position; the message quotes the literal, so locate its first occurrence.
    std::string what = e.what();
    size_t open = what.find('\'');
    size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
    std::string literal = close == std::string::npos ? "" : what.substr(open + 1, close - open - 1);
    size_t at = literal.empty() ? std::string_view::npos : text.find(literal);
    TextPosition p = at == std::string_view::npos ? TextPosition{} : PositionOf(text, at);
    ThrowInputError(
        Location{.file = file, .line = p.line, .column = p.column},
        fmt::format(
            "invalid JSON: number overflow parsing '{}', expected a number within the range of a "
            "double",
            literal));
  } catch (const TooDeep&) {
    const size_t at = FindTooDeep(text, kMaxJsonDepth);
    const TextPosition p = at == std::string_view::npos ? TextPosition{} : PositionOf(text, at);
    ThrowInputError(Location{.file = file, .line = p.line, .column = p.column},
                    fmt::format("arrays and objects nested {} deep, expected at most {} (the JSON "
                                "depth limit)",
                                kMaxJsonDepth + 1, kMaxJsonDepth));
  } catch (const Json::exception& e) {
    ThrowInputError(Location{.file = file}, std::string("invalid JSON: ") + e.what());
  }
  if (duplicate) {
    Location where{.file = file};
    where.json_pointer = duplicate->pointer.empty() ? "/" : duplicate->pointer;
    ThrowInputError(
        std::move(where),
        fmt::format("member \"{}\" appears twice, expected unique member names", duplicate->key));
  }
  return JsonDocument(std::move(root), std::move(file));
}

JsonDocument ReadJsonFile(const std::string& path) {
  return ParseJson(ReadInputFile(path, JsonReadLimits()), path);
}

std::string DumpJson(const Json& json) { return json.dump(2) + "\n"; }

Json FiniteNumber(double value, std::string_view what) {
  if (!std::isfinite(value))
    throw InvalidArgument(fmt::format("{} is {}, expected a finite number", what, value));
  return Json(value);
}

Json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& v, std::string_view what) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(FiniteNumber(v(i), what));
  return a;
}

Json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& m, std::string_view what) {
  Json a = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(FiniteNumber(m(r, c), what));
    a.push_back(std::move(row));
  }
  return a;
}

int64_t CheckVersion(const JsonValue& root, std::string_view what, int64_t newest) {
  const JsonValue version = root.At("version");
  const int64_t v = version.Int(1);
  if (v > newest) {
    version.Fail(fmt::format(
        "{} version {} is newer than this build of apprentice reads (up to {}); upgrade apprentice",
        what, v, newest));
  }
  return v;
}

int64_t CheckFormatHeader(const JsonValue& root, std::string_view format, int64_t newest,
                          std::string_view what) {
  const JsonValue f = root.At("format");
  if (!f.is_string() || f.String() != format) {
    f.Fail(fmt::format("expected \"{}\", found {}", format, f.raw().dump()));
  }
  return CheckVersion(root, fmt::format("{} format", what), newest);
}

void CheckExactFormatHeader(const JsonValue& root, std::string_view format, int64_t version) {
  const JsonValue f = root.At("format");
  if (!f.is_string() || f.String() != format) {
    f.Fail(fmt::format("expected \"{}\", found {}", format, f.raw().dump()));
  }
  const JsonValue v = root.At("version");
  if (v.Int(1) != version) {
    v.Fail(fmt::format("this build reads version {}, found {}", version, v.raw().dump()));
  }
}

}  // namespace apprentice::io
