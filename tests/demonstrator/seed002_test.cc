// SPDX-License-Identifier: Apache-2.0
// Tests of src/demonstrator/seed002.cc: the seed-002 scenario's layout (two
// streams at 100 and 15 Hz, metadata, section 4's split), the geometry (the
// hand is the forward kinematics of the joints, the joints stay within the
// subject's limits, the gestures have the shapes section 4 reports), the
// sensor noise, and determinism.
#include "apprentice/demonstrator/seed002.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <set>
#include <string>

#include <Eigen/Eigenvalues>

#include "apprentice/core/error.h"
#include "apprentice/kinematics/arm.h"
#include "test_util.h"

namespace apprentice::demonstrator {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// One dataset of each kind for the tests that only read them.
const Dataset& Noisy() {
  static const Dataset d = GenerateSeed002({});
  return d;
}
const Dataset& Clean() {
  static const Dataset d = GenerateSeed002({.noise = false});
  return d;
}

const Seed002Subject& SubjectOf(const Demonstration& d) {
  static const std::vector<Seed002Subject> subjects = Seed002Subjects(1, 8);
  for (const auto& s : subjects) {
    if (s.name == d.subject) return s;
  }
  ADD_FAILURE() << "no subject " << d.subject;
  return subjects.front();
}

kinematics::JointVector Radians(const FrameMatrix& joints, Eigen::Index row) {
  return joints.row(row).transpose() * kDeg;
}

bool SameBytes(const FrameMatrix& a, const FrameMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

TEST(Seed002, SectionTwoLayout) {
  const Dataset& d = Noisy();
  EXPECT_EQ(d.name(), "seed002");
  ASSERT_EQ(d.size(), 48u) << "8 subjects x 6 gestures x 1 repetition";
  ASSERT_EQ(d.streams().size(), 2u);
  EXPECT_EQ(d.streams()[0].name, "joints");
  EXPECT_EQ(d.streams()[0].rate_hz, 100.0);
  EXPECT_EQ(d.streams()[1].name, "hand");
  EXPECT_EQ(d.streams()[1].rate_hz, 15.0);
  EXPECT_EQ(Seed002Gestures(), (std::vector<std::string>{"A", "B", "C", "wave", "knock", "drink"}));
  std::map<std::string, int> per_split, per_class;
  std::set<std::string> ids;
  for (const Demonstration& demo : d.demonstrations()) {
    ids.insert(demo.id);
    const TimeSeries& joints = demo.stream("joints");
    const TimeSeries& hand = demo.stream("hand");
    EXPECT_EQ(joints.channels().size(), 4u);
    EXPECT_EQ(joints.channels()[0].name, "joint_flexion");
    EXPECT_EQ(joints.channels()[3].unit, "deg");
    EXPECT_EQ(hand.channels().size(), 3u);
    EXPECT_EQ(hand.channels()[2].name, "hand_z");
    EXPECT_EQ(joints.rate_hz(), 100.0);
    EXPECT_EQ(hand.rate_hz(), 15.0);
    EXPECT_EQ(joints.start_time(), 0.0);
    EXPECT_EQ(hand.start_time(), 0.0);
    // The same gesture seen by both sensors: durations within a hand frame.
    EXPECT_NEAR(joints.duration(), hand.duration(), 1.0 / 15.0 + 0.01) << demo.id;
    EXPECT_GT(joints.duration(), 1.0) << demo.id;
    EXPECT_LT(joints.duration(), 8.0) << demo.id;
    EXPECT_TRUE(joints.frames().allFinite());
    EXPECT_TRUE(hand.frames().allFinite());
    const std::string& cls = *demo.FindMetadata("class");
    per_class[cls]++;
    per_split[*demo.FindMetadata("split")]++;
    EXPECT_EQ(demo.id, cls + "-" + demo.subject + "-r1");
    EXPECT_EQ(demo.trial, 1);
    const int subject = std::stoi(demo.subject.substr(1));
    EXPECT_EQ(*demo.FindMetadata("split"), subject <= 4 ? "train" : "test") << demo.id;
    EXPECT_EQ(*demo.FindMetadata("generator"), "apprentice-demonstrator seed002 1");
    EXPECT_EQ(*demo.FindMetadata("upper_arm_m"),
              fmt::format("{:.4f}", SubjectOf(demo).arm.upper_arm_m));
    EXPECT_EQ(*demo.FindMetadata("forearm_m"),
              fmt::format("{:.4f}", SubjectOf(demo).arm.forearm_m));
  }
  EXPECT_EQ(ids.size(), 48u);
  EXPECT_EQ(per_split["train"], 24) << "section 4: 24 gestures in each split";
  EXPECT_EQ(per_split["test"], 24);
  for (const auto& g : Seed002Gestures()) EXPECT_EQ(per_class[g], 8) << g;
}

TEST(Seed002, SubjectsHaveTheirOwnArms) {
  const std::vector<Seed002Subject> all = Seed002Subjects(1, 8);
  std::set<double> lengths;
  for (const Seed002Subject& s : all) {
    EXPECT_GE(s.arm.upper_arm_m, 0.26);
    EXPECT_LE(s.arm.upper_arm_m, 0.32);
    EXPECT_GE(s.arm.forearm_m, 0.24);
    EXPECT_LE(s.arm.forearm_m, 0.30);
    EXPECT_NO_THROW(s.arm.Validate());
    EXPECT_TRUE(s.arm.Within(s.preferred));
    lengths.insert(s.arm.upper_arm_m);
  }
  EXPECT_EQ(lengths.size(), 8u);
  // Subject k does not depend on how many are drawn.
  const std::vector<Seed002Subject> three = Seed002Subjects(1, 3);
  EXPECT_EQ(three[2].arm.forearm_m, all[2].arm.forearm_m);
  EXPECT_EQ(three[2].speed, all[2].speed);
  EXPECT_NE(Seed002Subjects(2, 1)[0].arm.upper_arm_m, all[0].arm.upper_arm_m);
}

TEST(Seed002, HandIsTheForwardKinematicsOfTheJoints) {
  for (const Demonstration& demo : Clean().demonstrations()) {
    const FrameMatrix& joints = demo.stream("joints").frames();
    const FrameMatrix& hand = demo.stream("hand").frames();
    const kinematics::ArmParameters& arm = SubjectOf(demo).arm;
    int shared = 0;
    for (Eigen::Index j = 0; j < hand.rows(); ++j) {
      // Hand frame j is at j / 15 s; the clocks meet every 0.2 s (20 j / 3
      // an integer), elsewhere the joints are interpolated.
      if ((100 * j) % 15 == 0) {
        const Eigen::Vector3d fk = kinematics::HandPosition(arm, Radians(joints, 100 * j / 15));
        EXPECT_LE((hand.row(j).transpose() - fk).cwiseAbs().maxCoeff(), 1e-12) << demo.id;
        ++shared;
      } else {
        const Eigen::Index f = 100 * j / 15;
        const Eigen::Vector3d a = kinematics::HandPosition(arm, Radians(joints, f));
        EXPECT_LE((hand.row(j).transpose() - a).norm(), 0.02) << demo.id << " frame " << j;
      }
    }
    EXPECT_GT(shared, 5) << demo.id;
  }
}

TEST(Seed002, JointsStayWithinTheSubjectsLimits) {
  for (const Demonstration& demo : Clean().demonstrations()) {
    const FrameMatrix& joints = demo.stream("joints").frames();
    const kinematics::ArmParameters& arm = SubjectOf(demo).arm;
    for (Eigen::Index f = 0; f < joints.rows(); ++f) {
      const kinematics::JointVector q = Radians(joints, f);
      EXPECT_TRUE(((q - arm.lower_rad).array() >= -1e-12).all()) << demo.id << " " << f;
      EXPECT_TRUE(((arm.upper_rad - q).array() >= -1e-12).all()) << demo.id << " " << f;
      if (f > 0) {
        // Warm-started frame to frame: a smooth arm, no jumps between
        // inverse-kinematics branches (at most 3 deg in 10 ms).
        EXPECT_LE((joints.row(f) - joints.row(f - 1)).cwiseAbs().maxCoeff(), 3.0)
            << demo.id << " " << f;
      }
    }
  }
}

// The principal components of a path that hold 80 % of its variance
// (section 3.1's criterion).
int Components(const FrameMatrix& x) {
  const Eigen::MatrixXd centred = x.rowwise() - x.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::VectorXd ev = eig.eigenvalues().reverse();
  double sum = 0;
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    sum += ev(k);
    if (sum > 0.8 * ev.sum()) return static_cast<int>(k + 1);
  }
  return static_cast<int>(ev.size());
}

TEST(Seed002, GesturesHaveTheirShapes) {
  // Section 4 reports 2 hand-path components for the letters and knock, 1
  // for wave and drink (PCA over the demonstrations of a gesture, shifted so
  // that their first points coincide: section 3's preprocessing).
  const std::map<std::string, int> expected{{"A", 2},    {"B", 2},     {"C", 2},
                                            {"wave", 1}, {"knock", 2}, {"drink", 1}};
  std::map<std::string, std::vector<FrameMatrix>> shifted;
  for (const Demonstration& demo : Clean().demonstrations()) {
    const std::string& cls = *demo.FindMetadata("class");
    const FrameMatrix& hand = demo.stream("hand").frames();
    shifted[cls].push_back(hand.rowwise() - hand.row(0));
    if (cls == "A" || cls == "B" || cls == "C") {
      // Letters are drawn in a plane, up to the joints' interpolation between
      // their 100 Hz frames (micrometres off the plane).
      const Eigen::MatrixXd centred = hand.rowwise() - hand.colwise().mean();
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(centred.transpose() * centred);
      EXPECT_LE(eig.eigenvalues()(0), 1e-8 * eig.eigenvalues()(2)) << demo.id << " is planar";
    } else {
      // Wave, knock and drink come back to where they started.
      EXPECT_LE((hand.row(hand.rows() - 1) - hand.row(0)).norm(), 0.01) << demo.id;
    }
  }
  for (const auto& [cls, paths] : shifted) {
    Eigen::Index rows = 0;
    for (const auto& p : paths) rows += p.rows();
    FrameMatrix all(rows, 3);
    rows = 0;
    for (const auto& p : paths) {
      all.middleRows(rows, p.rows()) = p;
      rows += p.rows();
    }
    EXPECT_EQ(Components(all), expected.at(cls)) << cls;
  }
}

TEST(Seed002, SensorNoiseOfSectionTwo) {
  double joint_sq = 0, hand_sq = 0;
  int64_t joint_n = 0, hand_n = 0;
  for (size_t i = 0; i < Noisy().size(); ++i) {
    const Demonstration& noisy = Noisy()[i];
    const Demonstration& clean = Clean()[i];
    ASSERT_EQ(noisy.id, clean.id);
    const FrameMatrix dj = noisy.stream("joints").frames() - clean.stream("joints").frames();
    const FrameMatrix dh = noisy.stream("hand").frames() - clean.stream("hand").frames();
    joint_sq += dj.squaredNorm();
    joint_n += dj.size();
    hand_sq += dh.squaredNorm();
    hand_n += dh.size();
  }
  EXPECT_NEAR(std::sqrt(joint_sq / static_cast<double>(joint_n)), 1.5, 0.05) << "deg";
  EXPECT_NEAR(std::sqrt(hand_sq / static_cast<double>(hand_n)), 0.010, 0.0005) << "m per axis";
}

TEST(Seed002, SameSeedSameBytesAnyThreadCount) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Dataset one = GenerateSeed002({.subjects = 2, .repetitions = 2});
  omp_set_num_threads(threads);
  const Dataset many = GenerateSeed002({.subjects = 2, .repetitions = 2});
  ASSERT_EQ(one.size(), 24u);
  ASSERT_EQ(many.size(), 24u);
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].id, many[i].id);
    EXPECT_EQ(one[i].metadata, many[i].metadata);
    for (const char* s : {"joints", "hand"}) {
      EXPECT_TRUE(SameBytes(one[i].stream(s).frames(), many[i].stream(s).frames()))
          << one[i].id << " " << s;
    }
  }
  // A recording does not change when others are added (here: the full set).
  EXPECT_TRUE(SameBytes(one[0].stream("hand").frames(), Noisy()[0].stream("hand").frames()));
  // Repetitions differ, and another seed gives other data.
  EXPECT_EQ(one[1].id, "A-s1-r2");
  EXPECT_FALSE(SameBytes(one[0].stream("hand").frames(), one[1].stream("hand").frames()));
  const Dataset other = GenerateSeed002({.subjects = 1, .seed = 2});
  EXPECT_FALSE(SameBytes(other[0].stream("joints").frames(), Noisy()[0].stream("joints").frames()));
}

TEST(Seed002, OptionsOutOfRangeAreRefused) {
  using testing::InvalidArgumentMessage;
  EXPECT_THAT(InvalidArgumentMessage([] { GenerateSeed002({.subjects = 0}); }),
              ::testing::HasSubstr("seed002 subjects: expected 1 to 8, found 0"));
  EXPECT_THAT(InvalidArgumentMessage([] { GenerateSeed002({.subjects = 9}); }),
              ::testing::HasSubstr("seed002 subjects: expected 1 to 8, found 9"));
  EXPECT_THAT(InvalidArgumentMessage([] { GenerateSeed002({.repetitions = 0}); }),
              ::testing::HasSubstr("seed002 repetitions: expected 1 to 100, found 0"));
  EXPECT_THAT(InvalidArgumentMessage([] { GenerateSeed002({.repetitions = 101}); }),
              ::testing::HasSubstr("found 101"));
}

}  // namespace
}  // namespace apprentice::demonstrator
