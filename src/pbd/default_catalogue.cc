// SPDX-License-Identifier: Apache-2.0
// DefaultCatalogue(): seed 003 Table 2 on the workbench of Fig. 11a. The
// numbers (lengths, areas, grasp geometry) are documented in
// docs/demonstrator.md ("The catalogue").
#include <string>
#include <vector>

#include "apprentice/pbd/catalogue.h"

namespace apprentice::pbd {

namespace {

// The canonical approach (seed 003 section 3.3 offline calibration): the user stands
// at y < 0 facing +y. In a side grasp the hand's roll axis points +y, its
// pitch axis (thumb) +z and its yaw axis +x, so the palm faces -x; in a top
// grasp the roll axis points +y and the palm faces down.
//
// Hand geometry shared by every object: the palm centre lies 7 cm ahead of
// the wrist tracker along the roll axis, and a grasped handle's axis lies the
// palm's half thickness (2 cm) plus the handle's radius from it, on the palm
// side.
constexpr double kPalmForward = 0.07;
constexpr double kPalmHalfThickness = 0.02;
// Tools rest in holders that keep their handle axis this high, handle towards
// the user, so that the side grasp can wrap the fingers around it.
constexpr double kHolderHeight = 0.06;

// The point a side grasp holds: the grasped axis, relative to the wrist.
Eigen::Vector3d SideAxis(double radius) {
  return {-(kPalmHalfThickness + radius), kPalmForward, 0.0};
}

OperationSpec Op(std::string code, std::string name, const Eigen::Vector3d& wrist_to_point,
                 double length) {
  // section 3.3: the calibration vector is normalised by the object's length.
  return {std::move(code), std::move(name), wrist_to_point / length};
}

void AddSingles(ObjectSpec& object) {
  // Seed 003 section 4.2: every individual operation is also tested as a process.
  for (const auto& op : object.operations) object.processes.push_back({op.code});
}

// A bottle standing on the bench, grasped around its lower middle (45 % of
// its height) or from above by the cap. Reference point (G, P, GT, PT, PW):
// the centre of its base.
ObjectSpec Bottle(std::string name, double length, double diameter) {
  const double grip_height = 0.45 * length;
  const Eigen::Vector3d side = SideAxis(0.5 * diameter) - Eigen::Vector3d(0, 0, grip_height);
  const Eigen::Vector3d top(0.0, kPalmForward, -(length + kPalmHalfThickness));
  ObjectSpec o{.name = std::move(name), .length_m = length};
  o.operations = {Op("G", "grasp", side, length), Op("P", "place", side, length),
                  Op("GT", "grasp top", top, length), Op("PT", "place top", top, length),
                  Op("PW", "pour water", side, length)};
  o.processes = {{"G", "PW", "P"}, {"G", "P"}, {"GT", "PT"}};
  AddSingles(o);
  return o;
}

// A tool lying in its holder along +y, handle towards the user; the palm
// centre is `grip_m` from the handle's end. Reference point of G and P: the
// bench below the tool's centre.
Eigen::Vector3d BelowCentre(double length, double radius, double grip_m) {
  return SideAxis(radius) + Eigen::Vector3d(0, length / 2 - grip_m, -kHolderHeight);
}

ObjectSpec Screwdriver() {
  const double length = 0.22, radius = 0.016, grip = 0.05;
  const Eigen::Vector3d centre = BelowCentre(length, radius, grip);
  // SS and SL act at the blade's tip, on the tool's axis.
  const Eigen::Vector3d tip = SideAxis(radius) + Eigen::Vector3d(0, length - grip, 0);
  ObjectSpec o{.name = "screwdriver", .length_m = length};
  o.operations = {Op("G", "grasp", centre, length), Op("P", "place", centre, length),
                  Op("SS", "screw strong", tip, length), Op("SL", "screw light", tip, length)};
  o.processes = {{"G", "SL", "SS", "P"}, {"G", "SS", "P"}, {"G", "SL", "P"}, {"G", "P"}};
  AddSingles(o);
  return o;
}

ObjectSpec Hammer(std::string name, double length, double radius, double face_drop) {
  const double grip = 0.06;
  const Eigen::Vector3d centre = BelowCentre(length, radius, grip);
  // H acts at the face: under the head, 2 cm before the handle's far end.
  const Eigen::Vector3d face =
      SideAxis(radius) + Eigen::Vector3d(0, length - 0.02 - grip, -face_drop);
  ObjectSpec o{.name = std::move(name), .length_m = length};
  o.operations = {Op("G", "grasp", centre, length), Op("P", "place", centre, length),
                  Op("H", "hammer", face, length)};
  o.processes = {{"G", "H", "P"}, {"G", "P"}};
  AddSingles(o);
  return o;
}

ObjectSpec TapingGun() {
  // Standing on its base; the pistol grip's axis is vertical, grasped 10 cm
  // above the base. T acts at the roller, 12 cm ahead of the grip at the base.
  const double length = 0.27, radius = 0.0175, grip_height = 0.10, roller_ahead = 0.12;
  const Eigen::Vector3d base = SideAxis(radius) - Eigen::Vector3d(0, 0, grip_height);
  const Eigen::Vector3d roller = base + Eigen::Vector3d(0, roller_ahead, 0);
  ObjectSpec o{.name = "taping_gun", .length_m = length};
  o.operations = {Op("G", "grasp", base, length), Op("P", "place", base, length),
                  Op("T", "tape", roller, length)};
  o.processes = {{"G", "T", "P"}, {"G", "P"}};
  AddSingles(o);
  return o;
}

ObjectSpec CuttingPliers() {
  // Both handles together are ~4 cm across; C acts at the jaws' tip.
  const double length = 0.16, radius = 0.02, grip = 0.04;
  const Eigen::Vector3d centre = BelowCentre(length, radius, grip);
  const Eigen::Vector3d jaws = SideAxis(radius) + Eigen::Vector3d(0, length - grip, 0);
  ObjectSpec o{.name = "cutting_pliers", .length_m = length};
  o.operations = {Op("G", "grasp", centre, length), Op("P", "place", centre, length),
                  Op("C", "cut", jaws, length)};
  o.processes = {{"G", "C", "P"}, {"G", "P"}};
  AddSingles(o);
  return o;
}

Catalogue Build() {
  Catalogue c;
  // Fig. 11a: a 1.2 m x 0.6 m bench, four areas in a row across the middle
  // of its depth, 0.28 m apart, 0.11 m radius (6 cm between neighbours).
  c.workbench.length_m = 1.2;
  c.workbench.depth_m = 0.6;
  const double xs[] = {0.18, 0.46, 0.74, 1.02};
  for (int i = 0; i < 4; ++i) {
    c.workbench.areas.push_back(
        {.name = "L" + std::to_string(i + 1), .centre = {xs[i], 0.30}, .radius_m = 0.11});
  }
  // Lengths: a 1.5 L and a 0.5 L PET bottle (32 and 21 cm tall, 9 and 6.5
  // cm across), a 22 cm screwdriver, a 33 cm and a 28 cm claw hammer, a 27
  // cm tape gun, 16 cm (6-inch) cutting pliers.
  c.objects = {Bottle("bottle_big", 0.32, 0.090),
               Bottle("bottle_small", 0.21, 0.065),
               Screwdriver(),
               Hammer("hammer_big", 0.33, 0.016, 0.045),
               Hammer("hammer_medium", 0.28, 0.014, 0.040),
               TapingGun(),
               CuttingPliers()};
  return c;
}

}  // namespace

const Catalogue& DefaultCatalogue() {
  static const Catalogue kCatalogue = Build();
  return kCatalogue;
}

}  // namespace apprentice::pbd
