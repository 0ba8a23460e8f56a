// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/catalogue.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"

namespace apprentice::pbd {

namespace {

constexpr std::string_view kObjectFormat = "apprentice-pbd-object";
constexpr std::string_view kWorkbenchFormat = "apprentice-pbd-workbench";
constexpr int kObjectVersion = 1;
constexpr int kWorkbenchVersion = 1;

// Polygon limits (docs/formats.md "workbench.json"): the simplicity check
// compares every pair of edges, so the corner count is bounded to keep a
// hostile file from costing quadratic time; 1024 corners trace any bench
// outline. A surface below 1 mm^2 is a degenerate outline (collinear
// corners), not an area a hand can be located in.
constexpr size_t kMaxPolygonVertices = 1024;
constexpr double kMinPolygonSurface = 1e-6;
// A point this close to a polygon's boundary is on it (1 nm: far below any
// tracker's resolution, far above the rounding of a point computed on an edge).
constexpr double kOnBoundary = 1e-9;
// Tolerances under which Locate's tie rule counts two surfaces (relative)
// and two centroid distances (metres) as equal, so that one square written as
// a rectangle and as a polygon, whose surfaces and centroids round
// differently, tie and the first listed wins.
constexpr double kSameSurface = 1e-9;
constexpr double kSameDistance = 1e-9;

// Folders of an object's directory that an operation code must not shadow
// (seed 003 section 3.2.1: the object folder holds one folder per operation, the
// processes folder and the configuration folder).
constexpr std::array<std::string_view, 2> kReservedCodes = {"configuration", "processes"};

bool IsAlnum(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

// Operation codes and area names are the words of a process folder name, so
// they must not contain its separators '-', '@' and '~' (nor anything a file
// system treats specially).
bool IsToken(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!IsAlnum(c) && c != '_') return false;
  }
  return true;
}

// An object name is a folder name: letters, digits, '_' and '-', not starting
// with '-' (it would read as an option on a command line).
bool IsObjectName(std::string_view s) {
  if (s.empty() || !IsAlnum(s.front())) return false;
  for (char c : s) {
    if (!IsAlnum(c) && c != '_' && c != '-') return false;
  }
  return true;
}

bool IsSuffix(std::string_view s) {
  for (char c : s) {
    if (!IsAlnum(c) && c != '_' && c != '-') return false;
  }
  return true;
}

bool IsReservedCode(std::string_view code) {
  for (auto r : kReservedCodes) {
    if (code == r) return true;
  }
  return false;
}

std::string JoinQuoted(const std::vector<std::string>& names) {
  if (names.empty()) return "(none)";
  std::string out;
  for (const auto& n : names) out += fmt::format("{}\"{}\"", out.empty() ? "" : ", ", n);
  return out;
}

// What is wrong with a code, or "" when it is a valid operation code.
std::string CodeProblem(std::string_view code) {
  if (!IsToken(code)) {
    return fmt::format("expected an operation code of letters, digits and '_', found {}",
                       QuoteFound(code));
  }
  if (IsReservedCode(code)) {
    return fmt::format(
        "expected an operation code other than the object folder's \"configuration\" and "
        "\"processes\", found {}",
        QuoteFound(code));
  }
  return "";
}

std::string AreaNameProblem(std::string_view name) {
  if (!IsToken(name)) {
    return fmt::format("expected an area name of letters, digits and '_', found {}",
                       QuoteFound(name));
  }
  return "";
}

std::string ObjectNameProblem(std::string_view name) {
  if (!IsObjectName(name)) {
    return fmt::format(
        "expected an object name of letters, digits, '_' and '-' starting with a letter or "
        "digit, found {}",
        QuoteFound(name));
  }
  return "";
}

bool IsFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

// ---------------------------------------------------------------------------
// Plane geometry of the location areas. Written here rather than taken from
// a library: Eigen has no polygon predicates, and boost.geometry would be a
// heavy new dependency for point-in-polygon, point-to-segment distance and
// a segment-crossing test, each a few lines.

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Distance from p to the segment [a, b] (a point when a == b).
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Sign of the turn a -> b -> c: +1 left, -1 right, 0 collinear.
int Turn(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double x = Cross(b - a, c - a);
  return (x > 0) - (x < 0);
}

// c on the segment [a, b], given that a, b, c are collinear.
bool WithinBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) &&
         std::min(a.y(), b.y()) <= c.y() && c.y() <= std::max(a.y(), b.y());
}

// Whether the closed segments [a, b] and [c, d] share a point.
bool SegmentsMeet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                  const Eigen::Vector2d& d) {
  const int t1 = Turn(a, b, c), t2 = Turn(a, b, d), t3 = Turn(c, d, a), t4 = Turn(c, d, b);
  if (t1 != t2 && t3 != t4 && t1 != 0 && t2 != 0 && t3 != 0 && t4 != 0) return true;
  return (t1 == 0 && WithinBox(a, b, c)) || (t2 == 0 && WithinBox(a, b, d)) ||
         (t3 == 0 && WithinBox(c, d, a)) || (t4 == 0 && WithinBox(c, d, b));
}

// Signed shoelace surface (positive counterclockwise).
double SignedSurface(const std::vector<Eigen::Vector2d>& v) {
  double twice = 0;
  for (size_t i = 0; i < v.size(); ++i) twice += Cross(v[i], v[(i + 1) % v.size()]);
  return 0.5 * twice;
}

double BoundaryDistance(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < v.size(); ++i) {
    best = std::min(best, SegmentDistance(p, v[i], v[(i + 1) % v.size()]));
  }
  return best;
}

// Even-odd crossing test (a ray towards +x); the boundary is decided by the
// caller, so the half-open edge rule here only has to be consistent.
bool InsidePolygon(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y() > p.y()) != (v[j].y() > p.y())) {
      const double x =
          v[j].x() + (p.y() - v[j].y()) * (v[i].x() - v[j].x()) / (v[i].y() - v[j].y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

// A rectangle's point in its own frame, relative to its centre.
Eigen::Vector2d RectangleLocal(const LocationArea& a, const Eigen::Vector2d& p) {
  const double angle = a.angle_deg * std::numbers::pi / 180.0;
  const Eigen::Vector2d d = p - a.centre;
  return {std::cos(angle) * d.x() + std::sin(angle) * d.y(),
          -std::sin(angle) * d.x() + std::cos(angle) * d.y()};
}

// What is wrong with a polygon's corners (1-based in the text), or "".
std::string PolygonProblem(const std::vector<Eigen::Vector2d>& v) {
  const size_t n = v.size();
  if (n < 3 || n > kMaxPolygonVertices) {
    return fmt::format("expected a polygon of 3 to {} vertices, found {}", kMaxPolygonVertices, n);
  }
  for (size_t i = 0; i < n; ++i) {
    if (!v[i].allFinite()) return fmt::format("vertex {}: expected finite coordinates", i + 1);
  }
  // Simple: every edge meets its two neighbours only at their shared corner
  // and no other edge at all.
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = v[i];
    const Eigen::Vector2d& b = v[(i + 1) % n];
    if (a == b) {
      return fmt::format("vertex {} repeats vertex {}, expected distinct neighbouring corners",
                         (i + 1) % n + 1, i + 1);
    }
    const Eigen::Vector2d& c = v[(i + 2) % n];
    // The next edge folding back along this one (collinear overlap).
    if (Turn(a, b, c) == 0 && (b - a).dot(c - b) < 0) {
      return fmt::format(
          "edges {}-{} and {}-{} overlap, expected a simple polygon (edges meet only at shared "
          "corners)",
          i + 1, (i + 1) % n + 1, (i + 1) % n + 1, (i + 2) % n + 1);
    }
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours through the closing corner
      if (SegmentsMeet(a, b, v[j], v[(j + 1) % n])) {
        return fmt::format(
            "edges {}-{} and {}-{} cross or touch, expected a simple polygon (edges meet only "
            "at shared corners)",
            i + 1, (i + 1) % n + 1, j + 1, (j + 1) % n + 1);
      }
    }
  }
  const double surface = std::abs(SignedSurface(v));
  if (!(surface >= kMinPolygonSurface)) {
    return fmt::format("expected a polygon of surface >= {} m^2, found {} m^2", kMinPolygonSurface,
                       surface);
  }
  return "";
}

// What is wrong with an area's outline, or "" (the name is checked apart).
std::string ShapeProblem(const LocationArea& a) {
  switch (a.shape) {
    case AreaShape::kDisc:
      if (!a.centre.allFinite()) return "expected a finite centre";
      if (!(std::isfinite(a.radius_m) && a.radius_m > 0)) {
        return fmt::format("expected a finite radius_m > 0, found {}", a.radius_m);
      }
      return "";
    case AreaShape::kRectangle:
      if (!a.centre.allFinite()) return "expected a finite centre";
      if (!(a.size_m.allFinite() && a.size_m.minCoeff() > 0)) {
        return fmt::format("expected a finite size_m > 0 in both directions, found [{}, {}]",
                           a.size_m.x(), a.size_m.y());
      }
      if (!std::isfinite(a.angle_deg)) return "expected a finite angle_deg";
      return "";
    case AreaShape::kPolygon:
      return PolygonProblem(a.vertices);
  }
  return "expected a shape disc, rectangle or polygon";
}

std::string VariantsProblem(const std::vector<ObjectVariant>& variants) {
  std::set<std::string, std::less<>> names;
  for (const auto& v : variants) {
    if (!IsToken(v.name)) {
      return fmt::format("expected a variant name of letters, digits and '_', found {}",
                         QuoteFound(v.name));
    }
    if (!names.insert(v.name).second) {
      return fmt::format("variant \"{}\" appears twice, expected unique variant names", v.name);
    }
    if (!(std::isfinite(v.length_m) && v.length_m > 0)) {
      return fmt::format("variant \"{}\": expected a finite length_m > 0, found {}", v.name,
                         v.length_m);
    }
  }
  return "";
}

void ValidateObject(const ObjectSpec& object) {
  const std::string where = fmt::format("object {}", QuoteFound(object.name));
  if (auto p = ObjectNameProblem(object.name); !p.empty()) throw InvalidArgument(where + ": " + p);
  if (!(std::isfinite(object.length_m) && object.length_m > 0)) {
    throw InvalidArgument(
        fmt::format("{}: expected a finite length_m > 0, found {}", where, object.length_m));
  }
  if (auto p = VariantsProblem(object.variants); !p.empty())
    throw InvalidArgument(where + ": " + p);
  if (object.operations.empty()) {
    throw InvalidArgument(where + ": expected at least one operation, found none");
  }
  std::set<std::string, std::less<>> codes;
  for (const auto& op : object.operations) {
    if (auto p = CodeProblem(op.code); !p.empty()) throw InvalidArgument(where + ": " + p);
    if (!codes.insert(op.code).second) {
      throw InvalidArgument(fmt::format(
          "{}: operation code \"{}\" appears twice, expected unique codes", where, op.code));
    }
    if (op.name.empty()) {
      throw InvalidArgument(fmt::format(
          "{}: operation \"{}\" has an empty name, expected a readable name", where, op.code));
    }
    if (!IsFinite(op.calibration)) {
      throw InvalidArgument(fmt::format(
          "{}: operation \"{}\": expected a finite calibration vector, found [{}, {}, {}]", where,
          op.code, op.calibration.x(), op.calibration.y(), op.calibration.z()));
    }
  }
  std::set<std::vector<std::string>> seen;
  for (size_t p = 0; p < object.processes.size(); ++p) {
    const auto& process = object.processes[p];
    if (process.empty()) {
      throw InvalidArgument(
          fmt::format("{}: process {} is empty, expected at least one operation", where, p));
    }
    for (const auto& code : process) {
      if (!codes.contains(code)) {
        throw InvalidArgument(
            fmt::format("{}: process {} names operation {}, expected one of the object's codes {}",
                        where, ObjectSpec::ProcessName(process), QuoteFound(code),
                        JoinQuoted(std::vector<std::string>(codes.begin(), codes.end()))));
      }
    }
    if (!seen.insert(process).second) {
      throw InvalidArgument(fmt::format("{}: process {} appears twice, expected unique processes",
                                        where, ObjectSpec::ProcessName(process)));
    }
  }
}

void ValidateWorkbench(const Workbench& workbench) {
  if (!(std::isfinite(workbench.length_m) && workbench.length_m > 0 &&
        std::isfinite(workbench.depth_m) && workbench.depth_m > 0)) {
    throw InvalidArgument(
        fmt::format("workbench: expected a finite length_m and depth_m > 0, found {} and {}",
                    workbench.length_m, workbench.depth_m));
  }
  std::set<std::string, std::less<>> names;
  for (const auto& a : workbench.areas) {
    if (auto p = AreaNameProblem(a.name); !p.empty()) throw InvalidArgument("workbench: " + p);
    if (!names.insert(a.name).second) {
      throw InvalidArgument(
          fmt::format("workbench: area \"{}\" appears twice, expected unique area names", a.name));
    }
    if (auto p = ShapeProblem(a); !p.empty()) {
      throw InvalidArgument(fmt::format("workbench: area \"{}\": {}", a.name, p));
    }
  }
  if (!(std::isfinite(workbench.snap_m) && workbench.snap_m >= 0)) {
    throw InvalidArgument(
        fmt::format("workbench: expected a finite snap_m >= 0, found {}", workbench.snap_m));
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Lookups

const OperationSpec& ObjectSpec::operation(std::string_view code) const {
  return operations[static_cast<size_t>(OperationIndex(code))];
}

int32_t ObjectSpec::OperationIndex(std::string_view code) const {
  for (size_t i = 0; i < operations.size(); ++i) {
    if (operations[i].code == code) return static_cast<int32_t>(i);
  }
  std::vector<std::string> codes;
  for (const auto& op : operations) codes.push_back(op.code);
  throw InvalidArgument(fmt::format("object \"{}\" has no operation {}, expected one of {}", name,
                                    QuoteFound(code), JoinQuoted(codes)));
}

std::string ObjectSpec::ProcessName(std::span<const std::string> codes) {
  std::string out;
  for (const auto& c : codes) out += (out.empty() ? "" : "-") + c;
  return out;
}

double ObjectSpec::LengthFor(std::string_view variant) const {
  if (variant.empty()) return length_m;
  for (const auto& v : variants) {
    if (v.name == variant) return v.length_m;
  }
  if (variants.empty()) {
    throw InvalidArgument(fmt::format(
        "object \"{}\" has no variants, found variant {} (recording.json metadata \"variant\"); "
        "expected none, or list the variants in object.json",
        name, QuoteFound(variant)));
  }
  std::vector<std::string> names;
  for (const auto& v : variants) names.push_back(v.name);
  throw InvalidArgument(fmt::format(
      "object \"{}\" has no variant {} (recording.json metadata \"variant\"), expected one of {}",
      name, QuoteFound(variant), JoinQuoted(names)));
}

bool LocationArea::Contains(const Eigen::Vector2d& point) const {
  switch (shape) {
    case AreaShape::kDisc:
      // The squared comparison of the disc-only releases, so discs locate
      // exactly as before.
      return (point - centre).squaredNorm() <= radius_m * radius_m;
    case AreaShape::kRectangle: {
      const Eigen::Vector2d q = RectangleLocal(*this, point).cwiseAbs();
      return q.x() <= 0.5 * size_m.x() && q.y() <= 0.5 * size_m.y();
    }
    case AreaShape::kPolygon:
      return BoundaryDistance(vertices, point) <= kOnBoundary || InsidePolygon(vertices, point);
  }
  return false;
}

double LocationArea::Distance(const Eigen::Vector2d& point) const {
  if (Contains(point)) return 0;
  switch (shape) {
    case AreaShape::kDisc:
      // (d, 0) in this order keeps a NaN distance NaN.
      return std::max((point - centre).norm() - radius_m, 0.0);
    case AreaShape::kRectangle: {
      const Eigen::Vector2d q = RectangleLocal(*this, point).cwiseAbs() - 0.5 * size_m;
      return q.cwiseMax(0.0).norm();
    }
    case AreaShape::kPolygon:
      return BoundaryDistance(vertices, point);
  }
  return std::numeric_limits<double>::infinity();
}

double LocationArea::Surface() const {
  switch (shape) {
    case AreaShape::kDisc:
      return std::numbers::pi * radius_m * radius_m;
    case AreaShape::kRectangle:
      return size_m.x() * size_m.y();
    case AreaShape::kPolygon:
      return std::abs(SignedSurface(vertices));
  }
  return 0;
}

Eigen::Vector2d LocationArea::Centroid() const {
  if (shape != AreaShape::kPolygon) return centre;
  // Relative to the first corner, so that a polygon far from the origin
  // keeps its digits.
  const Eigen::Vector2d o = vertices.front();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double twice = 0;
  for (size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector2d a = vertices[i] - o;
    const Eigen::Vector2d b = vertices[(i + 1) % vertices.size()] - o;
    const double c = Cross(a, b);
    twice += c;
    sum += (a + b) * c;
  }
  return o + sum / (3.0 * twice);
}

std::optional<std::string> Workbench::Locate(const Eigen::Vector3d& point) const {
  // Areas may overlap (Fig. 11a's discs are close; a user's tray may lie on a
  // larger table area). Among the areas containing the point the smallest
  // wins, being the more specific place, then the nearest centroid (which
  // alone decided between the equal discs of the disc-only releases, so their
  // answers do not change), then the first listed, so the answer does not
  // depend on distances rounding differently.
  const Eigen::Vector2d p(point.x(), point.y());
  // A lost tracker frame (NaN) is in no area, also not within snap_m of one.
  if (!p.allFinite()) return std::nullopt;
  const LocationArea* best = nullptr;
  double best_surface = 0, best_d = 0;
  auto consider = [&](const LocationArea& a) {
    const double surface = a.Surface();
    const double d = (p - a.Centroid()).norm();
    const bool same_surface =
        std::abs(surface - best_surface) <= kSameSurface * std::max(surface, best_surface);
    if (best == nullptr || (!same_surface && surface < best_surface) ||
        (same_surface && d < best_d - kSameDistance)) {
      best = &a;
      best_surface = surface;
      best_d = d;
    }
  };
  for (const auto& a : areas) {
    if (a.Contains(p)) consider(a);
  }
  if (best == nullptr && snap_m > 0) {
    // Outside every area: the nearest within snap_m; equally near areas go
    // by the rule above.
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& a : areas) nearest = std::min(nearest, a.Distance(p));
    if (nearest <= snap_m) {
      for (const auto& a : areas) {
        if (a.Distance(p) == nearest) consider(a);
      }
    }
  }
  if (best == nullptr) return std::nullopt;
  return best->name;
}

const LocationArea& Workbench::area(std::string_view name) const {
  for (const auto& a : areas) {
    if (a.name == name) return a;
  }
  std::vector<std::string> names;
  for (const auto& a : areas) names.push_back(a.name);
  throw InvalidArgument(fmt::format("the workbench has no area {}, expected one of {}",
                                    QuoteFound(name), JoinQuoted(names)));
}

const ObjectSpec& Catalogue::object(std::string_view name) const {
  for (const auto& o : objects) {
    if (o.name == name) return o;
  }
  std::vector<std::string> names;
  for (const auto& o : objects) names.push_back(o.name);
  throw InvalidArgument(fmt::format("the catalogue has no object {}, expected one of {}",
                                    QuoteFound(name), JoinQuoted(names)));
}

void Validate(const Catalogue& catalogue) {
  ValidateWorkbench(catalogue.workbench);
  std::set<std::string, std::less<>> names;
  for (const auto& o : catalogue.objects) {
    ValidateObject(o);
    if (!names.insert(o.name).second) {
      throw InvalidArgument(fmt::format(
          "catalogue: object \"{}\" appears twice, expected unique object names", o.name));
    }
  }
}

// ---------------------------------------------------------------------------
// JSON

nlohmann::ordered_json ToJson(const ObjectSpec& object) {
  ValidateObject(object);
  io::Json j;
  j["format"] = kObjectFormat;
  j["version"] = kObjectVersion;
  j["name"] = object.name;
  j["length_m"] = io::FiniteNumber(object.length_m, "length_m");
  // Written only when there are variants, so that an object of one size is
  // written byte for byte as before variants existed.
  if (!object.variants.empty()) {
    io::Json variants = io::Json::array();
    for (const auto& v : object.variants) {
      io::Json o;
      o["name"] = v.name;
      o["length_m"] = io::FiniteNumber(v.length_m, "length_m");
      variants.push_back(std::move(o));
    }
    j["variants"] = std::move(variants);
  }
  io::Json ops = io::Json::array();
  for (const auto& op : object.operations) {
    io::Json o;
    o["code"] = op.code;
    o["name"] = op.name;
    o["calibration"] = io::VectorToJson(op.calibration, "calibration");
    ops.push_back(std::move(o));
  }
  j["operations"] = std::move(ops);
  io::Json processes = io::Json::array();
  for (const auto& p : object.processes) processes.push_back(p);
  j["processes"] = std::move(processes);
  return j;
}

nlohmann::ordered_json ToJson(const Workbench& workbench) {
  ValidateWorkbench(workbench);
  io::Json j;
  j["format"] = kWorkbenchFormat;
  j["version"] = kWorkbenchVersion;
  j["length_m"] = io::FiniteNumber(workbench.length_m, "length_m");
  j["depth_m"] = io::FiniteNumber(workbench.depth_m, "depth_m");
  io::Json areas = io::Json::array();
  auto point = [](const Eigen::Vector2d& v, std::string_view what) {
    return io::Json::array({io::FiniteNumber(v.x(), what), io::FiniteNumber(v.y(), what)});
  };
  for (const auto& a : workbench.areas) {
    io::Json o;
    o["name"] = a.name;
    // A disc is written without "shape", as before other shapes existed, so
    // existing workbench.json files and golden files do not change.
    switch (a.shape) {
      case AreaShape::kDisc:
        o["centre"] = point(a.centre, "centre");
        o["radius_m"] = io::FiniteNumber(a.radius_m, "radius_m");
        break;
      case AreaShape::kRectangle:
        o["shape"] = "rectangle";
        o["centre"] = point(a.centre, "centre");
        o["size_m"] = point(a.size_m, "size_m");
        o["angle_deg"] = io::FiniteNumber(a.angle_deg, "angle_deg");
        break;
      case AreaShape::kPolygon: {
        o["shape"] = "polygon";
        io::Json vertices = io::Json::array();
        for (const auto& v : a.vertices) vertices.push_back(point(v, "vertices"));
        o["vertices"] = std::move(vertices);
        break;
      }
    }
    areas.push_back(std::move(o));
  }
  j["areas"] = std::move(areas);
  if (workbench.snap_m > 0) j["snap_m"] = io::FiniteNumber(workbench.snap_m, "snap_m");
  return j;
}

ObjectSpec ObjectFromJson(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (an object specification)");
  root.CheckKeys({"format", "version", "name", "length_m", "variants", "operations", "processes"});
  io::CheckFormatHeader(root, kObjectFormat, kObjectVersion, "object");
  ObjectSpec object;
  object.name = root.At("name").String();
  if (auto p = ObjectNameProblem(object.name); !p.empty()) root.At("name").Fail(p);
  object.length_m = root.At("length_m").Positive();
  if (const auto variants = root.Find("variants")) {
    const size_t n = variants->ArraySize();
    if (n == 0) {
      variants->Fail("expected at least one variant {\"name\", \"length_m\"} (or no \"variants\")");
    }
    for (size_t i = 0; i < n; ++i) {
      const io::JsonValue v = variants->At(i);
      if (!v.is_object()) v.Fail("expected a variant object {\"name\", \"length_m\"}");
      v.CheckKeys({"name", "length_m"});
      ObjectVariant variant{.name = v.At("name").String(), .length_m = v.At("length_m").Positive()};
      object.variants.push_back(std::move(variant));
      // The checks of Validate, reported at this variant's name.
      if (auto p = VariantsProblem(object.variants); !p.empty()) v.At("name").Fail(p);
    }
  }

  const io::JsonValue ops = root.At("operations");
  const size_t num_ops = ops.ArraySize();
  if (num_ops == 0) ops.Fail("expected at least one operation, found an empty array");
  std::set<std::string, std::less<>> codes;
  for (size_t i = 0; i < num_ops; ++i) {
    const io::JsonValue o = ops.At(i);
    if (!o.is_object())
      o.Fail("expected an operation object {\"code\", \"name\", \"calibration\"}");
    o.CheckKeys({"code", "name", "calibration"});
    OperationSpec op;
    op.code = o.At("code").String();
    if (auto p = CodeProblem(op.code); !p.empty()) o.At("code").Fail(p);
    if (!codes.insert(op.code).second) {
      o.At("code").Fail(
          fmt::format("operation code \"{}\" appears twice, expected unique codes", op.code));
    }
    op.name = o.At("name").Name();
    const Eigen::VectorXd c = o.At("calibration").Vector(3);
    op.calibration = Eigen::Vector3d(c(0), c(1), c(2));
    object.operations.push_back(std::move(op));
  }

  const io::JsonValue processes = root.At("processes");
  const size_t num_processes = processes.ArraySize();
  std::set<std::vector<std::string>> seen;
  for (size_t p = 0; p < num_processes; ++p) {
    const io::JsonValue steps = processes.At(p);
    const size_t n = steps.ArraySize();
    if (n == 0) steps.Fail("expected a process of at least one operation code, found []");
    std::vector<std::string> process;
    for (size_t k = 0; k < n; ++k) {
      std::string code = steps.At(k).String();
      if (!codes.contains(code)) {
        steps.At(k).Fail(fmt::format(
            "expected one of the object's operation codes {}, found {}",
            JoinQuoted(std::vector<std::string>(codes.begin(), codes.end())), QuoteFound(code)));
      }
      process.push_back(std::move(code));
    }
    if (!seen.insert(process).second) {
      steps.Fail(fmt::format("process {} appears twice, expected unique processes",
                             ObjectSpec::ProcessName(process)));
    }
    object.processes.push_back(std::move(process));
  }
  return object;
}

Workbench WorkbenchFromJson(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (a workbench)");
  root.CheckKeys({"format", "version", "length_m", "depth_m", "areas", "snap_m"});
  io::CheckFormatHeader(root, kWorkbenchFormat, kWorkbenchVersion, "workbench");
  Workbench workbench;
  workbench.length_m = root.At("length_m").Positive();
  workbench.depth_m = root.At("depth_m").Positive();
  if (const auto snap = root.Find("snap_m")) {
    workbench.snap_m = snap->Number();
    if (workbench.snap_m < 0) {
      snap->Fail(fmt::format("expected a distance snap_m >= 0, found {}", snap->raw().dump()));
    }
  }
  const io::JsonValue areas = root.At("areas");
  const size_t n = areas.ArraySize();
  std::set<std::string, std::less<>> names;
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue a = areas.At(i);
    if (!a.is_object()) a.Fail("expected an area object {\"name\", \"centre\", \"radius_m\"}");
    LocationArea area;
    std::string shape = "disc";
    if (const auto sh = a.Find("shape")) {
      shape = sh->String();
      if (shape == "rectangle") {
        area.shape = AreaShape::kRectangle;
      } else if (shape == "polygon") {
        area.shape = AreaShape::kPolygon;
      } else if (shape != "disc") {
        sh->Fail(fmt::format("expected a shape \"disc\", \"rectangle\" or \"polygon\", found {}",
                             QuoteFound(shape)));
      }
    }
    switch (area.shape) {
      case AreaShape::kDisc:
        a.CheckKeys({"name", "shape", "centre", "radius_m"});
        break;
      case AreaShape::kRectangle:
        a.CheckKeys({"name", "shape", "centre", "size_m", "angle_deg"});
        break;
      case AreaShape::kPolygon:
        a.CheckKeys({"name", "shape", "vertices"});
        break;
    }
    area.name = a.At("name").String();
    if (auto p = AreaNameProblem(area.name); !p.empty()) a.At("name").Fail(p);
    if (!names.insert(area.name).second) {
      a.At("name").Fail(
          fmt::format("area \"{}\" appears twice, expected unique area names", area.name));
    }
    auto point = [](const io::JsonValue& v) {
      const Eigen::VectorXd c = v.Vector(2);
      return Eigen::Vector2d(c(0), c(1));
    };
    if (area.shape == AreaShape::kPolygon) {
      const io::JsonValue vertices = a.At("vertices");
      const size_t count = vertices.ArraySize();
      // Bounded before reading, so a huge array costs no quadratic check.
      if (count < 3 || count > kMaxPolygonVertices) {
        vertices.Fail(fmt::format("expected a polygon of 3 to {} vertices [x, y], found {}",
                                  kMaxPolygonVertices, count));
      }
      for (size_t k = 0; k < count; ++k) area.vertices.push_back(point(vertices.At(k)));
      if (auto p = PolygonProblem(area.vertices); !p.empty()) vertices.Fail(p);
    } else {
      area.centre = point(a.At("centre"));
    }
    if (area.shape == AreaShape::kDisc) area.radius_m = a.At("radius_m").Positive();
    if (area.shape == AreaShape::kRectangle) {
      const io::JsonValue size = a.At("size_m");
      area.size_m = point(size);
      if (!(area.size_m.minCoeff() > 0)) {
        size.Fail(fmt::format("expected side lengths > 0, found {}", size.raw().dump()));
      }
      if (const auto angle = a.Find("angle_deg")) area.angle_deg = angle->Number();
    }
    workbench.areas.push_back(std::move(area));
  }
  return workbench;
}

// ---------------------------------------------------------------------------
// Process folder names (seed 003 section 3.2.1: "each process is stored in a folder
// whose name indicates the sequence of operations and their locations").

std::string ProcessFolderName(std::span<const ProcessStep> steps, std::string_view suffix) {
  if (steps.empty()) {
    throw InvalidArgument("process folder name: expected at least one step, found none");
  }
  std::string out;
  for (size_t i = 0; i < steps.size(); ++i) {
    const ProcessStep& s = steps[i];
    if (!IsToken(s.operation)) {
      throw InvalidArgument(fmt::format(
          "process folder name: step {}: expected an operation code of letters, digits and '_', "
          "found {}",
          i + 1, QuoteFound(s.operation)));
    }
    if (!s.location.empty() && !IsToken(s.location)) {
      throw InvalidArgument(fmt::format(
          "process folder name: step {}: expected an area name of letters, digits and '_' (or "
          "\"\" for none), found {}",
          i + 1, QuoteFound(s.location)));
    }
    if (i > 0) out += '-';
    out += s.operation;
    // A step without a location is written as its bare code, so that the
    // name stays a plain folder name and parses back to location "".
    if (!s.location.empty()) out += '@' + s.location;
  }
  if (!IsSuffix(suffix)) {
    throw InvalidArgument(fmt::format(
        "process folder name: expected a suffix of letters, digits, '_' and '-', found {}",
        QuoteFound(suffix)));
  }
  if (!suffix.empty()) out += fmt::format("~{}", suffix);
  return out;
}

std::vector<ProcessStep> ParseProcessFolderName(std::string_view name) {
  // Grammar: STEP ('-' STEP)* ('~' SUFFIX)?, STEP = CODE ('@' AREA)?, CODE and
  // AREA = [A-Za-z0-9_]+, SUFFIX = [A-Za-z0-9_-]+. Positions are 1-based
  // characters (the name is ASCII up to the first bad character).
  auto fail = [&](size_t pos, std::string_view expected) -> void {
    std::string found;
    if (pos >= name.size()) {
      found = "the end of the name";
    } else {
      // One whole UTF-8 character, so the quote shows what the user typed.
      size_t len = 1;
      while (pos + len < name.size() &&
             (static_cast<unsigned char>(name[pos + len]) & 0xC0) == 0x80)
        ++len;
      found = QuoteFound(name.substr(pos, len));
    }
    size_t character = 1;
    for (size_t i = 0; i < pos && i < name.size(); ++i) {
      if ((static_cast<unsigned char>(name[i]) & 0xC0) != 0x80) ++character;
    }
    throw InvalidArgument(
        fmt::format("process folder name {}: expected {} at character {}, found {} (names are "
                    "OP@AREA-OP@AREA…~SUFFIX, e.g. G@L1-PW@L3-P@L2~s2-007)",
                    QuoteFound(name), expected, character, found));
  };
  auto token_end = [&](size_t pos) {
    while (pos < name.size() && (IsAlnum(name[pos]) || name[pos] == '_')) ++pos;
    return pos;
  };

  std::vector<ProcessStep> steps;
  size_t pos = 0;
  while (true) {
    ProcessStep step;
    size_t end = token_end(pos);
    if (end == pos) fail(pos, "an operation code (letters, digits, '_')");
    step.operation = std::string(name.substr(pos, end - pos));
    pos = end;
    if (pos < name.size() && name[pos] == '@') {
      ++pos;
      end = token_end(pos);
      if (end == pos) fail(pos, "an area name (letters, digits, '_') after '@'");
      step.location = std::string(name.substr(pos, end - pos));
      pos = end;
    }
    steps.push_back(std::move(step));
    if (pos == name.size()) break;
    if (name[pos] == '-') {
      ++pos;
      continue;
    }
    if (name[pos] == '~') {
      ++pos;
      if (pos == name.size()) fail(pos, "a suffix (letters, digits, '_', '-') after '~'");
      for (; pos < name.size(); ++pos) {
        if (!IsAlnum(name[pos]) && name[pos] != '_' && name[pos] != '-') {
          fail(pos, "a suffix character (letters, digits, '_', '-')");
        }
      }
      break;
    }
    fail(pos, "'-', '@', '~' or the end of the name");
  }
  return steps;
}

// ---------------------------------------------------------------------------
// catalogue.json: the workbench and object forms above, embedded verbatim.

namespace {

constexpr std::string_view kCatalogueFormat = "apprentice-pbd-catalogue";
constexpr int kCatalogueVersion = 1;

// Parses one embedded form with its own reader and moves its diagnostics to
// the catalogue's file under `at` (the form's pointers are relative to it).
template <class Read>
auto ReadEmbedded(const io::JsonValue& value, std::string_view format, int version,
                  const std::string& file, Read read) {
  if (!value.is_object()) value.Fail("expected a JSON object");
  io::Json form = value.raw();
  // Left out inside a catalogue: the newest form (the catalogue's version
  // implies it).
  if (!form.contains("format")) form["format"] = format;
  if (!form.contains("version")) form["version"] = version;
  try {
    return read(form.dump(), file);
  } catch (const InputError& e) {
    std::vector<Diagnostic> moved;
    for (const auto& d : e.diagnostics()) {
      Location where{.file = file};
      // "/" is the form's root ("missing member" is reported there).
      const std::string& inner = d.where.json_pointer;
      where.json_pointer = value.pointer() + (inner == "/" ? "" : inner);
      moved.push_back(Diagnostic{std::move(where), d.message});
    }
    throw InputError(std::move(moved));
  }
}

}  // namespace

nlohmann::ordered_json ToJson(const Catalogue& catalogue) {
  Validate(catalogue);
  io::Json j;
  j["format"] = kCatalogueFormat;
  j["version"] = kCatalogueVersion;
  j["workbench"] = ToJson(catalogue.workbench);
  io::Json objects = io::Json::array();
  for (const auto& o : catalogue.objects) objects.push_back(ToJson(o));
  j["objects"] = std::move(objects);
  return j;
}

Catalogue CatalogueFromJson(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (a catalogue)");
  root.CheckKeys({"format", "version", "workbench", "objects"});
  io::CheckFormatHeader(root, kCatalogueFormat, kCatalogueVersion, "catalogue");
  Catalogue catalogue;
  catalogue.workbench = ReadEmbedded(root.At("workbench"), kWorkbenchFormat, kWorkbenchVersion,
                                     file, WorkbenchFromJson);
  const io::JsonValue objects = root.At("objects");
  const size_t n = objects.ArraySize();
  if (n == 0) objects.Fail("expected at least one object, found an empty array");
  std::set<std::string, std::less<>> names;
  for (size_t i = 0; i < n; ++i) {
    ObjectSpec object =
        ReadEmbedded(objects.At(i), kObjectFormat, kObjectVersion, file, ObjectFromJson);
    if (!names.insert(object.name).second) {
      objects.At(i).At("name").Fail(
          fmt::format("object \"{}\" appears twice, expected unique object names", object.name));
    }
    catalogue.objects.push_back(std::move(object));
  }
  return catalogue;
}

}  // namespace apprentice::pbd
