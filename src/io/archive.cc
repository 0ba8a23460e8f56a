// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/archive.h"

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::io {
namespace {

template <class Names>
std::string QuotedList(const Names& names) {
  std::string list;
  for (const auto& s : names) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", s);
  return list;
}

[[noreturn]] void FailUnknown(const JsonValue& object, const std::string& key,
                              const std::string& list) {
  object.At(key).Fail(fmt::format("unknown member \"{}\", expected one of {}", key, list));
}

std::string Shown(const JsonValue& v) { return QuoteFound(v.raw().dump()); }

double Checked(const JsonValue& v, const Limits& limits) {
  const double d = v.Number();
  if (!limits.Ok(d)) v.Fail(fmt::format("expected {}, found {}", limits.text, v.raw().dump()));
  return d;
}

}  // namespace

void CheckMembers(const JsonValue& json, const std::vector<std::string>& allowed) {
  for (const std::string& key : json.Keys()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == key;
    if (!ok) FailUnknown(json, key, QuotedList(allowed));
  }
}

// ---------------------------------------------------------------------------
// JsonReader

JsonReader::JsonReader(JsonValue value, Presence presence)
    : value_(std::move(value)), presence_(presence) {
  if (!value_.is_object()) value_.Fail("expected an object");
}

std::optional<JsonValue> JsonReader::Get(std::string_view name) {
  seen_.insert(std::string(name));
  order_.emplace_back(name);
  if (presence_ == Presence::kRequired) return value_.At(name);
  auto v = value_.Find(name);
  if (!v && presence_ == Presence::kComplete) {
    value_.Fail(fmt::format("missing member \"{}\", expected every member of the element", name));
  }
  return v;
}

void JsonReader::Number(std::string_view name, double& x, const Limits& limits) {
  if (auto v = Get(name)) x = Checked(*v, limits);
}

void JsonReader::Count(std::string_view name, int& x, int lo, int hi) {
  if (auto v = Get(name)) x = static_cast<int>(v->Int(lo, hi));
}

void JsonReader::ReadRange(std::string_view name, double& min, double& max, const Limits& limits) {
  auto v = Get(name);
  if (!v) return;
  if (!v->is_array() || v->raw().size() != 2) {
    v->Fail(fmt::format("expected [min, max] (two numbers), found {}", Shown(*v)));
  }
  const double lo = Checked(v->At(size_t{0}), limits);
  const double hi = Checked(v->At(size_t{1}), limits);
  if (lo > hi) v->Fail(fmt::format("expected [min, max] with min <= max, found {}", Shown(*v)));
  min = lo;
  max = hi;
}

void JsonReader::ReadCounts(std::string_view name, int& min, int& max, int lo, int hi) {
  auto v = Get(name);
  if (!v) return;
  if (!v->is_array() || v->raw().size() != 2) {
    v->Fail(fmt::format("expected [min, max] (two integers), found {}", Shown(*v)));
  }
  const auto a = static_cast<int>(v->At(size_t{0}).Int(lo, hi));
  const auto b = static_cast<int>(v->At(size_t{1}).Int(lo, hi));
  if (a > b) v->Fail(fmt::format("expected [min, max] with min <= max, found {}", Shown(*v)));
  min = a;
  max = b;
}

bool JsonReader::ReadArray(std::string_view name, double* out, size_t n, const Limits& limits) {
  auto v = Get(name);
  if (!v) return false;
  const size_t found = v->ArraySize();
  if (found != n) {
    v->Fail(fmt::format("expected an array of {} numbers, found {} elements", n, found));
  }
  for (size_t i = 0; i < n; ++i) out[i] = Checked(v->At(i), limits);
  return true;
}

void JsonReader::Text(std::string_view name, std::string& x,
                      std::initializer_list<std::string_view> allowed) {
  auto v = Get(name);
  if (!v) return;
  std::string s = v->Name();
  if (allowed.size() > 0) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == s;
    if (!ok) {
      v->Fail(fmt::format("expected one of {}, found {}", QuotedList(allowed), QuoteFound(s)));
    }
  }
  x = std::move(s);
}

std::optional<size_t> JsonReader::ReadChoice(std::string_view name,
                                             const std::vector<std::string_view>& names) {
  auto v = Get(name);
  if (!v) return std::nullopt;
  const std::string s = v->String();
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] == s) return k;
  }
  // "a", "b" or "c".
  std::string list;
  for (size_t k = 0; k < names.size(); ++k) {
    list += fmt::format("{}\"{}\"", k == 0 ? "" : k + 1 == names.size() ? " or " : ", ", names[k]);
  }
  v->Fail(fmt::format("expected {}, found {}", list, QuoteFound(s)));
}

void JsonReader::Flag(std::string_view name, bool& x) {
  if (auto v = Get(name)) x = v->Bool();
}

void JsonReader::Vector(std::string_view name, Eigen::VectorXd& x, const VectorSpec& spec) {
  auto v = Get(name);
  if (!v) return;
  if (!spec.positive) {
    x = v->Vector(spec.size);
    return;
  }
  const size_t n = v->ArraySize(spec.size ? std::optional<size_t>(static_cast<size_t>(*spec.size))
                                          : std::nullopt);
  Eigen::VectorXd out(static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) out(static_cast<Eigen::Index>(i)) = v->At(i).Positive();
  x = std::move(out);
}

void JsonReader::Matrix(std::string_view name, Eigen::MatrixXd& x, const MatrixSpec& spec) {
  auto v = Get(name);
  if (!v) return;
  Eigen::Index rows = 0;
  if (spec.rows) {
    rows = *spec.rows;
  } else {
    rows = static_cast<Eigen::Index>(v->ArraySize());
    if (rows < spec.min_rows || rows > spec.max_rows) {
      v->Fail(fmt::format("expected {} to {} {} (rows), found {}", spec.min_rows, spec.max_rows,
                          spec.row_text, rows));
    }
  }
  x = v->Matrix(rows, spec.cols);
}

size_t JsonReader::ListSize(const JsonValue& v) {
  const size_t n = v.ArraySize();
  if (n == 0) v.Fail("expected at least one element, found an empty array");
  return n;
}

void JsonReader::Fail(const std::string& member, std::optional<Eigen::Index> index,
                      const std::string& message) const {
  const JsonValue v = value_.At(member);
  if (index) v.At(static_cast<size_t>(*index)).Fail(message);
  v.Fail(message);
}

void JsonReader::Known(std::string_view name) {
  seen_.insert(std::string(name));
  order_.emplace_back(name);
}

void JsonReader::Finish() const {
  for (const std::string& key : value_.Keys()) {
    if (seen_.count(key) == 0) FailUnknown(value_, key, QuotedList(order_));
  }
}

// ---------------------------------------------------------------------------
// FieldChecker

std::string FieldChecker::Join(std::string_view name) const {
  return path_.empty() ? std::string(name) : fmt::format("{}.{}", path_, name);
}

std::string FieldChecker::Join(std::string_view name, size_t index) const {
  return Join(fmt::format("{}.{}", name, index));
}

void FieldChecker::Throw(std::string_view name, std::string_view expected,
                         const std::string& found) const {
  throw InvalidArgument(fmt::format("{}: expected {}, found {}", Join(name), expected, found));
}

void FieldChecker::Number(std::string_view name, double& x, const Limits& limits) {
  if (!limits.Ok(x)) Throw(name, limits.text, fmt::format("{}", x));
}

void FieldChecker::Count(std::string_view name, int& x, int lo, int hi) {
  if (x < lo || x > hi) {
    Throw(name, fmt::format("an integer in [{}, {}]", lo, hi), fmt::format("{}", x));
  }
}

void FieldChecker::CheckRange(std::string_view name, double min, double max,
                              const Limits& limits) const {
  if (!limits.Ok(min) || !limits.Ok(max) || min > max) {
    Throw(name, fmt::format("[min, max] of {} with min <= max", limits.text),
          fmt::format("[{}, {}]", min, max));
  }
}

void FieldChecker::CheckCounts(std::string_view name, int min, int max, int lo, int hi) const {
  if (min < lo || max > hi || min > max) {
    Throw(name, fmt::format("[min, max] of integers in [{}, {}] with min <= max", lo, hi),
          fmt::format("[{}, {}]", min, max));
  }
}

void FieldChecker::CheckArray(std::string_view name, const double* x, size_t n,
                              const Limits& limits) const {
  for (size_t i = 0; i < n; ++i) {
    if (!limits.Ok(x[i]))
      Throw(fmt::format("{}.{}", name, i), limits.text, fmt::format("{}", x[i]));
  }
}

void FieldChecker::CheckListSize(std::string_view name, size_t size) const {
  if (size == 0) Throw(name, "at least one element", "none");
}

void FieldChecker::Text(std::string_view name, std::string& x,
                        std::initializer_list<std::string_view> allowed) {
  if (x.empty()) Throw(name, "a non-empty string", "\"\"");
  if (allowed.size() == 0) return;
  for (auto a : allowed) {
    if (a == x) return;
  }
  Throw(name, "one of " + QuotedList(allowed), QuoteFound(x));
}

}  // namespace apprentice::io
