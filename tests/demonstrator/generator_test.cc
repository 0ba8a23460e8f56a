// SPDX-License-Identifier: Apache-2.0
// Tests of src/demonstrator/generator.cc, scripts.cc and sensors.cc.
#include "apprentice/demonstrator/generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <set>
#include <string>

#include "apprentice/demonstrator/scripts.h"
#include "apprentice/demonstrator/sensors.h"
#include "apprentice/primitives/streams.h"
#include "test_util.h"

namespace apprentice::demonstrator {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const pbd::Catalogue& Catalogue() { return pbd::DefaultCatalogue(); }

const pbd::ObjectSpec& Object(const std::string& name) {
  for (const auto& o : Catalogue().objects) {
    if (o.name == name) return o;
  }
  ADD_FAILURE() << "no object " << name;
  return Catalogue().objects.front();
}

bool SameBytes(const FrameMatrix& a, const FrameMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

void ExpectSameRecording(const GeneratedRecording& a, const GeneratedRecording& b) {
  EXPECT_EQ(a.object, b.object);
  EXPECT_EQ(a.is_process, b.is_process);
  EXPECT_EQ(a.truth, b.truth);
  EXPECT_EQ(a.demonstration.id, b.demonstration.id);
  EXPECT_EQ(a.demonstration.metadata, b.demonstration.metadata);
  ASSERT_EQ(a.demonstration.streams.size(), b.demonstration.streams.size());
  for (size_t s = 0; s < a.demonstration.streams.size(); ++s) {
    EXPECT_EQ(a.demonstration.streams[s].first, b.demonstration.streams[s].first);
    EXPECT_TRUE(SameBytes(a.demonstration.streams[s].second.frames(),
                          b.demonstration.streams[s].second.frames()))
        << a.demonstration.id << " stream " << a.demonstration.streams[s].first;
  }
}

std::vector<GeneratedRecording> OfOperation(const std::vector<GeneratedRecording>& all,
                                            const std::string& code) {
  std::vector<GeneratedRecording> out;
  for (const auto& r : all) {
    if (*r.demonstration.FindMetadata("operation") == code) out.push_back(r);
  }
  return out;
}

// The symbol names of a variable's events.
std::vector<std::string> Symbols(const primitives::PrimitiveStreams& s, const std::string& v) {
  const auto& stream = s.stream(v);
  std::vector<std::string> out;
  for (const auto& e : stream.events) out.push_back(stream.vocabulary.Name(e.symbol));
  return out;
}

primitives::PrimitiveStreams Primitives(const GeneratedRecording& r) {
  // Default thresholds, 0.15 s steps (seed 003 section 3.3).
  return primitives::ExtractPrimitives(r.demonstration, primitives::Thresholds{});
}

bool Has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// The area of the workbench whose disc holds (x, y), or "".
std::string AreaOf(const Eigen::Vector3d& p) {
  for (const auto& a : Catalogue().workbench.areas) {
    if ((p.head<2>() - a.centre).norm() <= a.radius_m) return a.name;
  }
  return "";
}

bool IsArea(const std::string& name) {
  for (const auto& a : Catalogue().workbench.areas) {
    if (a.name == name) return true;
  }
  return false;
}

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t dash = std::min(text.find('-', start), text.size());
    out.push_back(text.substr(start, dash - start));
    start = dash + 1;
  }
  return out;
}

// ---------------------------------------------------------------------------
// Determinism and layout

TEST(GeneratorTest, SameSeedGivesTheSameBytes) {
  const GenerateOptions options{.demos_per_operation = 4,
                                .processes_per_object = 6,
                                .seed = 17,
                                .objects = {"bottle_small", "cutting_pliers"}};
  const auto a = Generate(DefaultConfig(), Catalogue(), options);
  const auto b = Generate(DefaultConfig(), Catalogue(), options);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), size_t{(5 + 3) * 4 + 2 * 6});
  for (size_t i = 0; i < a.size(); ++i) ExpectSameRecording(a[i], b[i]);
  GenerateOptions other = options;
  other.seed = 18;
  const auto c = Generate(DefaultConfig(), Catalogue(), other);
  ASSERT_EQ(c.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_FALSE(SameBytes(a[i].demonstration.stream("tracker").frames(),
                           c[i].demonstration.stream("tracker").frames()))
        << a[i].demonstration.id;
  }
}

TEST(GeneratorTest, OneObjectAloneEqualsTheSameObjectWithinAll) {
  const GenerateOptions all{.demos_per_operation = 2, .processes_per_object = 5, .seed = 5};
  const auto everything = Generate(DefaultConfig(), Catalogue(), all);
  GenerateOptions one = all;
  one.objects = {"hammer_medium"};
  const auto alone = Generate(DefaultConfig(), Catalogue(), one);
  std::vector<GeneratedRecording> within;
  for (const auto& r : everything) {
    if (r.object == "hammer_medium") within.push_back(r);
  }
  ASSERT_EQ(alone.size(), size_t{3 * 2 + 5});
  ASSERT_EQ(within.size(), alone.size());
  for (size_t i = 0; i < alone.size(); ++i) ExpectSameRecording(alone[i], within[i]);
  // The per-object functions give the same recordings, operations first.
  const auto ops =
      GenerateOperationDemonstrations(DefaultConfig(), Catalogue(), Object("hammer_medium"), all);
  const auto procs = GenerateProcesses(DefaultConfig(), Catalogue(), Object("hammer_medium"), all);
  ASSERT_EQ(ops.size() + procs.size(), alone.size());
  for (size_t i = 0; i < ops.size(); ++i) ExpectSameRecording(ops[i], alone[i]);
  for (size_t i = 0; i < procs.size(); ++i) ExpectSameRecording(procs[i], alone[ops.size() + i]);
}

TEST(GeneratorTest, OperationDemonstrationsAreOrderedAndNamed) {
  const auto recs = GenerateOperationDemonstrations(
      DefaultConfig(), Catalogue(), Object("bottle_big"),
      {.demos_per_operation = 6, .processes_per_object = 0, .seed = 2});
  ASSERT_EQ(recs.size(), size_t{5 * 6});
  // 6 demos over 4 subjects: 2, 2, 1, 1 (the first subjects take the rest).
  const std::vector<std::string> expected_ids = {"bottle_big-G-s1-000", "bottle_big-G-s1-001",
                                                 "bottle_big-G-s2-000", "bottle_big-G-s2-001",
                                                 "bottle_big-G-s3-000", "bottle_big-G-s4-000"};
  for (size_t i = 0; i < expected_ids.size(); ++i) {
    EXPECT_EQ(recs[i].demonstration.id, expected_ids[i]);
  }
  EXPECT_EQ(recs[6].demonstration.id, "bottle_big-P-s1-000");
  EXPECT_EQ(recs[29].demonstration.id, "bottle_big-PW-s4-000");
  for (const auto& r : recs) {
    const Demonstration& d = r.demonstration;
    EXPECT_FALSE(r.is_process);
    EXPECT_EQ(r.object, "bottle_big");
    EXPECT_EQ(*d.FindMetadata("object"), "bottle_big");
    EXPECT_EQ(*d.FindMetadata("subject"), d.subject);
    EXPECT_EQ(d.id.substr(0, 11 + d.FindMetadata("operation")->size()),
              "bottle_big-" + *d.FindMetadata("operation"));
    ASSERT_EQ(r.truth.size(), 1u);
    EXPECT_EQ(r.truth[0].operation, *d.FindMetadata("operation"));
    EXPECT_EQ(r.truth[0].location, *d.FindMetadata("locations"));
    EXPECT_EQ(*d.FindMetadata("performed"), r.truth[0].operation);
    EXPECT_TRUE(d.trial.has_value());
  }
  EXPECT_EQ(*recs[1].demonstration.trial, 1);
}

TEST(GeneratorTest, ProcessesComeInRepeatedConfigurations) {
  const auto recs = GenerateProcesses(DefaultConfig(), Catalogue(), Object("bottle_big"),
                                      {.processes_per_object = 10, .seed = 3});
  ASSERT_EQ(recs.size(), 10u);
  // bottle_big has 8 processes (Table 2's 3, then its 5 operations alone);
  // configuration c performs process c mod 8 by subject (c + c / 8) mod 4,
  // five times (GenerateOptions::process_repetitions).
  EXPECT_EQ(recs[0].demonstration.id, "bottle_big-proc-s1-000");
  for (int i = 0; i < 5; ++i) {
    const Demonstration& d = recs[static_cast<size_t>(i)].demonstration;
    EXPECT_EQ(*d.FindMetadata("process"), "G-PW-P");
    EXPECT_EQ(*d.FindMetadata("configuration"), "c000");
    EXPECT_EQ(d.subject, recs[0].demonstration.subject);
    // The same layout in every repetition, different motion.
    EXPECT_EQ(*d.FindMetadata("locations"), *recs[0].demonstration.FindMetadata("locations"));
    if (i > 0) {
      EXPECT_NE(d.stream("glove").frames().rows() ==
                        recs[0].demonstration.stream("glove").frames().rows() &&
                    d.stream("glove").frames() == recs[0].demonstration.stream("glove").frames(),
                true);
    }
  }
  EXPECT_EQ(recs[5].demonstration.id, "bottle_big-proc-s2-005");
  EXPECT_EQ(*recs[5].demonstration.FindMetadata("process"), "G-P");
  EXPECT_EQ(*recs[5].demonstration.FindMetadata("configuration"), "c001");
  for (const auto& r : recs) EXPECT_TRUE(r.is_process);
  // One demonstration per configuration: the processes cycle.
  const auto single =
      GenerateProcesses(DefaultConfig(), Catalogue(), Object("bottle_big"),
                        {.processes_per_object = 9, .process_repetitions = 1, .seed = 3});
  EXPECT_EQ(*single[2].demonstration.FindMetadata("process"), "GT-PT");
  EXPECT_EQ(*single[7].demonstration.FindMetadata("process"), "PW");
  EXPECT_EQ(*single[8].demonstration.FindMetadata("process"), "G-PW-P");
  EXPECT_THROW(GenerateProcesses(DefaultConfig(), Catalogue(), Object("bottle_big"),
                                 {.processes_per_object = 9, .process_repetitions = 0}),
               InvalidArgument);
}

TEST(GeneratorTest, StreamsHoldFiniteSamplesExceptDroppedRows) {
  const auto recs = Generate(DefaultConfig(), Catalogue(),
                             {.demos_per_operation = 2, .processes_per_object = 3, .seed = 9});
  ASSERT_FALSE(recs.empty());
  for (const auto& r : recs) {
    const Demonstration& d = r.demonstration;
    ASSERT_EQ(d.streams.size(), 2u);
    EXPECT_EQ(d.streams[0].first, "glove");
    EXPECT_EQ(d.streams[1].first, "tracker");
    const TimeSeries& glove = d.stream("glove");
    const TimeSeries& tracker = d.stream("tracker");
    EXPECT_EQ(glove.channels(), GloveChannels());
    EXPECT_EQ(tracker.channels(), TrackerChannels());
    EXPECT_EQ(glove.rate_hz(), 30.0);
    EXPECT_EQ(glove.num_frames(), tracker.num_frames());
    // Rests of 0.5-1.5 s at both ends plus at least one operation.
    EXPECT_GT(glove.duration(), 2.0) << d.id;
    for (const TimeSeries* s : {&glove, &tracker}) {
      const FrameMatrix& f = s->frames();
      for (Eigen::Index t = 0; t < f.rows(); ++t) {
        const bool dropped = std::isnan(f(t, 0));
        for (Eigen::Index c = 0; c < f.cols(); ++c) {
          ASSERT_EQ(std::isnan(f(t, c)), dropped) << d.id << " frame " << t << " column " << c;
          if (!dropped) {
            ASSERT_TRUE(std::isfinite(f(t, c))) << d.id;
          }
        }
      }
    }
    // Quaternions: unit, continuous in sign; pressures 0 or within the
    // sensor's range; flexion readings near the physical range.
    const FrameMatrix& g = glove.frames();
    Eigen::Vector4d previous = Eigen::Vector4d::Zero();
    for (Eigen::Index t = 0; t < g.rows(); ++t) {
      if (std::isnan(g(t, 0))) continue;
      const Eigen::Vector4d q(g(t, 10), g(t, 11), g(t, 12), g(t, 13));
      EXPECT_NEAR(q.norm(), 1.0, 1e-12);
      if (previous.norm() > 0) {
        EXPECT_GE(q.dot(previous), 0.0) << d.id << " frame " << t;
      }
      previous = q;
      for (Eigen::Index i = 0; i < 5; ++i) {
        EXPECT_GT(g(t, i), -15.0);
        EXPECT_LT(g(t, i), 130.0);
        const double p = g(t, 5 + i);
        EXPECT_TRUE(p == 0.0 || (p >= 0.98 && p <= 98.1)) << p;
      }
    }
    // Positions on or above the bench, within reach of it.
    const FrameMatrix& x = tracker.frames();
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (std::isnan(x(t, 0))) continue;
      EXPECT_GT(x(t, 2), 0.0) << d.id;
      EXPECT_LT(x(t, 2), 0.6) << d.id;
      EXPECT_GT(x(t, 0), -0.2) << d.id;
      EXPECT_LT(x(t, 0), 1.4) << d.id;
    }
  }
}

TEST(GeneratorTest, DroppedFrameRateMatchesTheConfig) {
  const DemonstratorConfig config = DefaultConfig();
  const auto recs = Generate(config, Catalogue(),
                             {.demos_per_operation = 4, .processes_per_object = 4, .seed = 21});
  int64_t frames = 0, glove = 0, tracker = 0;
  for (const auto& r : recs) {
    const FrameMatrix& g = r.demonstration.stream("glove").frames();
    const FrameMatrix& x = r.demonstration.stream("tracker").frames();
    frames += g.rows();
    for (Eigen::Index t = 0; t < g.rows(); ++t) {
      glove += std::isnan(g(t, 0));
      tracker += std::isnan(x(t, 0));
    }
  }
  // A two-state chain's dropped fraction over n frames has variance
  // p(1-p)/n * (1+rho)/(1-rho), rho = 1 - p_in - p_out its lag-1 correlation.
  auto tolerance = [&](const DropoutConfig& d) {
    const double p_out = 1.0 / d.burst_frames;
    const double p_in = d.rate * p_out / (1.0 - d.rate);
    const double rho = 1.0 - p_in - p_out;
    return 5.0 *
           std::sqrt(d.rate * (1 - d.rate) / static_cast<double>(frames) * (1 + rho) / (1 - rho));
  };
  EXPECT_NEAR(static_cast<double>(glove) / static_cast<double>(frames),
              config.sensors.glove_dropout.rate, tolerance(config.sensors.glove_dropout));
  EXPECT_NEAR(static_cast<double>(tracker) / static_cast<double>(frames),
              config.sensors.tracker_dropout.rate, tolerance(config.sensors.tracker_dropout));
}

TEST(GeneratorTest, VersionOneRecordingsArePinned) {
  // Version 1 pins the recordings too, not only the numbers: a change to the
  // scripts, the sensors or the random streams that alters what version 1
  // generates needs a new version. Pinned for one process of each kind of
  // motion: frame count, truth times and the channel means (to 1e-9, which
  // absorbs floating-point contraction differences between compilers).
  const auto recs = GenerateProcesses(DefaultConfig(), Catalogue(), Object("bottle_big"),
                                      {.processes_per_object = 1, .seed = 1});
  ASSERT_EQ(recs.size(), 1u);
  const GeneratedRecording& r = recs[0];
  EXPECT_EQ(*r.demonstration.FindMetadata("performed"), "G-PW-P");
  EXPECT_EQ(*r.demonstration.FindMetadata("performed_locations"), "L4-L1-L4");
  EXPECT_EQ(r.demonstration.primary_stream().num_frames(), 402);
  ASSERT_EQ(r.truth.size(), 3u);
  EXPECT_NEAR(r.truth[0].start_s, 1.3629655915901155, 1e-9);
  EXPECT_NEAR(r.truth[1].start_s, 4.540392883421899, 1e-9);
  EXPECT_NEAR(r.truth[2].start_s, 9.4276723951553763, 1e-9);
  EXPECT_NEAR(r.truth[2].end_s, 12.714964719928242, 1e-9);
  auto mean = [](const FrameMatrix& m, Eigen::Index c) {
    double sum = 0;
    int64_t n = 0;
    for (Eigen::Index t = 0; t < m.rows(); ++t) {
      if (std::isnan(m(t, c))) continue;
      sum += m(t, c);
      ++n;
    }
    return sum / static_cast<double>(n);
  };
  const FrameMatrix& g = r.demonstration.stream("glove").frames();
  const FrameMatrix& x = r.demonstration.stream("tracker").frames();
  EXPECT_NEAR(mean(g, 2), 35.486886256769701, 1e-9);    // bend_middle
  EXPECT_NEAR(mean(g, 5), 6.3011360287012561, 1e-9);    // press_thumb
  EXPECT_NEAR(mean(g, 11), 0.36880264172609195, 1e-9);  // quat_x
  EXPECT_NEAR(mean(x, 0), 0.68715898290900801, 1e-9);
  EXPECT_NEAR(mean(x, 1), 0.21307808209792706, 1e-9);
  EXPECT_NEAR(mean(x, 2), 0.22172869371644569, 1e-9);
}

// ---------------------------------------------------------------------------
// Ground truth

void ExpectTiling(const GeneratedRecording& r) {
  const double duration = r.demonstration.primary_stream().duration();
  ASSERT_FALSE(r.truth.empty());
  // The first operation starts after the initial rest, the last ends before
  // the final rest; in between the segments tile without gaps.
  EXPECT_GE(r.truth.front().start_s, DefaultConfig().timing.rest_s.min - 1e-9)
      << r.demonstration.id;
  EXPECT_LE(r.truth.back().end_s, duration - DefaultConfig().timing.rest_s.min + 1e-9);
  for (size_t i = 0; i < r.truth.size(); ++i) {
    EXPECT_LT(r.truth[i].start_s, r.truth[i].end_s);
    if (i > 0) {
      EXPECT_EQ(r.truth[i].start_s, r.truth[i - 1].end_s) << r.demonstration.id;
    }
    EXPECT_TRUE(IsArea(r.truth[i].location)) << r.truth[i].location;
  }
}

TEST(GeneratorTest, TruthSegmentsTileEveryProcess) {
  for (const char* object : {"bottle_big", "screwdriver", "taping_gun"}) {
    const auto recs = GenerateProcesses(DefaultConfig(), Catalogue(), Object(object),
                                        {.processes_per_object = 24, .seed = 4});
    for (const auto& r : recs) {
      ExpectTiling(r);
      // The intended process is a subsequence of what was performed.
      const std::vector<std::string> intended = Split(*r.demonstration.FindMetadata("process"));
      size_t j = 0;
      for (const auto& s : r.truth) {
        if (j < intended.size() && s.operation == intended[j]) ++j;
      }
      EXPECT_EQ(j, intended.size())
          << r.demonstration.id << " performed " << *r.demonstration.FindMetadata("performed");
    }
  }
}

TEST(GeneratorTest, DisturbancesAreReflectedInTheTruth) {
  DemonstratorConfig config = DefaultConfig();
  config.disturbances.regrasp_probability = 1.0;
  config.disturbances.superfluous_probability = 1.0;
  const auto recs =
      GenerateProcesses(config, Catalogue(), Object("bottle_big"),
                        {.processes_per_object = 8, .process_repetitions = 1, .seed = 6});
  // G-PW-P: G, its regrasp, a set-down elsewhere and a new grasp there, PW, P.
  const GeneratedRecording& pour = recs[0];
  ExpectTiling(pour);
  EXPECT_EQ(*pour.demonstration.FindMetadata("process"), "G-PW-P");
  EXPECT_EQ(*pour.demonstration.FindMetadata("performed"), "G-G-P-G-PW-P");
  const auto& t = pour.truth;
  EXPECT_EQ(t[1].location, t[0].location);  // the regrasp happens where the grasp did
  EXPECT_NE(t[2].location, t[0].location);  // set down on another area
  EXPECT_EQ(t[3].location, t[2].location);  // and taken there again
  // GT-PT: the top-grasp analogues.
  EXPECT_EQ(*recs[2].demonstration.FindMetadata("performed"), "GT-GT-PT-GT-PT");
  // A lone G gets its regrasp but no set-down (nothing follows it).
  EXPECT_EQ(*recs[3].demonstration.FindMetadata("performed"), "G-G");
  // Isolated operation demonstrations are never disturbed.
  for (const auto& r : GenerateOperationDemonstrations(config, Catalogue(), Object("bottle_big"),
                                                       {.demos_per_operation = 4, .seed = 6})) {
    EXPECT_EQ(r.truth.size(), 1u);
  }
  // Without disturbances the performed process is the intended one.
  config.disturbances.regrasp_probability = 0.0;
  config.disturbances.superfluous_probability = 0.0;
  for (const auto& r : GenerateProcesses(config, Catalogue(), Object("screwdriver"),
                                         {.processes_per_object = 8, .seed = 6})) {
    EXPECT_EQ(*r.demonstration.FindMetadata("performed"), *r.demonstration.FindMetadata("process"));
    // SS after SL turns the same screw.
    if (*r.demonstration.FindMetadata("process") == "G-SL-SS-P") {
      EXPECT_EQ(r.truth[1].location, r.truth[2].location);
    }
  }
}

// ---------------------------------------------------------------------------
// Physics and placement

// The tracker position at frame t (NaN-free rows only).
Eigen::Vector3d Wrist(const GeneratedRecording& r, Eigen::Index t) {
  const FrameMatrix& x = r.demonstration.stream("tracker").frames();
  return {x(t, 0), x(t, 1), x(t, 2)};
}

double PressureSum(const FrameMatrix& g, Eigen::Index t) {
  double s = 0;
  for (Eigen::Index i = 0; i < 5; ++i) s += g(t, 5 + i);
  return s;
}

TEST(GeneratorTest, WristPlusCalibrationFindsTheLocation) {
  // Seed 003 section 3.3: while acting, wrist + calibration*length is the actuation
  // point, inside the operation's area.
  for (const char* name : {"bottle_big", "hammer_big", "taping_gun"}) {
    const pbd::ObjectSpec& object = Object(name);
    const auto recs = GenerateOperationDemonstrations(DefaultConfig(), Catalogue(), object,
                                                      {.demos_per_operation = 8, .seed = 8});
    const Eigen::Vector3d g = ActuationOffset(object, "G");
    for (const auto& r : OfOperation(recs, "G")) {
      // The first frame with fingertip force: the fingers reach the object,
      // the hand is at its grasp pose.
      const FrameMatrix& glove = r.demonstration.stream("glove").frames();
      Eigen::Index contact = -1;
      for (Eigen::Index t = 0; t < glove.rows() && contact < 0; ++t) {
        if (!std::isnan(glove(t, 0)) && PressureSum(glove, t) > 0 &&
            !std::isnan(r.demonstration.stream("tracker").frames()(t, 0))) {
          contact = t;
        }
      }
      ASSERT_GE(contact, 0) << r.demonstration.id;
      EXPECT_EQ(AreaOf(Wrist(r, contact) + g), r.truth[0].location) << r.demonstration.id;
    }
    for (const auto& r : OfOperation(recs, "P")) {
      // The last frame with fingertip force: the object is on the bench.
      const FrameMatrix& glove = r.demonstration.stream("glove").frames();
      Eigen::Index release = -1;
      for (Eigen::Index t = glove.rows() - 1; t >= 0 && release < 0; --t) {
        if (!std::isnan(glove(t, 0)) && PressureSum(glove, t) > 0 &&
            !std::isnan(r.demonstration.stream("tracker").frames()(t, 0))) {
          release = t;
        }
      }
      ASSERT_GE(release, 0) << r.demonstration.id;
      EXPECT_EQ(AreaOf(Wrist(r, release) + ActuationOffset(object, "P")), r.truth[0].location)
          << r.demonstration.id;
    }
  }
}

// The wrist's peak speed: central differences over +/-2 frames (a 0.13 s
// window, which averages the tracker's jitter down to ~ 0.003 m/s).
double PeakSpeed(const GeneratedRecording& r) {
  const FrameMatrix& x = r.demonstration.stream("tracker").frames();
  const double dt = 1.0 / 30.0;
  double peak = 0;
  for (Eigen::Index t = 2; t + 2 < x.rows(); ++t) {
    if (std::isnan(x(t - 2, 0)) || std::isnan(x(t + 2, 0))) continue;
    peak = std::max(peak, (Wrist(r, t + 2) - Wrist(r, t - 2)).norm() / (4 * dt));
  }
  return peak;
}

TEST(GeneratorTest, ReachSpeedsAreThoseOfPeople) {
  // Reaches peak between 0.3 and 1 m/s (minimum jerk, capped at 0.95 m/s
  // after every scaling); a G reach from the rest pose covers >= 0.2 m.
  for (const char* name : {"bottle_big", "screwdriver", "cutting_pliers"}) {
    const auto recs = GenerateOperationDemonstrations(DefaultConfig(), Catalogue(), Object(name),
                                                      {.demos_per_operation = 8, .seed = 14});
    for (const auto& r : OfOperation(recs, "G")) {
      EXPECT_GE(PeakSpeed(r), 0.3) << r.demonstration.id;
      EXPECT_LE(PeakSpeed(r), 1.0) << r.demonstration.id;
    }
    for (const auto& r : OfOperation(recs, "P")) EXPECT_LE(PeakSpeed(r), 1.0) << r.demonstration.id;
  }
}

TEST(GeneratorTest, IsolatedDemonstrationsStartInTheUsualState) {
  const auto recs = GenerateOperationDemonstrations(
      DefaultConfig(), Catalogue(), Object("bottle_small"), {.demos_per_operation = 4, .seed = 12});
  for (const auto& r : recs) {
    const FrameMatrix& g = r.demonstration.stream("glove").frames();
    const std::string& op = *r.demonstration.FindMetadata("operation");
    // The first glove frame that was not dropped.
    Eigen::Index first = 0;
    while (std::isnan(g(first, 0))) ++first;
    const bool holding = PressureSum(g, first) > 0;
    EXPECT_EQ(holding, !IsGrasp(op)) << r.demonstration.id;
    // A still hand during the initial rest (>= 0.5 s): under 1 cm of travel
    // in its first 0.4 s.
    const FrameMatrix& x = r.demonstration.stream("tracker").frames();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (Eigen::Index t = 0; t < 12; ++t) {
      if (std::isnan(x(t, 0))) continue;
      lo = lo.cwiseMin(Wrist(r, t));
      hi = hi.cwiseMax(Wrist(r, t));
    }
    EXPECT_LT((hi - lo).maxCoeff(), 0.01) << r.demonstration.id;
  }
}

// ---------------------------------------------------------------------------
// What the discretisers see (seed 003 section 4's similarities must exist)

class SignatureTest : public ::testing::Test {
 protected:
  static std::vector<GeneratedRecording> Demos(const std::string& object) {
    return GenerateOperationDemonstrations(DefaultConfig(), Catalogue(), Object(object),
                                           {.demos_per_operation = 8, .seed = 31});
  }
};

TEST_F(SignatureTest, GraspClosesIntoContactAndPlaceOpensOutOfIt) {
  for (const char* object : {"bottle_big", "hammer_medium", "cutting_pliers"}) {
    const auto recs = Demos(object);
    for (const auto& r : OfOperation(recs, "G")) {
      const auto s = Primitives(r);
      EXPECT_TRUE(Has(Symbols(s, "hand_gesture"), "closing")) << r.demonstration.id;
      const auto contact = Symbols(s, "hand_contact");
      EXPECT_EQ(contact.front(), "none") << r.demonstration.id;
      EXPECT_EQ(contact.back(), "contact") << r.demonstration.id;
    }
    for (const auto& r : OfOperation(recs, "P")) {
      const auto s = Primitives(r);
      EXPECT_TRUE(Has(Symbols(s, "hand_gesture"), "opening")) << r.demonstration.id;
      const auto contact = Symbols(s, "hand_contact");
      EXPECT_EQ(contact.front(), "contact") << r.demonstration.id;
      EXPECT_EQ(contact.back(), "none") << r.demonstration.id;
    }
  }
}

int CountWith(const std::vector<std::string>& symbols, const std::string& part) {
  return static_cast<int>(std::count_if(symbols.begin(), symbols.end(), [&](const std::string& s) {
    return s.find(part) != std::string::npos;
  }));
}

TEST_F(SignatureTest, PourRollsTheWrist) {
  for (const auto& r : OfOperation(Demos("bottle_big"), "PW")) {
    const auto s = Primitives(r);
    const auto rotation = Symbols(s, "hand_rotation");
    EXPECT_GE(CountWith(rotation, "-roll"), 1) << r.demonstration.id;  // pronation
    EXPECT_GE(CountWith(rotation, "+roll"), 1) << r.demonstration.id;  // and back
    // Thumb up, then the palm turns down while pouring, then back.
    const auto orientation = Symbols(s, "hand_orientation");
    EXPECT_EQ(orientation.front(), "+pitch");
    EXPECT_TRUE(Has(orientation, "+yaw")) << r.demonstration.id;
    EXPECT_EQ(orientation.back(), "+pitch");
  }
}

// The z directions of a demonstration's hand motion, repeats merged.
std::vector<std::string> ZMoves(const primitives::PrimitiveStreams& s) {
  std::vector<std::string> out;
  for (const auto& sym : Symbols(s, "demo_short")) {
    if (sym != "none" && (out.empty() || out.back() != sym)) out.push_back(sym);
  }
  return out;
}

TEST_F(SignatureTest, GraspTopAndPlaceTopMoveAlikeButTheHandDoesTheOpposite) {
  // Seed 003 section 4.1: PT is confused with GT, "the same motion pattern, the only
  // difference between them the hand opening or closing".
  const auto recs = Demos("bottle_big");
  for (const char* code : {"GT", "PT"}) {
    for (const auto& r : OfOperation(recs, code)) {
      const auto s = Primitives(r);
      const auto z = ZMoves(s);
      // Both end by descending onto the bottle and rising again.
      ASSERT_GE(z.size(), 2u) << r.demonstration.id;
      EXPECT_EQ(z[z.size() - 2], "-z") << r.demonstration.id;
      EXPECT_EQ(z.back(), "+z") << r.demonstration.id;
      // Palm down throughout the action.
      EXPECT_EQ(Symbols(s, "hand_orientation").back(), "+yaw") << r.demonstration.id;
      // GT closes after its last opening (the pre-shape); PT opens, and does
      // not close again.
      const auto gesture = Symbols(s, "hand_gesture");
      const auto last = [&](const std::string& g) {
        const auto it = std::find(gesture.rbegin(), gesture.rend(), g);
        return it == gesture.rend() ? -1 : static_cast<int>(gesture.rend() - it);
      };
      if (std::string(code) == "GT") {
        EXPECT_GT(last("closing"), last("opening")) << r.demonstration.id;
      } else {
        EXPECT_GT(last("opening"), last("closing")) << r.demonstration.id;
      }
      // Contact: GT gains it, PT loses it.
      const auto contact = Symbols(s, "hand_contact");
      EXPECT_EQ(contact.back(), std::string(code) == "GT" ? "contact" : "none")
          << r.demonstration.id;
    }
  }
}

TEST_F(SignatureTest, ScrewLightMovesFingersScrewStrongTurnsTheWrist) {
  const auto recs = Demos("screwdriver");
  int bending_changes = 0, light = 0;
  for (const auto& r : OfOperation(recs, "SL")) {
    const auto s = Primitives(r);
    // The wrist orientation is constant: no rotation primitive at all (the
    // approach keeps the carrying orientation) and one orientation symbol.
    EXPECT_LE(Symbols(s, "hand_rotation").size(), 2u) << r.demonstration.id;
    EXPECT_EQ(Symbols(s, "hand_orientation").size(), 1u) << r.demonstration.id;
    bending_changes += static_cast<int>(Symbols(s, "finger_bending").size()) - 1;
    ++light;
  }
  // The fingers' rolling crosses the bending levels (how often depends on
  // the hand: on average at least twice per demonstration).
  EXPECT_GE(bending_changes, 2 * light);
  for (const auto& r : OfOperation(recs, "SS")) {
    const auto s = Primitives(r);
    const auto rotation = Symbols(s, "hand_rotation");
    EXPECT_GE(CountWith(rotation, "+roll"), 2) << r.demonstration.id;
    EXPECT_GE(CountWith(rotation, "-roll"), 2) << r.demonstration.id;
    // Rolled +/-40-70 deg, the thumb leaves the vertical: the orientation changes.
    EXPECT_GE(Symbols(s, "hand_orientation").size(), 3u) << r.demonstration.id;
  }
}

TEST_F(SignatureTest, HammerStrikesDownFastAndSqueezes) {
  for (const auto& r : OfOperation(Demos("hammer_big"), "H")) {
    const auto s = Primitives(r);
    // 3-6 strikes: repeated descents, at least one seen as fast (a 0.13 s
    // downswing of 8-14 cm moves > 5 cm within one 0.15 s step when a step
    // straddles it).
    EXPECT_GE(CountWith(Symbols(s, "hand_xyz"), "-z_fast"), 1) << r.demonstration.id;
    const auto z = ZMoves(s);
    EXPECT_GE(std::count(z.begin(), z.end(), "-z"), 3) << r.demonstration.id;
    // Impact spikes: the thumb's force right after an impact is at least
    // (1.4 + 3*e^(-33 ms / 50 ms)) / 1.4 ~ 2.1 times its aiming grip (one
    // 30 Hz frame after the impact at worst); compare the peak with the
    // median force while holding.
    const FrameMatrix& g = r.demonstration.stream("glove").frames();
    std::vector<double> held;
    for (Eigen::Index t = 0; t < g.rows(); ++t) {
      if (!std::isnan(g(t, 0)) && g(t, 5) > 0) held.push_back(g(t, 5));
    }
    ASSERT_FALSE(held.empty());
    std::sort(held.begin(), held.end());
    EXPECT_GT(held.back(), 1.5 * held[held.size() / 2]) << r.demonstration.id;
  }
}

// ---------------------------------------------------------------------------
// Sensors

std::vector<HandState> Still(size_t frames, const HandState& state) {
  return std::vector<HandState>(frames, state);
}

SensorConfig Quiet() {
  SensorConfig s;
  s.flex = {
      .noise_deg = 0, .gain_sd = 0, .offset_sd_deg = 0, .drift_sd_deg = 0, .drift_time_s = 20};
  s.pressure.noise_n = 0;
  s.pressure.noise_fraction = 0;
  s.imu = {
      .noise_deg = 0, .noise_time_s = 0.1, .alignment_sd_deg = 0, .yaw_drift_sd_deg_per_min = 0};
  s.tracker = {.jitter_mm = 0, .bias_sd_mm = 0, .wander_mm = 0, .wander_time_s = 2};
  s.glove_dropout.rate = 0;
  s.tracker_dropout.rate = 0;
  return s;
}

struct Moments {
  double mean = 0, sd = 0;
};
Moments ColumnMoments(const FrameMatrix& m, Eigen::Index c) {
  const double n = static_cast<double>(m.rows());
  const double mean = m.col(c).sum() / n;
  const double var = (m.col(c).array() - mean).square().sum() / (n - 1);
  return {mean, std::sqrt(var)};
}

TEST(SensorTest, FlexNoiseMatchesTheConfig) {
  SensorConfig s = Quiet();
  s.flex.noise_deg = 0.8;
  HandState h;
  h.flexion = {10, 20, 40, 60, 80};
  const size_t n = 20000;
  Rng rng(1);
  const SensorFrames f = MeasureHand(Still(n, h), 30.0, s, rng);
  // Mean within 5 standard errors; the sample sd within 5 of its standard
  // errors, sigma/sqrt(2n).
  for (Eigen::Index i = 0; i < 5; ++i) {
    const Moments m = ColumnMoments(f.glove, i);
    EXPECT_NEAR(m.mean, h.flexion[static_cast<size_t>(i)], 5 * 0.8 / std::sqrt(n));
    EXPECT_NEAR(m.sd, 0.8, 5 * 0.8 / std::sqrt(2.0 * n));
  }
  // Gains and offsets vary between recordings with the configured sd: one
  // two-frame recording (0 deg then 100 deg) per draw, 2000 draws.
  SensorConfig g = Quiet();
  g.flex.gain_sd = 0.03;
  g.flex.offset_sd_deg = 1.5;
  std::vector<HandState> two(2);
  two[1].flexion.fill(100);
  std::vector<double> gains, offsets;
  for (int k = 0; k < 2000; ++k) {
    Rng r(100 + static_cast<uint64_t>(k));
    const SensorFrames m = MeasureHand(two, 30.0, g, r);
    offsets.push_back(m.glove(0, 0));
    gains.push_back((m.glove(1, 0) - m.glove(0, 0)) / 100.0);
  }
  auto sd = [](const std::vector<double>& v, double mean) {
    double s2 = 0;
    for (double x : v) s2 += (x - mean) * (x - mean);
    return std::sqrt(s2 / static_cast<double>(v.size()));
  };
  EXPECT_NEAR(sd(gains, 1.0), 0.03, 5 * 0.03 / std::sqrt(4000.0));
  EXPECT_NEAR(sd(offsets, 0.0), 1.5, 5 * 1.5 / std::sqrt(4000.0));
}

TEST(SensorTest, PressureHasTheCaptoGloveRangeAndCrosstalk) {
  SensorConfig s = DefaultConfig().sensors;
  s.glove_dropout.rate = 0;
  s.pressure.bend_crosstalk_n_per_deg = 0;
  s.pressure.neighbour_crosstalk = 0;
  HandState h;
  h.pressure = {10, 0.3, 150, 0, 0};  // a held force, a touch below 100 g, beyond 10 kg
  const size_t n = 20000;
  Rng rng(2);
  const SensorFrames f = MeasureHand(Still(n, h), 30.0, s, rng);
  // Noise sd 0.1 N + 3 % of the force: 0.4 N at 10 N.
  const Moments m = ColumnMoments(f.glove, 5);
  EXPECT_NEAR(m.mean, 10.0, 5 * 0.4 / std::sqrt(n));
  EXPECT_NEAR(m.sd, 0.4, 5 * 0.4 / std::sqrt(2.0 * n));
  for (Eigen::Index t = 0; t < f.glove.rows(); ++t) {
    EXPECT_EQ(f.glove(t, 6), 0.0);   // 0.3 N (+ 5.8 sd) is under the floor
    EXPECT_EQ(f.glove(t, 7), 98.1);  // saturated
    EXPECT_EQ(f.glove(t, 8), 0.0);
  }
  // Crosstalk, noise-free and without the floor: the thumb sees 5 % of the
  // index's 20 N; the ring sees 0.004 N per degree of its own bending.
  SensorConfig c = Quiet();
  c.pressure.floor_n = 0;
  HandState x;
  x.pressure = {0, 20, 0, 0, 0};
  x.flexion = {0, 0, 0, 50, 0};
  Rng r(3);
  const SensorFrames k = MeasureHand(Still(3, x), 30.0, c, r);
  EXPECT_DOUBLE_EQ(k.glove(0, 5), 0.05 * 20);
  EXPECT_DOUBLE_EQ(k.glove(0, 7), 0.05 * 20);  // the middle finger is a neighbour too
  EXPECT_DOUBLE_EQ(k.glove(0, 8), 0.004 * 50);
}

TEST(SensorTest, ImuNoiseHasTheConfiguredAngle) {
  SensorConfig s = Quiet();
  s.imu.noise_deg = 1.0;
  HandState h;
  h.orientation = FromRpyDeg({90, 0, 90});
  const size_t n = 30000;
  Rng rng(4);
  const SensorFrames f = MeasureHand(Still(n, h), 30.0, s, rng);
  double sum2 = 0;
  for (Eigen::Index t = 0; t < f.glove.rows(); ++t) {
    const Eigen::Quaterniond q(f.glove(t, 10), f.glove(t, 11), f.glove(t, 12), f.glove(t, 13));
    const double a = q.angularDistance(h.orientation);
    sum2 += a * a;
  }
  // RMS angle sigma = 1 deg. The noise is correlated (tau = 0.1 s, a = e^(-1/3) per
  // frame), which cuts the effective sample to n(1 - a^2)/(1 + a^2) ~ 0.32 n;
  // the RMS then has a relative sd of about 1/sqrt(2 * 0.32 n) ~ 0.7 %.
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)) / kDeg, 1.0, 0.05);
}

TEST(SensorTest, ImuHeadingDriftsAtTheConfiguredRate) {
  SensorConfig s = Quiet();
  s.imu.yaw_drift_sd_deg_per_min = 1.0;
  // One minute at 1 Hz; the heading error after 60 s is the drift rate x 1 min.
  std::vector<HandState> minute(61);
  std::vector<double> drift;
  for (int k = 0; k < 1500; ++k) {
    Rng rng(1000 + static_cast<uint64_t>(k));
    const SensorFrames f = MeasureHand(minute, 1.0, s, rng);
    const Eigen::Quaterniond q(f.glove(60, 10), f.glove(60, 11), f.glove(60, 12), f.glove(60, 13));
    const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
    drift.push_back(std::atan2(x.y(), x.x()) / kDeg);
  }
  double s2 = 0;
  for (double d : drift) s2 += d * d;
  EXPECT_NEAR(std::sqrt(s2 / static_cast<double>(drift.size())), 1.0, 5 / std::sqrt(3000.0));
}

TEST(SensorTest, TrackerJitterAndBiasMatchTheConfig) {
  SensorConfig s = Quiet();
  s.tracker.jitter_mm = 0.3;
  HandState h;
  h.position = {0.4, 0.2, 0.1};
  const size_t n = 20000;
  Rng rng(5);
  const SensorFrames f = MeasureHand(Still(n, h), 30.0, s, rng);
  for (Eigen::Index k = 0; k < 3; ++k) {
    const Moments m = ColumnMoments(f.tracker, k);
    EXPECT_NEAR(m.mean, h.position(k), 5 * 0.3e-3 / std::sqrt(n));
    EXPECT_NEAR(m.sd, 0.3e-3, 5 * 0.3e-3 / std::sqrt(2.0 * n));
  }
  SensorConfig b = Quiet();
  b.tracker.bias_sd_mm = 1.2;
  std::vector<double> bias;
  for (int k = 0; k < 2000; ++k) {
    Rng r(5000 + static_cast<uint64_t>(k));
    bias.push_back((MeasureHand(Still(1, h), 30.0, b, r).tracker(0, 0) - h.position.x()) * 1e3);
  }
  double s2 = 0;
  for (double v : bias) s2 += v * v;
  EXPECT_NEAR(std::sqrt(s2 / 2000.0), 1.2, 5 * 1.2 / std::sqrt(4000.0));
}

TEST(SensorTest, QuaternionSignsStayContinuous) {
  // Two full turns about z: the true quaternion passes through -q.
  std::vector<HandState> turn(400);
  for (size_t f = 0; f < turn.size(); ++f) {
    const double angle = 4.0 * std::numbers::pi * static_cast<double>(f) / 399.0;
    turn[f].orientation = AxisAngle(Eigen::Vector3d::UnitZ(), angle);
    if (f % 2 == 1) turn[f].orientation.coeffs() *= -1.0;  // either sign in, one out
  }
  Rng rng(6);
  const SensorFrames f = MeasureHand(turn, 30.0, DefaultConfig().sensors, rng);
  Eigen::Vector4d previous = Eigen::Vector4d::Zero();
  for (Eigen::Index t = 0; t < f.glove.rows(); ++t) {
    if (std::isnan(f.glove(t, 10))) continue;
    const Eigen::Vector4d q = f.glove.row(t).segment<4>(10).transpose();
    if (previous.norm() == 0) {
      EXPECT_GE(q(0), 0.0);
    } else {
      EXPECT_GT(q.dot(previous), 0.9);
    }
    previous = q;
  }
  APPRENTICE_EXPECT_THROW_WITH(MeasureHand(turn, 0.0, DefaultConfig().sensors, rng),
                               InvalidArgument, "rate");
}

TEST(SensorTest, DropMaskHasTheRateAndTheBurstLength) {
  const DropoutConfig d{.rate = 0.02, .burst_frames = 4.0};
  Rng rng(7);
  const int64_t n = 1000000;
  const std::vector<bool> mask = DropMask(n, d, rng);
  int64_t dropped = 0, bursts = 0;
  for (size_t f = 0; f < mask.size(); ++f) {
    dropped += mask[f];
    bursts += mask[f] && (f == 0 || !mask[f - 1]);
  }
  // See DroppedFrameRateMatchesTheConfig for the variance; burst lengths
  // are geometric with mean 4 and variance (1 - p)/p^2 = 12.
  const double p_out = 0.25, p_in = 0.02 * p_out / 0.98, rho = 1 - p_in - p_out;
  EXPECT_NEAR(static_cast<double>(dropped) / n, 0.02,
              5 * std::sqrt(0.02 * 0.98 / n * (1 + rho) / (1 - rho)));
  EXPECT_NEAR(static_cast<double>(dropped) / static_cast<double>(bursts), 4.0,
              5 * std::sqrt(12.0 / static_cast<double>(bursts)));
  Rng quiet(8);
  for (bool b : DropMask(1000, {.rate = 0.0, .burst_frames = 3}, quiet)) EXPECT_FALSE(b);
}

// ---------------------------------------------------------------------------
// Invalid input

TEST(GeneratorTest, RejectsInvalidOptionsAndObjects) {
  const DemonstratorConfig config = DefaultConfig();
  const pbd::ObjectSpec& bottle = Object("bottle_big");
  APPRENTICE_EXPECT_THROW_WITH(
      GenerateOperationDemonstrations(config, Catalogue(), bottle, {.subjects = 5}),
      InvalidArgument, "expected 1 to 4");
  APPRENTICE_EXPECT_THROW_WITH(GenerateProcesses(config, Catalogue(), bottle, {.subjects = 0}),
                               InvalidArgument, "subjects");
  APPRENTICE_EXPECT_THROW_WITH(
      GenerateProcesses(config, Catalogue(), bottle, {.processes_per_object = -1}), InvalidArgument,
      "processes_per_object");
  APPRENTICE_EXPECT_THROW_WITH(Generate(config, Catalogue(), {.objects = {"anvil"}}),
                               InvalidArgument, "no object \"anvil\"");
  pbd::ObjectSpec strange = bottle;
  strange.name = "bottle_big";
  strange.operations.push_back({.code = "K", .name = "knock"});
  APPRENTICE_EXPECT_THROW_WITH(
      GenerateOperationDemonstrations(config, Catalogue(), strange, {.demos_per_operation = 1}),
      InvalidArgument, "operation \"K\" has no motion script");
  pbd::ObjectSpec unknown = bottle;
  unknown.name = "vase";
  APPRENTICE_EXPECT_THROW_WITH(
      GenerateOperationDemonstrations(config, Catalogue(), unknown, {.demos_per_operation = 1}),
      InvalidArgument, "no object profile \"vase\"");
  pbd::ObjectSpec bad_process = bottle;
  bad_process.processes.push_back({"G", "SS"});
  APPRENTICE_EXPECT_THROW_WITH(GenerateProcesses(config, Catalogue(), bad_process, {}),
                               InvalidArgument, "names operation \"SS\"");
  DemonstratorConfig broken = config;
  broken.sensors.flex.noise_deg = -1;
  APPRENTICE_EXPECT_THROW_WITH(GenerateProcesses(broken, Catalogue(), bottle, {}), InvalidArgument,
                               "sensors.flex.noise_deg");
  pbd::Catalogue empty = Catalogue();
  empty.workbench.areas.clear();
  APPRENTICE_EXPECT_THROW_WITH(GenerateProcesses(config, empty, bottle, {}), InvalidArgument,
                               "location areas");
}

}  // namespace
}  // namespace apprentice::demonstrator
