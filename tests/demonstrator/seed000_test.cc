// SPDX-License-Identifier: Apache-2.0
// Tests of src/demonstrator/seed000.cc: the seed-000 scenario's vocabulary,
// its two label levels, the Table 2 channels and determinism.
#include "apprentice/demonstrator/seed000.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"

namespace apprentice::demonstrator {
namespace {

constexpr Eigen::Index kHandQuat = 3, kFingers = 7, kObject = 11, kObjectQuat = 14, kClass = 18;

// One dataset for the tests that only read it (generation is the slow part).
const Dataset& Default() {
  static const Dataset d = GenerateSeed000({});
  return d;
}

const Seed000Object& ObjectNamed(const std::string& name) {
  for (const auto& o : Seed000Objects()) {
    if (o.name == name) return o;
  }
  ADD_FAILURE() << "no object " << name;
  return Seed000Objects().front();
}

std::vector<std::string> Names(const Segments& segments, const LabelVocabulary& v) {
  std::vector<std::string> out;
  for (const auto& s : segments) out.push_back(v.Name(s.label));
  return out;
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> out(1);
  for (char c : text) {
    if (c == separator) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

bool SameBytes(const FrameMatrix& a, const FrameMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

bool SameDataset(const Dataset& a, const Dataset& b) {
  if (a.size() != b.size() || a.vocabularies() != b.vocabularies()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].metadata != b[i].metadata || a[i].labels != b[i].labels ||
        !SameBytes(a[i].primary_stream().frames(), b[i].primary_stream().frames())) {
      return false;
    }
  }
  return true;
}

Eigen::Quaterniond Quat(const FrameMatrix& x, Eigen::Index row, Eigen::Index column) {
  return {x(row, column), x(row, column + 1), x(row, column + 2), x(row, column + 3)};
}

TEST(Seed000Vocabulary, NineteenPrimitivesSixActivitiesSixObjects) {
  std::set<std::string> codes;
  for (const auto& p : Seed000Primitives()) {
    EXPECT_FALSE(p.meaning.empty()) << p.code;
    codes.insert(p.code);
  }
  EXPECT_EQ(codes.size(), 19u);
  // The primitives seed 000 names (sections 5 and 7).
  for (const char* named :
       {"APPRH", "GRTOP", "GRMID", "GRBOT", "LIFT", "TILT", "UNTLT", "PUTBK", "RETRT"}) {
    EXPECT_TRUE(codes.count(named)) << named;
  }
  EXPECT_EQ(Seed000Primitives().front().code, "APPRH");
  EXPECT_EQ(Seed000Primitives().back().code, "RETRT");
  const std::vector<std::string> labels = Seed000ActivityLabels();
  EXPECT_EQ(labels.front(), "APPRH");
  EXPECT_EQ(labels.back(), "RETRT");
  EXPECT_EQ(labels.size(), Seed000Activities().size() + 2);
  for (const char* named : {"POUR", "DRINK", "SHIFT"}) {
    EXPECT_NE(std::find(labels.begin(), labels.end(), named), labels.end()) << named;
  }
  ASSERT_EQ(Seed000Objects().size(), 6u);
  std::set<std::string> used;
  for (const auto& o : Seed000Objects()) {
    EXPECT_GE(o.uses.size(), 2u) << o.name << " serves more than one activity (section 7)";
    for (const auto& u : o.uses) {
      for (const auto& p : Seed000Sequence(u.activity, o)) used.insert(p);
    }
  }
  ObjectNamed("mug");
  ObjectNamed("bottle");
  used.insert("APPRH");
  used.insert("RETRT");
  EXPECT_EQ(used, codes) << "every primitive occurs in some activity";
  EXPECT_THROW(Seed000Sequence("STIR", ObjectNamed("mug")), InvalidArgument);
}

TEST(Seed000Vocabulary, TwentyFourTable2Channels) {
  const auto& c = Seed000Channels();
  ASSERT_EQ(c.size(), 24u);
  EXPECT_EQ(c[0].name, "hnd_mot_x");
  EXPECT_EQ(c[kHandQuat].name, "hnd_ori_w");
  EXPECT_EQ(c[kFingers].name, "fgr_jnt0_p");
  EXPECT_EQ(c[kFingers + 1].name, "fgr_jnt0_y");
  EXPECT_EQ(c[kObject].name, "obj_mot_x");
  EXPECT_EQ(c[kObjectQuat].name, "obj_ori_w");
  for (size_t k = 0; k < Seed000Objects().size(); ++k) {
    EXPECT_EQ(c[kClass + k].name, "obj_cls_" + Seed000Objects()[k].name);
  }
}

TEST(Seed000, SectionSevenLayout) {
  const Dataset& d = Default();
  size_t pairs = 0;
  for (const auto& o : Seed000Objects()) pairs += o.uses.size();
  ASSERT_EQ(d.size(), pairs * 4);
  EXPECT_EQ(d.subjects(), std::vector<std::string>{"s1"});
  std::map<std::string, std::set<int>> repetitions;
  for (const auto& demo : d.demonstrations()) {
    ASSERT_TRUE(demo.trial.has_value());
    const std::string pair = *demo.FindMetadata("object") + "/" + *demo.FindMetadata("activity");
    repetitions[pair].insert(*demo.trial);
    EXPECT_EQ(*demo.FindMetadata("repetition"), std::to_string(*demo.trial));
    EXPECT_EQ(*demo.FindMetadata("split"), *demo.trial <= 2 ? "train" : "test");
    EXPECT_EQ(demo.streams.size(), 1u);
    EXPECT_EQ(demo.primary_stream().num_channels(), 24);
    EXPECT_DOUBLE_EQ(demo.primary_stream().rate_hz().value(), 30.0);
  }
  EXPECT_EQ(repetitions.size(), pairs);
  for (const auto& [pair, r] : repetitions) EXPECT_EQ(r, (std::set<int>{1, 2, 3, 4})) << pair;
  // Section 9.2's protocol: loso holds one repetition out.
  EXPECT_EQ(MakeFolds(d, "loso").size(), 4u);
}

// Every activity run at the activity level is APPRH, then the activity's
// primitives in its grammar's order, then RETRT, at the primitive level.
void ExpectTwoLevelsAgree(const Demonstration& demo, const Dataset& d) {
  const LabelVocabulary& pv = d.vocabulary("primitive");
  const LabelVocabulary& av = d.vocabulary("activity");
  const LabelTrack& prim = *demo.FindLabels("primitive");
  const LabelTrack& act = *demo.FindLabels("activity");
  ASSERT_EQ(prim.num_frames(), demo.primary_stream().num_frames());
  for (int64_t t = 0; t < prim.num_frames(); ++t) {
    ASSERT_NE(prim[t], kUnlabelled) << demo.id << " frame " << t;
    ASSERT_NE(act[t], kUnlabelled) << demo.id << " frame " << t;
    const std::string& p = pv.Name(prim[t]);
    const std::string& a = av.Name(act[t]);
    // APPRH and RETRT live at both levels (seed 000 section 5).
    if (p == "APPRH" || p == "RETRT" || a == "APPRH" || a == "RETRT") {
      ASSERT_EQ(p, a) << demo.id << " frame " << t;
    }
  }
  const std::vector<std::string> activities = Split(*demo.FindMetadata("activity"), '+');
  const std::vector<std::string> objects = Split(*demo.FindMetadata("object"), '+');
  const Segments runs = Segments::FromTrack(act);
  ASSERT_EQ(runs.size(), 3 * activities.size()) << demo.id;
  for (size_t k = 0; k < activities.size(); ++k) {
    EXPECT_EQ(av.Name(runs[3 * k].label), "APPRH");
    EXPECT_EQ(av.Name(runs[3 * k + 1].label), activities[k]);
    EXPECT_EQ(av.Name(runs[3 * k + 2].label), "RETRT");
    const Segment& run = runs[3 * k + 1];
    std::vector<int32_t> inside(prim.labels().begin() + run.start, prim.labels().begin() + run.end);
    const std::vector<std::string> performed = Names(Segments::FromTrack(LabelTrack(inside)), pv);
    EXPECT_EQ(performed, Seed000Sequence(activities[k], ObjectNamed(objects[k]))) << demo.id;
    const auto& grammar =
        std::find_if(Seed000Activities().begin(), Seed000Activities().end(), [&](const auto& a) {
          return a.name == activities[k];
        })->steps;
    ASSERT_EQ(performed.size(), grammar.size()) << demo.id;
    for (size_t i = 0; i < grammar.size(); ++i) {
      EXPECT_NE(std::find(grammar[i].begin(), grammar[i].end(), performed[i]), grammar[i].end())
          << demo.id << " step " << i;
    }
  }
}

TEST(Seed000, BothLevelsAgreeWithTheGrammar) {
  const Dataset& d = Default();
  for (const auto& demo : d.demonstrations()) ExpectTwoLevelsAgree(demo, d);
}

TEST(Seed000, UnitContinuousQuaternionsAndOneHotClass) {
  const Dataset& d = Default();
  for (const auto& demo : d.demonstrations()) {
    const FrameMatrix& x = demo.primary_stream().frames();
    ASSERT_TRUE(x.allFinite()) << demo.id;
    const auto object = static_cast<Eigen::Index>(
        std::find_if(Seed000Objects().begin(), Seed000Objects().end(),
                     [&](const auto& o) { return o.name == *demo.FindMetadata("object"); }) -
        Seed000Objects().begin());
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index q : {kHandQuat, kObjectQuat}) {
        EXPECT_NEAR(Quat(x, t, q).norm(), 1.0, 1e-12);
        if (t > 0) {
          EXPECT_GE(Quat(x, t, q).dot(Quat(x, t - 1, q)), 0.0) << demo.id << " " << t;
        }
      }
      EXPECT_GE(x(0, kHandQuat), 0.0);
      for (Eigen::Index k = 0; k < 6; ++k) {
        EXPECT_EQ(x(t, kClass + k), k == object ? 1.0 : 0.0) << demo.id << " frame " << t;
      }
    }
  }
}

// The object moves with the hand while grasped and stays put otherwise; its
// distance to the hand changes while the hand approaches.
TEST(Seed000, ObjectFollowsTheHandWhileGrasped) {
  const Dataset& d = Default();
  const LabelVocabulary& pv = d.vocabulary("primitive");
  for (const auto& demo : d.demonstrations()) {
    const FrameMatrix& x = demo.primary_stream().frames();
    const LabelTrack& prim = *demo.FindLabels("primitive");
    std::vector<double> held, approach_distance;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      const std::string& p = pv.Name(prim[t]);
      const Eigen::Vector3d hand = x.row(t).segment<3>(0).transpose();
      const Eigen::Vector3d object = x.row(t).segment<3>(kObject).transpose();
      if (p == "LIFT" || p == "MOVE" || p == "EXTND" || p == "RAISE" || p == "LOWER") {
        held.push_back((hand - object).norm());
      }
      if (p == "APPRH") {
        approach_distance.push_back((hand - object).norm());
        lo = lo.cwiseMin(object);
        hi = hi.cwiseMax(object);
      }
    }
    ASSERT_FALSE(held.empty());
    double mean = 0, square = 0;
    for (double v : held) mean += v / static_cast<double>(held.size());
    for (double v : held) square += (v - mean) * (v - mean) / static_cast<double>(held.size());
    // Only the tracker's noise (millimetres) moves one against the other.
    EXPECT_LT(std::sqrt(square), 0.012) << demo.id << ": the grip holds the object";
    EXPECT_LT((hi - lo).maxCoeff(), 0.03) << demo.id << ": the object waits on the table";
    EXPECT_GT(approach_distance.front() - approach_distance.back(), 0.08) << demo.id;
  }
}

// The confusions seed 000 section 7 reports are possible: PUTBK moves as LIFT
// reversed, and TILT ends where UNTLT starts.
TEST(Seed000, PutBackMirrorsLiftAndTiltMeetsUntilt) {
  const Dataset& d = Default();
  const LabelVocabulary& pv = d.vocabulary("primitive");
  for (const auto& demo : d.demonstrations()) {
    if (*demo.FindMetadata("activity") != "POUR") continue;
    const FrameMatrix& x = demo.primary_stream().frames();
    const Segments segments = Segments::FromTrack(*demo.FindLabels("primitive"));
    std::map<std::string, Segment> by;
    for (const auto& s : segments) by.emplace(pv.Name(s.label), s);
    const Segment lift = by.at("LIFT"), put = by.at("PUTBK");
    const Eigen::Vector3d up = (x.row(lift.end - 1) - x.row(lift.start)).segment<3>(0);
    const Eigen::Vector3d down = (x.row(put.end - 1) - x.row(put.start)).segment<3>(0);
    EXPECT_GT(up.z(), 0.05) << demo.id;
    EXPECT_LT(down.z(), -0.05) << demo.id;
    EXPECT_GT(-up.dot(down) / (up.norm() * down.norm()), 0.8) << demo.id << ": opposite paths";
    const Segment tilt = by.at("TILT"), untilt = by.at("UNTLT");
    const double step =
        Quat(x, tilt.end - 1, kHandQuat).angularDistance(Quat(x, untilt.start, kHandQuat));
    EXPECT_LT(step, 10.0 * std::numbers::pi / 180) << demo.id;
  }
}

TEST(Seed000, SameSeedSameBytesOtherSeedOtherData) {
  const Seed000Options small{.repetitions = 1, .seed = 7};
  const Dataset a = GenerateSeed000(small);
  EXPECT_TRUE(SameDataset(a, GenerateSeed000(small)));
  Seed000Options other = small;
  other.seed = 8;
  const Dataset b = GenerateSeed000(other);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_FALSE(SameBytes(a[i].primary_stream().frames(), b[i].primary_stream().frames()));
  }
}

TEST(Seed000, RepetitionsVaryInDuration) {
  // Fig. 5: the same activity on the same object takes different times.
  const Dataset& d = Default();
  std::map<std::string, std::set<int64_t>> frames;
  for (const auto& demo : d.demonstrations()) {
    frames[*demo.FindMetadata("object") + *demo.FindMetadata("activity")].insert(
        demo.primary_stream().num_frames());
  }
  for (const auto& [pair, lengths] : frames) EXPECT_GE(lengths.size(), 3u) << pair;
}

TEST(Seed000, SubjectsHaveTheirOwnStyle) {
  const Dataset d = GenerateSeed000({.subjects = 3, .repetitions = 2});
  EXPECT_EQ(d.subjects(), (std::vector<std::string>{"s1", "s2", "s3"}));
  EXPECT_EQ(MakeFolds(d, "louo").size(), 3u);
  std::map<std::string, double> seconds;
  for (const auto& demo : d.demonstrations())
    seconds[demo.subject] += demo.primary_stream().duration();
  // s2 is the quickest demonstrator, s3 the slowest (config.cc DefaultSubjects).
  EXPECT_LT(seconds["s2"], seconds["s1"]);
  EXPECT_LT(seconds["s1"], seconds["s3"]);
}

TEST(Seed000, ChainsJoinActivitiesWithDistinctObjects) {
  const Dataset d = GenerateSeed000({.repetitions = 1, .chains = 3, .chain_length = 4});
  int chains = 0;
  for (const auto& demo : d.demonstrations()) {
    if (demo.FindMetadata("chain") == nullptr) continue;
    ++chains;
    const std::vector<std::string> objects = Split(*demo.FindMetadata("object"), '+');
    EXPECT_EQ(objects.size(), 4u);
    EXPECT_EQ(std::set<std::string>(objects.begin(), objects.end()).size(), 4u);
    ExpectTwoLevelsAgree(demo, d);
  }
  EXPECT_EQ(chains, 3);
}

TEST(Seed000, OptionsOutOfRangeAreRefused) {
  for (const Seed000Options& o :
       {Seed000Options{.subjects = 0}, Seed000Options{.subjects = 5},
        Seed000Options{.repetitions = 0}, Seed000Options{.repetitions = 101},
        Seed000Options{.chains = -1}, Seed000Options{.chain_length = 1},
        Seed000Options{.chain_length = 7}}) {
    EXPECT_THROW(GenerateSeed000(o), InvalidArgument);
  }
}

}  // namespace
}  // namespace apprentice::demonstrator
