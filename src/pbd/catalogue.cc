// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/catalogue.h"

#include <array>
#include <cmath>
#include <limits>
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

void ValidateObject(const ObjectSpec& object) {
  const std::string where = fmt::format("object {}", QuoteFound(object.name));
  if (auto p = ObjectNameProblem(object.name); !p.empty()) throw InvalidArgument(where + ": " + p);
  if (!(std::isfinite(object.length_m) && object.length_m > 0)) {
    throw InvalidArgument(
        fmt::format("{}: expected a finite length_m > 0, found {}", where, object.length_m));
  }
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
    if (!a.centre.allFinite()) {
      throw InvalidArgument(
          fmt::format("workbench: area \"{}\": expected a finite centre", a.name));
    }
    if (!(std::isfinite(a.radius_m) && a.radius_m > 0)) {
      throw InvalidArgument(fmt::format(
          "workbench: area \"{}\": expected a finite radius_m > 0, found {}", a.name, a.radius_m));
    }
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

std::optional<std::string> Workbench::Locate(const Eigen::Vector3d& point) const {
  // Areas may overlap (Fig. 11a's discs are close); the nearest centre wins,
  // the first area on a tie, so the answer does not depend on distances
  // rounding differently.
  const LocationArea* best = nullptr;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (const auto& a : areas) {
    const double dx = point.x() - a.centre.x();
    const double dy = point.y() - a.centre.y();
    const double d2 = dx * dx + dy * dy;
    if (d2 <= a.radius_m * a.radius_m && d2 < best_d2) {
      best = &a;
      best_d2 = d2;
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
  for (const auto& a : workbench.areas) {
    io::Json o;
    o["name"] = a.name;
    o["centre"] = {io::FiniteNumber(a.centre.x(), "centre"),
                   io::FiniteNumber(a.centre.y(), "centre")};
    o["radius_m"] = io::FiniteNumber(a.radius_m, "radius_m");
    areas.push_back(std::move(o));
  }
  j["areas"] = std::move(areas);
  return j;
}

ObjectSpec ObjectFromJson(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (an object specification)");
  root.CheckKeys({"format", "version", "name", "length_m", "operations", "processes"});
  io::CheckFormatHeader(root, kObjectFormat, kObjectVersion, "object");
  ObjectSpec object;
  object.name = root.At("name").String();
  if (auto p = ObjectNameProblem(object.name); !p.empty()) root.At("name").Fail(p);
  object.length_m = root.At("length_m").Positive();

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
  root.CheckKeys({"format", "version", "length_m", "depth_m", "areas"});
  io::CheckFormatHeader(root, kWorkbenchFormat, kWorkbenchVersion, "workbench");
  Workbench workbench;
  workbench.length_m = root.At("length_m").Positive();
  workbench.depth_m = root.At("depth_m").Positive();
  const io::JsonValue areas = root.At("areas");
  const size_t n = areas.ArraySize();
  std::set<std::string, std::less<>> names;
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue a = areas.At(i);
    if (!a.is_object()) a.Fail("expected an area object {\"name\", \"centre\", \"radius_m\"}");
    a.CheckKeys({"name", "centre", "radius_m"});
    LocationArea area;
    area.name = a.At("name").String();
    if (auto p = AreaNameProblem(area.name); !p.empty()) a.At("name").Fail(p);
    if (!names.insert(area.name).second) {
      a.At("name").Fail(
          fmt::format("area \"{}\" appears twice, expected unique area names", area.name));
    }
    const Eigen::VectorXd c = a.At("centre").Vector(2);
    area.centre = Eigen::Vector2d(c(0), c(1));
    area.radius_m = a.At("radius_m").Positive();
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
