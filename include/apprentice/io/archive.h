// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// One archive for the JSON forms of described types: a type declares its
/// members once, in a free function found by argument-dependent lookup,
/// @code
///   template <class A>
///   void Describe(A& a, Scaling& s) {
///     a.Choice("type", s.type, {{"min_max", ScalingType::kMinMax}, {"z_score", ...}});
///     a.Vector("offset", s.offset, {.what = "scaling offset"});
///   }
/// @endcode
/// and JsonWriter writes, JsonReader reads (strictly: every error located at
/// the file and JSON Pointer of the value, expected versus found) and
/// FieldChecker checks an in-memory value against the same limits, all by
/// walking that one list. The describing header needs nothing of io: the
/// archive is a template parameter.
///
/// Members: Number (a double within Limits), Count (an int in [lo, hi]),
/// Integers (an array of ints in [lo, hi]), Range / Counts (a {min, max}
/// struct as [min, max]), Array (a std::array of doubles), Text (a non-empty
/// string, optionally one of a list), Names (an optional array of unique
/// names), Choice (an enum by name), Flag (a bool), Vector / OptionalVector /
/// Matrix / Matrices / MatrixLists (Eigen, sized by members read before, with
/// their entries' constraints: positive, probabilities, stochastic rows,
/// symmetric positive definite), Object / List (described sub-objects; an
/// Object may pass context, such as a size, to its Describe), Variant (a
/// std::variant chosen by a tag member of the same object), Present (whether
/// an optional member is there, to describe the others accordingly) and Check
/// (a validation hook reporting a problem at a member, or an element of one).

#include <array>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/member_problem.h"
#include "apprentice/io/json.h"

namespace apprentice::io {

/// The admissible values of a Number member and how a message names them.
struct Limits {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true;
  bool hi_open = true;
  std::string_view text = "a finite number";

  bool Ok(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};

/// An Eigen vector member: `what` names it in write errors (non-finite
/// values); `size` (when given) is the length the reader expects; `positive`
/// requires every entry > 0, `probability` every entry in [0, 1], and
/// `sum_tolerance` > 0 a probability vector (entries in [0, 1] summing to 1
/// within it).
struct VectorSpec {
  std::string_view what;
  std::optional<Eigen::Index> size = std::nullopt;
  bool positive = false;
  bool probability = false;
  double sum_tolerance = 0;
};

/// An Eigen matrix member of rows x cols. With `rows` absent the reader takes
/// as many rows as the array has, refusing fewer than `min_rows` or more than
/// `max_rows` ("expected 1 to 3 components (rows), found 4", `row_text` naming
/// what a row is). The entries' constraints, checked by the reader at the
/// entry (or row) that breaks them: `positive` (> 0), `probability` (in
/// [0, 1]), `sum_tolerance` > 0 (every row a probability vector) and
/// `symmetry_tolerance` > 0 (a covariance: symmetric within that tolerance
/// relative to its diagonal, and positive definite).
struct MatrixSpec {
  std::string_view what;
  std::optional<Eigen::Index> rows;
  Eigen::Index cols = 0;
  Eigen::Index min_rows = 0;
  Eigen::Index max_rows = 0;
  std::string_view row_text = "rows";
  bool positive = false;
  bool probability = false;
  double sum_tolerance = 0;
  double symmetry_tolerance = 0;
};

/// A std::variant member chosen by a tag: `names[k]` is the tag of
/// alternative k, and `what` names the tag in the reader's error
/// ("emission type \"x\", expected \"a\", \"b\" or \"c\"").
struct VariantSpec {
  std::span<const std::string_view> names;
  std::string_view what;
};

/// What a validation hook reports (core/member_problem.h): the member to
/// blame, the element of it when one is, and the expected-versus-found message.
using FieldProblem = MemberProblem;

/// Writes the members in their described order.
class JsonWriter {
 public:
  explicit JsonWriter(Json* out) : out_(out) {}

  void Number(std::string_view name, double& x, const Limits&) { Set(name, Json(x)); }
  void Count(std::string_view name, int& x, int, int) { Set(name, Json(x)); }
  void Integers(std::string_view name, std::vector<int>& x, size_t, int, int) {
    Set(name, Json(x));
  }
  template <class Interval>
  void Range(std::string_view name, Interval& x, const Limits&) {
    Set(name, Json::array({x.min, x.max}));
  }
  template <class CountInterval>
  void Counts(std::string_view name, CountInterval& x, int, int) {
    Set(name, Json::array({x.min, x.max}));
  }
  template <size_t N>
  void Array(std::string_view name, std::array<double, N>& x, const Limits&) {
    Set(name, Json(x));
  }
  void Text(std::string_view name, std::string& x, std::initializer_list<std::string_view>) {
    Set(name, Json(x));
  }
  template <class E>
  void Choice(std::string_view name, E& x,
              std::initializer_list<std::pair<std::string_view, E>> options) {
    for (const auto& [text, value] : options) {
      if (value == x) Set(name, Json(std::string(text)));
    }
  }
  void Names(std::string_view name, std::vector<std::string>& x, size_t, std::string_view) {
    if (!x.empty()) Set(name, Json(x));
  }
  void Flag(std::string_view name, bool& x) { Set(name, Json(x)); }
  void Vector(std::string_view name, Eigen::VectorXd& x, const VectorSpec& spec) {
    Set(name, VectorToJson(x, spec.what));
  }
  void OptionalVector(std::string_view name, std::optional<Eigen::VectorXd>& x,
                      const VectorSpec& spec) {
    if (x) Set(name, VectorToJson(*x, spec.what));
  }
  void Matrix(std::string_view name, Eigen::MatrixXd& x, const MatrixSpec& spec) {
    Set(name, MatrixToJson(x, spec.what));
  }
  void Matrices(std::string_view name, std::vector<Eigen::MatrixXd>& xs, size_t,
                const MatrixSpec& spec, std::span<const int> = {}) {
    Json a = Json::array();
    for (const auto& m : xs) a.push_back(MatrixToJson(m, spec.what));
    Set(name, std::move(a));
  }
  void MatrixLists(std::string_view name, std::vector<std::vector<Eigen::MatrixXd>>& xs, size_t,
                   size_t, const MatrixSpec& spec) {
    Json a = Json::array();
    for (const auto& list : xs) {
      Json inner = Json::array();
      for (const auto& m : list) inner.push_back(MatrixToJson(m, spec.what));
      a.push_back(std::move(inner));
    }
    Set(name, std::move(a));
  }
  /// The writer's answer is whether the value has the member.
  bool Present(std::string_view, bool written) { return written; }
  template <class T, class... Context>
  void Object(std::string_view name, T& x, const Context&... context) {
    Json sub = Json::object();
    JsonWriter w(&sub);
    Describe(w, x, context...);
    Set(name, std::move(sub));
  }
  /// The tag, then the members of the held alternative.
  template <class... Ts, class DescribeAlternative>
  void Variant(std::string_view tag, std::variant<Ts...>& x, const VariantSpec& spec,
               DescribeAlternative&& describe) {
    Set(tag, Json(std::string(spec.names[x.index()])));
    std::visit([&](auto& alternative) { describe(*this, alternative); }, x);
  }
  template <class T>
  void List(std::string_view name, std::vector<T>& xs) {
    Json a = Json::array();
    for (T& x : xs) {
      Json e = Json::object();
      JsonWriter w(&e);
      Describe(w, x);
      a.push_back(std::move(e));
    }
    Set(name, std::move(a));
  }
  /// Writing does not validate: writers validate the whole value first.
  template <class Hook>
  void Check(Hook&&) {}

 private:
  void Set(std::string_view name, Json value) { (*out_)[std::string(name)] = std::move(value); }
  Json* out_;
};

/// Whether the reader needs a member to be present.
enum class Presence {
  kOptional,  ///< Absent members keep their value (a configuration's defaults).
  kComplete,  ///< Every member present ("missing member ..., expected every member of the
              ///< element").
  kRequired,  ///< Every member present (JsonValue::At's "missing member" error).
};

/// Reads the members, strictly: values outside their limits, wrong shapes and
/// (at Finish) unknown members fail at their JSON Pointer.
class JsonReader {
 public:
  /// @throws InputError unless `value` is an object.
  JsonReader(JsonValue value, Presence presence);

  void Number(std::string_view name, double& x, const Limits& limits);
  void Count(std::string_view name, int& x, int lo, int hi);
  void Integers(std::string_view name, std::vector<int>& x, size_t size, int lo, int hi);
  template <class Interval>
  void Range(std::string_view name, Interval& x, const Limits& limits) {
    ReadRange(name, x.min, x.max, limits);
  }
  template <class CountInterval>
  void Counts(std::string_view name, CountInterval& x, int lo, int hi) {
    ReadCounts(name, x.min, x.max, lo, hi);
  }
  template <size_t N>
  void Array(std::string_view name, std::array<double, N>& x, const Limits& limits) {
    std::array<double, N> out{};
    if (ReadArray(name, out.data(), N, limits)) x = out;
  }
  void Text(std::string_view name, std::string& x, std::initializer_list<std::string_view> allowed);
  template <class E>
  void Choice(std::string_view name, E& x,
              std::initializer_list<std::pair<std::string_view, E>> options) {
    std::vector<std::string_view> names;
    for (const auto& option : options) names.push_back(option.first);
    if (auto k = ReadChoice(name, names)) x = options.begin()[*k].second;
  }
  /// Absent (or null): none. Else `size` non-empty names, each unique
  /// (`what` names one in the error: "state name \"a\" appears twice").
  void Names(std::string_view name, std::vector<std::string>& x, size_t size,
             std::string_view what);
  void Flag(std::string_view name, bool& x);
  void Vector(std::string_view name, Eigen::VectorXd& x, const VectorSpec& spec);
  /// Absent (or null): nullopt, whatever the presence.
  void OptionalVector(std::string_view name, std::optional<Eigen::VectorXd>& x,
                      const VectorSpec& spec);
  void Matrix(std::string_view name, Eigen::MatrixXd& x, const MatrixSpec& spec);
  /// An array of `count` matrices as `spec` (element i of `cols`, when given,
  /// is the column count of matrix i).
  void Matrices(std::string_view name, std::vector<Eigen::MatrixXd>& xs, size_t count,
                const MatrixSpec& spec, std::span<const int> cols = {});
  /// An array of `outer` arrays of `inner` matrices as `spec`.
  void MatrixLists(std::string_view name, std::vector<std::vector<Eigen::MatrixXd>>& xs,
                   size_t outer, size_t inner, const MatrixSpec& spec);
  /// Whether the document has the member (not null); the member is read later.
  bool Present(std::string_view name, bool);
  template <class T, class... Context>
  void Object(std::string_view name, T& x, const Context&... context) {
    if (auto v = Get(name)) {
      JsonReader r(*v, presence_);
      Describe(r, x, context...);
      r.Finish();
    }
  }
  /// Reads the tag, refuses members that the chosen alternative does not
  /// describe (before reading any, as JsonValue::CheckKeys), then reads it.
  template <class... Ts, class DescribeAlternative>
  void Variant(std::string_view tag, std::variant<Ts...>& x, const VariantSpec& spec,
               DescribeAlternative&& describe);
  template <class T>
  void List(std::string_view name, std::vector<T>& xs) {
    auto v = Get(name);
    if (!v) return;
    const size_t n = ListSize(*v);
    std::vector<T> out(n);
    for (size_t i = 0; i < n; ++i) {
      JsonReader r(v->At(i), Presence::kComplete);
      Describe(r, out[i]);
      r.Finish();
    }
    xs = std::move(out);
  }
  /// Runs the hook on what has been read so far; a problem fails at its member
  /// (and element).
  template <class Hook>
  void Check(Hook&& hook) {
    if (auto problem = hook()) Fail(problem->member, problem->index, problem->message);
  }

  /// A member read by the caller itself (e.g. an envelope's format and version).
  void Known(std::string_view name);
  /// @throws InputError at the first member that was not described (catches typos).
  void Finish() const;

 private:
  std::optional<JsonValue> Get(std::string_view name);
  void ReadRange(std::string_view name, double& min, double& max, const Limits& limits);
  void ReadCounts(std::string_view name, int& min, int& max, int lo, int hi);
  bool ReadArray(std::string_view name, double* out, size_t n, const Limits& limits);
  std::optional<size_t> ReadChoice(std::string_view name,
                                   const std::vector<std::string_view>& names);
  size_t ReadTag(std::string_view tag, const VariantSpec& spec);
  void CheckOnly(std::string_view tag, const std::vector<std::string>& names) const;
  static size_t ListSize(const JsonValue& v);
  [[noreturn]] void Fail(const std::string& member, std::optional<Eigen::Index> index,
                         const std::string& message) const;

  JsonValue value_;
  Presence presence_;
  std::set<std::string> seen_;
  std::vector<std::string> order_;
};

/// Collects the member names of a described type, in order.
class MemberNames {
 public:
  void Number(std::string_view name, double&, const Limits&) { Add(name); }
  void Count(std::string_view name, int&, int, int) { Add(name); }
  void Integers(std::string_view name, std::vector<int>&, size_t, int, int) { Add(name); }
  template <class Interval>
  void Range(std::string_view name, Interval&, const Limits&) {
    Add(name);
  }
  template <class CountInterval>
  void Counts(std::string_view name, CountInterval&, int, int) {
    Add(name);
  }
  template <size_t N>
  void Array(std::string_view name, std::array<double, N>&, const Limits&) {
    Add(name);
  }
  void Text(std::string_view name, std::string&, std::initializer_list<std::string_view>) {
    Add(name);
  }
  template <class E>
  void Choice(std::string_view name, E&, std::initializer_list<std::pair<std::string_view, E>>) {
    Add(name);
  }
  void Names(std::string_view name, std::vector<std::string>&, size_t, std::string_view) {
    Add(name);
  }
  void Flag(std::string_view name, bool&) { Add(name); }
  void Vector(std::string_view name, Eigen::VectorXd&, const VectorSpec&) { Add(name); }
  void OptionalVector(std::string_view name, std::optional<Eigen::VectorXd>&, const VectorSpec&) {
    Add(name);
  }
  void Matrix(std::string_view name, Eigen::MatrixXd&, const MatrixSpec&) { Add(name); }
  void Matrices(std::string_view name, std::vector<Eigen::MatrixXd>&, size_t, const MatrixSpec&,
                std::span<const int> = {}) {
    Add(name);
  }
  void MatrixLists(std::string_view name, std::vector<std::vector<Eigen::MatrixXd>>&, size_t,
                   size_t, const MatrixSpec&) {
    Add(name);
  }
  bool Present(std::string_view, bool written) { return written; }
  template <class T, class... Context>
  void Object(std::string_view name, T&, const Context&...) {
    Add(name);
  }
  /// The tag, then the members of the held alternative.
  template <class... Ts, class DescribeAlternative>
  void Variant(std::string_view tag, std::variant<Ts...>& x, const VariantSpec&,
               DescribeAlternative&& describe) {
    Add(tag);
    std::visit([&](auto& alternative) { describe(*this, alternative); }, x);
  }
  template <class T>
  void List(std::string_view name, std::vector<T>&) {
    Add(name);
  }
  template <class Hook>
  void Check(Hook&&) {}

  const std::vector<std::string>& names() const { return names_; }

 private:
  void Add(std::string_view name) { names_.emplace_back(name); }
  std::vector<std::string> names_;
};

template <class... Ts, class DescribeAlternative>
void JsonReader::Variant(std::string_view tag, std::variant<Ts...>& x, const VariantSpec& spec,
                         DescribeAlternative&& describe) {
  const size_t k = ReadTag(tag, spec);
  // The k-th alternative, default-constructed (k is known only at run time).
  [&]<size_t... I>(std::index_sequence<I...>) {
    ((k == I ? (void)x.template emplace<I>() : (void)0), ...);
  }
  (std::index_sequence_for<Ts...>{});
  MemberNames names;
  std::visit([&](auto& alternative) { describe(names, alternative); }, x);
  CheckOnly(tag, names.names());
  std::visit([&](auto& alternative) { describe(*this, alternative); }, x);
}

/// Checks an in-memory value against the described limits; errors name the
/// member by its dotted path ("hand.max_flexion_deg.2: expected ...").
class FieldChecker {
 public:
  explicit FieldChecker(std::string path) : path_(std::move(path)) {}

  void Number(std::string_view name, double& x, const Limits& limits);
  void Count(std::string_view name, int& x, int lo, int hi);
  template <class Interval>
  void Range(std::string_view name, Interval& x, const Limits& limits) {
    CheckRange(name, x.min, x.max, limits);
  }
  template <class CountInterval>
  void Counts(std::string_view name, CountInterval& x, int lo, int hi) {
    CheckCounts(name, x.min, x.max, lo, hi);
  }
  template <size_t N>
  void Array(std::string_view name, std::array<double, N>& x, const Limits& limits) {
    CheckArray(name, x.data(), N, limits);
  }
  void Text(std::string_view name, std::string& x, std::initializer_list<std::string_view> allowed);
  template <class T>
  void Object(std::string_view name, T& x) {
    FieldChecker c(Join(name));
    Describe(c, x);
  }
  template <class T>
  void List(std::string_view name, std::vector<T>& xs) {
    CheckListSize(name, xs.size());
    for (size_t i = 0; i < xs.size(); ++i) {
      FieldChecker c(Join(name, i));
      Describe(c, xs[i]);
    }
  }

 private:
  std::string Join(std::string_view name) const;
  std::string Join(std::string_view name, size_t index) const;
  void CheckRange(std::string_view name, double min, double max, const Limits& limits) const;
  void CheckCounts(std::string_view name, int min, int max, int lo, int hi) const;
  void CheckArray(std::string_view name, const double* x, size_t n, const Limits& limits) const;
  void CheckListSize(std::string_view name, size_t size) const;
  [[noreturn]] void Throw(std::string_view name, std::string_view expected,
                          const std::string& found) const;
  std::string path_;
};

/// @throws InputError at the first member of `json` not in `allowed`, in the
///   words of JsonValue::CheckKeys.
void CheckMembers(const JsonValue& json, const std::vector<std::string>& allowed);

/// The JSON object of a described value (not validated here).
template <class T>
Json WriteDescribed(const T& value) {
  T copy = value;  // Describe takes mutable references (one list for reading and writing).
  Json j = Json::object();
  JsonWriter w(&j);
  Describe(w, copy);
  return j;
}

/// Reads a described value whose every member is required; unknown members
/// (other than `also_allowed`, e.g. a model file's envelope, read elsewhere)
/// are refused before any is read (as JsonValue::CheckKeys).
/// @throws InputError at the offending pointer.
template <class T>
T ReadDescribed(const JsonValue& json, const std::vector<std::string>& also_allowed = {}) {
  T value{};
  MemberNames names;
  Describe(names, value);
  std::vector<std::string> allowed = also_allowed;
  allowed.insert(allowed.end(), names.names().begin(), names.names().end());
  CheckMembers(json, allowed);
  JsonReader r(json, Presence::kRequired);
  Describe(r, value);
  return value;
}

}  // namespace apprentice::io
