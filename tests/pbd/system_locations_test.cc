// SPDX-License-Identifier: Apache-2.0
// Issue 21 item 8 end to end on the built-in demonstrator's bottles: one
// object "bottle" with the variants big and small (the demonstrations and
// processes of bottle_big and bottle_small), and workbenches of rectangles
// and polygons equal to the bounding squares of the Fig. 11a discs.

#include <iostream>

#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/system.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::TempDir;

// The generated set (bottle_big and bottle_small, seed 5), made once for
// the whole program and removed at its exit.
const std::string& Root() {
  static const TempDir dir;
  static const std::string root = [] {
    const std::string r = dir / "is";
    const demonstrator::GenerateOptions g{.subjects = 2,
                                          .demos_per_operation = 6,
                                          .processes_per_object = 16,
                                          .seed = 5,
                                          .objects = {"bottle_big", "bottle_small"}};
    demonstrator::GenerateInformationSystem(r, demonstrator::DefaultConfig(), DefaultCatalogue(),
                                            g);
    return r;
  }();
  return root;
}

// Equal weights: the locations, not the settings search, are tested.
SystemOptions Options() {
  SystemOptions o;
  o.optimise_settings = false;
  return o;
}

// bottle_big's operations (and calibration vectors) with both bottles'
// lengths as variants; no variant named: the big bottle's length.
ObjectSpec VariantBottle(const InformationSystem& system) {
  ObjectSpec bottle = system.object("bottle_big").spec;
  bottle.name = "bottle";
  bottle.variants = {{"big", system.object("bottle_big").spec.length_m},
                     {"small", system.object("bottle_small").spec.length_m}};
  return bottle;
}

std::vector<std::string> Locations(const Segmentation& s) {
  std::vector<std::string> out;
  for (const auto& op : s.operations) out.push_back(op.location);
  return out;
}

TEST(SystemLocations, VariantsLocateAndPlanWithTheirOwnLength) {
  const InformationSystem system = OpenInformationSystem(Root());
  const SystemOptions options = Options();
  const ObjectSpec bottle = VariantBottle(system);
  ASSERT_NE(bottle.LengthFor("big"), bottle.LengthFor("small"));

  // One set of models trained on both variants' demonstrations.
  std::vector<std::vector<PrimitiveRecording>> demonstrations(bottle.operations.size());
  std::vector<LoadedProcess> processes;
  for (const auto& [object, variant] :
       {std::pair{"bottle_big", "big"}, std::pair{"bottle_small", "small"}}) {
    const ObjectEntry& entry = system.object(object);
    auto demos = LoadDemonstrations(system, entry, {}, options);
    for (size_t op = 0; op < demos.size(); ++op) {
      for (auto& d : demos[op]) demonstrations[op].push_back(std::move(d));
    }
    for (auto& p : LoadProcesses(system, entry, {}, options)) {
      p.recording.variant = variant;  // as recording.json's metadata "variant" gives it
      processes.push_back(std::move(p));
    }
  }
  const ObjectSystem trained =
      TrainObject(bottle, demonstrations, processes, system.workbench, options);

  int steps = 0, moved_points = 0, moved_locations = 0;
  for (const LoadedProcess& p : processes) {
    SCOPED_TRACE(p.recording.id);
    const double length = bottle.LengthFor(p.recording.variant);
    const Segmentation s =
        SegmentProcess(trained.model, p.recording, bottle, system.workbench, options.segment);
    // The same as an object of one size with the variant's length.
    ObjectSpec sized = bottle;
    sized.variants.clear();
    sized.length_m = length;
    PrimitiveRecording plain = p.recording;
    plain.variant.clear();
    EXPECT_EQ(Locations(s), Locations(SegmentProcess(trained.model, plain, sized, system.workbench,
                                                     options.segment)));
    // ... and not, for the small bottle, as one with the default length.
    if (p.recording.variant == "small") {
      const Segmentation by_default =
          SegmentProcess(trained.model, plain, bottle, system.workbench, options.segment);
      const auto a = Locations(s), b = Locations(by_default);
      for (size_t k = 0; k < a.size(); ++k) moved_locations += a[k] != b[k];
    }

    std::vector<int32_t> ops;
    for (const auto& op : s.operations) ops.push_back(op.operation);
    const ProcessClassification c =
        ClassifyProcess(ops, Locations(s), bottle, trained.confusion.counts, options.classify);
    const ActionPlan plan = MakeActionPlan(bottle, s, c, p.recording);
    for (const ActionStep& step : plan.operations) {
      if (!step.actuation_point) continue;
      ++steps;
      const OperationSpec& op = bottle.operation(step.operation);
      EXPECT_EQ(*step.actuation_point, *ActuationPointAt(p.recording, *step.start_s, op, length));
      const Eigen::Vector3d by_default =
          *ActuationPointAt(p.recording, *step.start_s, op, bottle.length_m);
      if (p.recording.variant == "small") {
        moved_points += (*step.actuation_point - by_default).norm() > 1e-6;
      } else {
        EXPECT_EQ(*step.actuation_point, by_default);  // big is the default length
      }
    }
  }
  EXPECT_GT(steps, 0);
  EXPECT_GT(moved_points, 0);
  std::cout << "[ figures  ] variants: " << steps << " plan steps with an actuation point, "
            << moved_points << " of the small bottle's moved by its length, " << moved_locations
            << " segmented locations of the small bottle differ from the default length's\n";

  // A variant the object does not have is refused, naming the variants.
  PrimitiveRecording huge = processes.front().recording;
  huge.variant = "huge";
  EXPECT_EQ(InvalidArgumentMessage([&] {
              (void)SegmentProcess(trained.model, huge, bottle, system.workbench, options.segment);
            }),
            "recording \"" + huge.id +
                "\": object \"bottle\" has no variant \"huge\" (recording.json metadata "
                "\"variant\"), expected one of \"big\", \"small\"");
}

// The bounding square of every disc, as an axis-aligned rectangle, as one
// turned by 90 degrees (the same square), or as a polygon; `form` picks one
// form for every area, or (form 3) a different one for each area in turn.
Workbench Squares(const Workbench& discs, int form) {
  Workbench w = discs;
  for (size_t i = 0; i < w.areas.size(); ++i) {
    LocationArea& a = w.areas[i];
    const double r = a.radius_m;
    const int f = form == 3 ? static_cast<int>(i % 3) : form;
    if (f == 2) {
      a.shape = AreaShape::kPolygon;
      const Eigen::Vector2d c = a.centre;
      a.vertices = {c + Eigen::Vector2d(-r, -r), c + Eigen::Vector2d(r, -r),
                    c + Eigen::Vector2d(r, r), c + Eigen::Vector2d(-r, r)};
    } else {
      a.shape = AreaShape::kRectangle;
      a.size_m = Eigen::Vector2d(2 * r, 2 * r);
      a.angle_deg = f == 1 ? 90 : 0;
    }
  }
  return w;
}

TEST(SystemLocations, SquaresLocateTheDemonstratorsOperations) {
  const InformationSystem system = OpenInformationSystem(Root());
  const SystemOptions options = Options();
  const ObjectEntry& entry = system.object("bottle_big");
  const auto demonstrations = LoadDemonstrations(system, entry, {}, options);
  const auto processes = LoadProcesses(system, entry, {}, options);
  const ObjectSystem trained =
      TrainObject(entry.spec, demonstrations, processes, system.workbench, options);
  const Workbench& discs = system.workbench;
  // The squares do not overlap (centres 0.28 m apart, sides 0.22 m), so a
  // point in a disc is in its square and in no other.
  ASSERT_EQ(discs.areas.size(), 4u);

  for (const auto rule :
       {SegmentOptions::LocationRule::kStart, SegmentOptions::LocationRule::kDwell}) {
    const bool start = rule == SegmentOptions::LocationRule::kStart;
    SCOPED_TRACE(start ? "kStart" : "kDwell");
    int operations = 0, changed = 0, gained = 0, disc_right = 0, square_right = 0, compared = 0;
    for (const LoadedProcess& p : processes) {
      Segmentation by_disc =
          SegmentProcess(trained.model, p.recording, entry.spec, discs, options.segment);
      AssignLocations(by_disc, p.recording, trained.model, entry.spec, discs, rule);
      std::vector<std::vector<std::string>> by_square;
      for (int form = 0; form < 4; ++form) {
        Segmentation s = by_disc;
        AssignLocations(s, p.recording, trained.model, entry.spec, Squares(discs, form), rule);
        by_square.push_back(Locations(s));
      }
      // Every form of the same squares gives the same locations.
      for (int form = 1; form < 4; ++form) EXPECT_EQ(by_square[form], by_square[0]) << form;
      const auto disc = Locations(by_disc);
      const auto& square = by_square[0];
      for (size_t k = 0; k < disc.size(); ++k) {
        ++operations;
        if (disc[k] == square[k]) continue;
        ++changed;
        gained += disc[k].empty();
        // At the operation's start one point is located: a square holds its
        // disc and meets no other area, so only "" can become an area.
        if (start) {
          EXPECT_EQ(disc[k], "") << p.recording.id << " operation " << k;
        }
      }
      // Against the folder's ground truth, where the segmented codes match it.
      if (disc.size() == p.entry->steps.size()) {
        bool same_codes = true;
        for (size_t k = 0; k < disc.size(); ++k) {
          same_codes &=
              entry.spec.operations[static_cast<size_t>(by_disc.operations[k].operation)].code ==
              p.entry->steps[k].operation;
        }
        if (!same_codes) continue;
        for (size_t k = 0; k < disc.size(); ++k) {
          ++compared;
          disc_right += disc[k] == p.entry->steps[k].location;
          square_right += square[k] == p.entry->steps[k].location;
        }
      }
    }
    EXPECT_GT(operations, 0);
    std::cout << "[ figures  ] squares vs discs (" << (start ? "kStart" : "kDwell")
              << "): " << changed << " of " << operations << " segmented locations change ("
              << gained << " from none to an area); right against the folder names: discs "
              << disc_right << ", squares " << square_right << " of " << compared << "\n";
  }
}

TEST(SystemLocations, TheDemonstratorRefusesAreasOtherThanDiscs) {
  TempDir other;
  Catalogue catalogue = DefaultCatalogue();
  catalogue.workbench = Squares(catalogue.workbench, 0);
  const demonstrator::GenerateOptions g{.subjects = 1,
                                        .demos_per_operation = 1,
                                        .processes_per_object = 1,
                                        .objects = {"bottle_big"}};
  EXPECT_EQ(InvalidArgumentMessage([&] {
              demonstrator::GenerateInformationSystem(other / "is", demonstrator::DefaultConfig(),
                                                      catalogue, g);
            }),
            "demonstrator: area \"L1\": expected a disc (the demonstrator places objects in "
            "discs), found a rectangle or polygon");
}

}  // namespace
}  // namespace apprentice::pbd
