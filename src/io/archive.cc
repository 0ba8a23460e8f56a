// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/archive.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Cholesky>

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

// "a", "b" or "c".
template <class Names>
std::string OrList(const Names& names) {
  std::string list;
  const size_t n = std::size(names);
  size_t k = 0;
  for (const auto& name : names) {
    list += fmt::format("{}\"{}\"", k == 0 ? "" : k + 1 == n ? " or " : ", ", name);
    ++k;
  }
  return list;
}

void CheckProbabilityEntries(const JsonValue& v, const Eigen::Ref<const Eigen::VectorXd>& x) {
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (x(i) < 0 || x(i) > 1) {
      v.At(static_cast<size_t>(i))
          .Fail(fmt::format("probability {}, expected a value in [0, 1]", x(i)));
    }
  }
}

// A covariance as the parser reads it: D x D finite numbers, symmetric within
// `tolerance` relative to the geometric mean of the two diagonal entries, and
// positive definite (its Cholesky factorisation succeeds with a positive
// diagonal), each failure located at its JSON pointer.
Eigen::MatrixXd ReadCovariance(const JsonValue& v, Eigen::Index d, double tolerance) {
  Eigen::MatrixXd c = v.Matrix(d, d);
  for (Eigen::Index a = 0; a < d; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      const double scale = std::sqrt(std::abs(c(a, a) * c(b, b)));
      if (!(std::abs(c(a, b) - c(b, a)) <= tolerance * scale)) {
        v.At(static_cast<size_t>(a))
            .At(static_cast<size_t>(b))
            .Fail(fmt::format("covariance entry {} differs from its transpose entry ({}, {}) = {}, "
                              "expected a symmetric matrix",
                              c(a, b), b, a, c(b, a)));
      }
    }
  }
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success || !(llt.matrixLLT().diagonal().minCoeff() > 0.0)) {
    v.Fail(
        "covariance is not positive definite (its Cholesky factorisation fails), expected a "
        "symmetric positive-definite matrix");
  }
  return c;
}

// One matrix of `rows` x `cols` with the entries' constraints of `spec`.
Eigen::MatrixXd ReadMatrixAs(const JsonValue& v, Eigen::Index rows, Eigen::Index cols,
                             const MatrixSpec& spec) {
  if (spec.symmetry_tolerance > 0) return ReadCovariance(v, cols, spec.symmetry_tolerance);
  if (spec.sum_tolerance > 0) return v.StochasticMatrix(rows, cols, spec.sum_tolerance);
  if (spec.positive) return v.PositiveMatrix(rows, cols);
  Eigen::MatrixXd m = v.Matrix(rows, cols);
  if (spec.probability) {
    for (Eigen::Index r = 0; r < rows; ++r) {
      CheckProbabilityEntries(v.At(static_cast<size_t>(r)), m.row(r).transpose());
    }
  }
  return m;
}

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
  v->Fail(fmt::format("expected {}, found {}", OrList(names), QuoteFound(s)));
}

size_t JsonReader::ReadTag(std::string_view tag, const VariantSpec& spec) {
  auto v = Get(tag);
  if (!v) value_.Fail(fmt::format("missing member \"{}\", expected {}", tag, OrList(spec.names)));
  const std::string s = v->String();
  for (size_t k = 0; k < spec.names.size(); ++k) {
    if (spec.names[k] == s) return k;
  }
  v->Fail(fmt::format("{} \"{}\", expected {}", spec.what, s, OrList(spec.names)));
}

void JsonReader::CheckOnly(std::string_view tag, const std::vector<std::string>& names) const {
  std::vector<std::string> allowed{std::string(tag)};
  allowed.insert(allowed.end(), names.begin(), names.end());
  CheckMembers(value_, allowed);
}

void JsonReader::Integers(std::string_view name, std::vector<int>& x, size_t size, int lo, int hi) {
  auto v = Get(name);
  if (!v) return;
  v->ArraySize(size);
  std::vector<int> out(size);
  for (size_t i = 0; i < size; ++i) out[i] = static_cast<int>(v->At(i).Int(lo, hi));
  x = std::move(out);
}

void JsonReader::Names(std::string_view name, std::vector<std::string>& x, size_t size,
                       std::string_view what) {
  Known(name);
  auto v = value_.Find(name);
  if (!v) return;
  v->ArraySize(size);
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (size_t i = 0; i < size; ++i) {
    std::string s = v->At(i).Name();
    if (!seen.insert(s).second) {
      v->At(i).Fail(fmt::format("{} \"{}\" appears twice, expected unique names", what, s));
    }
    out.push_back(std::move(s));
  }
  x = std::move(out);
}

bool JsonReader::Present(std::string_view name, bool) { return value_.Find(name).has_value(); }

void JsonReader::Flag(std::string_view name, bool& x) {
  if (auto v = Get(name)) x = v->Bool();
}

namespace {

Eigen::VectorXd ReadVectorAs(const JsonValue& v, const VectorSpec& spec) {
  if (spec.sum_tolerance > 0 && spec.size) {
    Eigen::VectorXd x = v.ProbabilityVector(*spec.size, spec.sum_tolerance);
    // A positive probability vector (class priors, which are divided by)
    // refuses 0 at its entry, not only in the later Validate.
    for (Eigen::Index i = 0; spec.positive && i < x.size(); ++i) {
      if (!(x(i) > 0)) {
        v.At(static_cast<size_t>(i))
            .Fail(fmt::format("probability {}, expected a value in (0, 1]", x(i)));
      }
    }
    return x;
  }
  if (!spec.positive) {
    Eigen::VectorXd x = v.Vector(spec.size);
    if (spec.probability) CheckProbabilityEntries(v, x);
    return x;
  }
  const size_t n = v.ArraySize(spec.size ? std::optional<size_t>(static_cast<size_t>(*spec.size))
                                         : std::nullopt);
  Eigen::VectorXd out(static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) out(static_cast<Eigen::Index>(i)) = v.At(i).Positive();
  return out;
}

}  // namespace

void JsonReader::Vector(std::string_view name, Eigen::VectorXd& x, const VectorSpec& spec) {
  if (auto v = Get(name)) x = ReadVectorAs(*v, spec);
}

void JsonReader::OptionalVector(std::string_view name, std::optional<Eigen::VectorXd>& x,
                                const VectorSpec& spec) {
  Known(name);
  auto v = value_.Find(name);
  if (v) {
    x = ReadVectorAs(*v, spec);
  } else {
    x.reset();
  }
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
  x = ReadMatrixAs(*v, rows, spec.cols, spec);
}

void JsonReader::Matrices(std::string_view name, std::vector<Eigen::MatrixXd>& xs, size_t count,
                          const MatrixSpec& spec, std::span<const int> cols) {
  auto v = Get(name);
  if (!v) return;
  v->ArraySize(count);
  std::vector<Eigen::MatrixXd> out;
  out.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    out.push_back(
        ReadMatrixAs(v->At(i), spec.rows.value_or(0), cols.empty() ? spec.cols : cols[i], spec));
  }
  xs = std::move(out);
}

void JsonReader::MatrixLists(std::string_view name, std::vector<std::vector<Eigen::MatrixXd>>& xs,
                             size_t outer, size_t inner, const MatrixSpec& spec) {
  auto v = Get(name);
  if (!v) return;
  v->ArraySize(outer);
  std::vector<std::vector<Eigen::MatrixXd>> out(outer);
  for (size_t i = 0; i < outer; ++i) {
    JsonValue list = v->At(i);
    list.ArraySize(inner);
    for (size_t j = 0; j < inner; ++j) {
      out[i].push_back(ReadMatrixAs(list.At(j), spec.rows.value_or(0), spec.cols, spec));
    }
  }
  xs = std::move(out);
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
