// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The task domain of seed 003 section 4: objects, their operations and processes
/// (Table 2), the workbench with four location areas (Fig. 11a), and the
/// offline calibration vectors of section 3.3. Shared by the built-in demonstrator
/// (which performs these operations) and by the recogniser (which names
/// them); both read one Catalogue so that codes and locations agree.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace apprentice::pbd {

/// One operation of one object (Table 2), e.g. {"PW", "pour water"}.
struct OperationSpec {
  std::string code;  ///< Short code used in process names: "G", "PW", "SS".
  std::string name;  ///< Readable name: "grasp", "pour water".
  /// Seed 003 section 3.3 offline calibration: the tracker-to-actuation-point vector
  /// in the world frame, normalised by the object's length. The actuation
  /// point of the operation is `wrist + calibration * length_m`.
  Eigen::Vector3d calibration = Eigen::Vector3d::Zero();
};

/// One size of an object (e.g. a big and a small bottle): the same
/// operations, models and calibration vectors, another length.
struct ObjectVariant {
  std::string name;       ///< "big", "small": letters, digits and '_'.
  double length_m = 0.2;  ///< Replaces ObjectSpec::length_m for this variant.

  friend bool operator==(const ObjectVariant&, const ObjectVariant&) = default;
};

/// One object with its operations and processes (Table 2 plus every single
/// operation as a process, as section 4 tests them).
struct ObjectSpec {
  std::string name;       ///< Folder name: "bottle_big", "screwdriver".
  double length_m = 0.2;  ///< Object length for the calibration vector (section 3.3).
  std::vector<OperationSpec> operations;
  /// Each process is a sequence of operation codes ("G", "PW", "P").
  std::vector<std::vector<std::string>> processes;
  /// Sizes of the object (empty: one size, length_m). A recording names its
  /// variant in recording.json's metadata "variant"
  /// (PrimitiveRecording::variant); one set of operation models is trained on
  /// the demonstrations of every variant.
  std::vector<ObjectVariant> variants;

  /// The length the actuation point uses for a recording of `variant`
  /// (section 3.3: wrist + calibration x length): the variant's length_m, or
  /// the object's length_m when `variant` is "" (no variant named).
  /// @throws InvalidArgument naming the object's variants if `variant` is unknown.
  double LengthFor(std::string_view variant) const;

  /// @throws InvalidArgument naming the object's codes if `code` is unknown.
  const OperationSpec& operation(std::string_view code) const;
  /// Index of `code` in `operations`. @throws InvalidArgument if unknown.
  int32_t OperationIndex(std::string_view code) const;
  /// "G-PW-P" for {"G", "PW", "P"}.
  static std::string ProcessName(std::span<const std::string> codes);
};

/// The outline of a location area in the bench plane.
enum class AreaShape { kDisc, kRectangle, kPolygon };

/// A location area on the workbench: a disc (Fig. 11a), a rectangle
/// (optionally rotated) or a simple polygon in the bench plane. Points on the
/// boundary belong to the area. docs/pbd.md "Locations" gives the rules.
struct LocationArea {
  std::string name;  ///< "L1" ... "L4".
  Eigen::Vector2d centre =
      Eigen::Vector2d::Zero();  ///< (x, y), metres, bench frame; disc, rectangle.
  double radius_m = 0.12;       ///< Disc only.
  AreaShape shape = AreaShape::kDisc;
  /// Rectangle only: side lengths along its own x and y axes, metres.
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();
  /// Rectangle only: rotation of its x axis from the bench's x axis,
  /// counterclockwise seen from above, degrees.
  double angle_deg = 0;
  /// Polygon only: the corners in order (either orientation), 3 to 1024, no
  /// two edges crossing or touching except neighbours at their shared corner,
  /// a surface of at least 1 mm^2.
  std::vector<Eigen::Vector2d> vertices;

  /// Whether (x, y) lies in the area or on its boundary.
  bool Contains(const Eigen::Vector2d& point) const;
  /// Distance from (x, y) to the area: 0 inside, else to the nearest boundary point.
  double Distance(const Eigen::Vector2d& point) const;
  /// Surface, square metres.
  double Surface() const;
  /// Centre of mass of the surface (the centre for a disc or a rectangle).
  Eigen::Vector2d Centroid() const;
};

/// The workbench: its frame is the working platform's origin of section 3.3 online
/// calibration (x along the bench, y away from the user, z up, z = 0 on the
/// bench surface).
struct Workbench {
  double length_m = 1.2;
  double depth_m = 0.6;
  std::vector<LocationArea> areas;
  /// A point outside every area within this distance of one (LocationArea::Distance)
  /// is located in the nearest; 0 (default) locates only points inside an area.
  double snap_m = 0;

  /// The area containing (x, y) of `point`. Several: the smallest surface
  /// first (equal within a relative 1e-9), then the nearest centroid, then
  /// the first listed. None: the nearest area within snap_m (by distance,
  /// ties as above), else nullopt. docs/pbd.md "Locations" says why.
  std::optional<std::string> Locate(const Eigen::Vector3d& point) const;
  /// @throws InvalidArgument naming the areas if `name` is unknown.
  const LocationArea& area(std::string_view name) const;
};

/// Objects and workbench.
struct Catalogue {
  Workbench workbench;
  std::vector<ObjectSpec> objects;

  /// @throws InvalidArgument naming the objects if `name` is unknown.
  const ObjectSpec& object(std::string_view name) const;
};

/// Seed 003 Table 2 on the Fig. 11 workbench: bottle_big, bottle_small,
/// screwdriver, hammer_big, hammer_medium, taping_gun, cutting_pliers.
/// Numeric choices (lengths, areas, calibration vectors) are documented in
/// docs/demonstrator.md.
const Catalogue& DefaultCatalogue();

/// @throws InvalidArgument naming the first violated requirement (empty or
///   repeated codes, a process naming an unknown code, a non-finite number...).
void Validate(const Catalogue& catalogue);

/// JSON forms: `object.json` of the information system (one ObjectSpec) and
/// `workbench.json`. FromJson throws InputError at `file` and the JSON pointer.
nlohmann::ordered_json ToJson(const ObjectSpec& object);
nlohmann::ordered_json ToJson(const Workbench& workbench);
ObjectSpec ObjectFromJson(std::string_view text, const std::string& file);
Workbench WorkbenchFromJson(std::string_view text, const std::string& file);

/// catalogue.json (docs/formats.md section 11.17, docs/schemas/catalogue.schema.json):
/// `{"format": "apprentice-pbd-catalogue", "version": 1, "workbench": W,
/// "objects": [O...]}` where W is ToJson(Workbench) and every O is
/// ToJson(ObjectSpec), so that whatever those forms hold a catalogue holds.
/// @throws InvalidArgument for an invalid catalogue (Validate).
nlohmann::ordered_json ToJson(const Catalogue& catalogue);
/// Reads catalogue.json. Inside it, the workbench's and each object's "format"
/// and "version" may be left out (they default to the newest form this build
/// reads). @throws InputError at `file` and the JSON pointer, the embedded
/// forms' problems at their pointer inside the catalogue (/objects/2/length_m),
/// a repeated object name at its /objects/K/name.
Catalogue CatalogueFromJson(std::string_view text, const std::string& file);

/// One step of a process's ground truth: operation code and location area.
struct ProcessStep {
  std::string operation;
  std::string location;  ///< Area name, or "" when unknown / outside every area.

  friend bool operator==(const ProcessStep&, const ProcessStep&) = default;
};

/// Seed 003 section 3.2.1: a process folder's name is its ground truth. Ours is
/// `OP@LOC-OP@LOC...~SUFFIX`, e.g. `G@L1-PW@L3-P@L2~s2-007` (SUFFIX makes the
/// name unique: subject and index; letters, digits, '-' and '_').
std::string ProcessFolderName(std::span<const ProcessStep> steps, std::string_view suffix);
/// The steps encoded in a folder name (the suffix is ignored).
/// @throws InvalidArgument saying what was expected at which character.
std::vector<ProcessStep> ParseProcessFolderName(std::string_view name);

}  // namespace apprentice::pbd
