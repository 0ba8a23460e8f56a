// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The built-in demonstrator's seed-000 scenario (Patel et al., sections 5-7
/// and 9): a person at a table performing everyday activities with six
/// objects, tracked as the paper's hand-object tracker reports them (Table 2
/// features at 30 Hz), labelled at two levels: `primitive` (19 action
/// primitives, APs) and `activity` (POUR, DRINK, SHIFT, HANDOVER, STIR, SHAKE,
/// with the activity-independent APs APPRH and RETRT labelled APPRH / RETRT at
/// that level too, section 5). The paper's recordings are not public; every
/// number here is documented in docs/demonstrator.md ("The seed-000
/// scenario"), with what the paper leaves open and what we chose.
///
/// The motion machinery is the demonstrator's own (motion.h minimum-jerk
/// tracks, subject.h subjects and trial variation, sensors.h noise
/// processes, random.h streams); what is new here is the scenario: objects,
/// activities, their primitive sequences and the tracker's output.
///
/// @code
///   Dataset d = demonstrator::GenerateSeed000({.subjects = 1, .repetitions = 4, .seed = 1});
///   io::SaveDatasetFolder(d, "seed000");  // what `apprentice dataset generate seed000` does
/// @endcode

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/time_series.h"

namespace apprentice::demonstrator {

inline constexpr std::string_view kSeed000Stream = "tracking";
inline constexpr std::string_view kSeed000PrimitiveLevel = "primitive";
inline constexpr std::string_view kSeed000ActivityLevel = "activity";
/// The metadata "generator" of every recording; a change of the generated
/// data makes a new version.
inline constexpr std::string_view kSeed000Generator = "apprentice-demonstrator seed000 1";

/// One action primitive: its code (the label) and what the hand does.
struct Seed000Primitive {
  std::string code;
  std::string meaning;
};

/// One activity: its name (the label at the activity level) and its grammar,
/// the primitives it is made of in order; a step may allow several
/// primitives (the grasp, which depends on the object: Seed000Use).
struct Seed000Activity {
  std::string name;
  std::string meaning;
  std::vector<std::vector<std::string>> steps;
};

/// One way an object is used: for `activity`, grasped with `grasp`.
struct Seed000Use {
  std::string activity;
  std::string grasp;
};

/// One of the six objects: its class (the one-hot channel `obj_cls_<name>`),
/// geometry (an upright body of `height_m`, `diameter_m` across, standing on
/// the table; the spoon lies) and the activities it serves.
struct Seed000Object {
  std::string name;
  std::string description;
  double height_m = 0.1;
  double diameter_m = 0.07;
  bool lying = false;  ///< Lies on the table (the spoon) instead of standing.
  std::vector<Seed000Use> uses;
};

/// The 19 primitives, in vocabulary order (APPRH first, RETRT last).
const std::vector<Seed000Primitive>& Seed000Primitives();
/// The six activities, in vocabulary order.
const std::vector<Seed000Activity>& Seed000Activities();
/// The activity-level vocabulary: APPRH, the activities, RETRT.
std::vector<std::string> Seed000ActivityLabels();
/// The six objects, in one-hot order.
const std::vector<Seed000Object>& Seed000Objects();
/// The 24 channels of the `tracking` stream (Table 2): hnd_mot_x/y/z (m),
/// hnd_ori_w/x/y/z, fgr_jnt0_p, fgr_jnt0_y, fgr_jnt1_p, fgr_jnt2_p (deg),
/// obj_mot_x/y/z (m), obj_ori_w/x/y/z, obj_cls_<object> (6, one-hot).
const std::vector<Channel>& Seed000Channels();

/// The primitives of `activity` performed with `object` (its grammar with the
/// object's grasp), without APPRH and RETRT.
/// @throws InvalidArgument when the object does not serve the activity.
std::vector<std::string> Seed000Sequence(std::string_view activity, const Seed000Object& object);

/// What to generate.
struct Seed000Options {
  /// Subjects s1 ... sN (the demonstrator's subject profiles, 1-4); section 7
  /// used one.
  int subjects = 1;
  /// Repetitions of every (activity, object) pair by every subject (section
  /// 7: 4), trial index 1 ... R. 1-100.
  int repetitions = 4;
  /// Per subject, this many extra recordings chaining `chain_length`
  /// activities with distinct objects (APPRH ... RETRT each). 0-1000.
  int chains = 0;
  int chain_length = 3;  ///< 2-6.
  uint64_t seed = 1;
};

/// The seed-000 dataset: per subject, for every object and every activity it
/// serves (Seed000Objects order), `repetitions` recordings (APPRH, the
/// activity's primitives, RETRT), then the subject's chains. Ids
/// `<object>-<ACTIVITY>-<subject>-r<repetition>` and `chain-<subject>-<NNN>`.
/// Metadata: scenario, object, activity, primitives (the sequence performed,
/// '-'-joined), repetition, split ("train" for repetitions 1 ... ceil(R/2),
/// else "test": section 7's half/half split), generator, seed; chains join
/// objects and activities with '+' and carry "chain". Trial = repetition
/// (loso = section 9.2's train on 3 repetitions, test the 4th), subject =
/// the profile's name (louo). Every frame is labelled at both levels.
/// Deterministic: each recording's random streams come from (seed, object,
/// activity, subject, repetition) only, so the same options give the same
/// bytes whatever the thread count.
/// @throws InvalidArgument for options outside their ranges.
Dataset GenerateSeed000(const Seed000Options& options);

}  // namespace apprentice::demonstrator
