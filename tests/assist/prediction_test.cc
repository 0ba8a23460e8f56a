// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/prediction.cc: the window HMM's sizes, joins and time
// axis for each policy and missing neighbour; prediction of a deterministic
// periodic path (a circle cut into three arcs, the three primitives), at the
// model's pace, slowed down and sped up, with and without noise, and with
// primitives trained by EncodePrimitive; streaming equal to batch; and the
// validation of models, options and frames.
#include "apprentice/assist/prediction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr int kStates = 15;
constexpr int kArcFrames = 60;           // One primitive: a third of the circle.
constexpr int kPeriod = 3 * kArcFrames;  // 9 s at 20 Hz.
constexpr double kHorizon = 6.0;         // 0.3 s at 20 Hz.

// The periodic path at (fractional) frame t: a unit circle, plus for D > 2
// further dimensions as harmonics of the same phase.
Eigen::VectorXd PathAt(double t, int dimensions) {
  const double phase = 2.0 * std::numbers::pi * t / kPeriod;
  Eigen::VectorXd x(dimensions);
  for (int k = 0; k < dimensions; ++k) {
    const int harmonic = k / 2 + 1;
    x(k) = (k % 2 == 0 ? std::cos(harmonic * phase) : std::sin(harmonic * phase)) / harmonic;
  }
  return x;
}

// A hand-made 15-state left-to-right primitive of the path's frames
// [start, start + kArcFrames): equal shares of the frames per state, the self
// probability of that stay, the last state absorbing; the joint mixture and
// the generalized output as section III-B/C build them.
PrimitiveModel MakePrimitiveOf(const FrameMatrix& frames) {
  const auto dimensions = static_cast<int>(frames.cols());
  const double stay = static_cast<double>(kArcFrames) / kStates;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kStates, kStates);
  Eigen::MatrixXd means(kStates, dimensions), variances(kStates, dimensions);
  for (int i = 0; i < kStates; ++i) {
    a(i, i) = i + 1 < kStates ? 1.0 - 1.0 / stay : 1.0;
    if (i + 1 < kStates) a(i, i + 1) = 1.0 / stay;
    const auto first = static_cast<Eigen::Index>(i * stay);
    const auto count = static_cast<Eigen::Index>((i + 1) * stay) - first;
    const auto rows = frames.middleRows(first, count);
    means.row(i) = rows.colwise().mean();
    variances.row(i) = (rows.rowwise() - means.row(i)).array().square().colwise().mean() + 1e-3;
  }
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(kStates);
  initial(0) = 1.0;
  PrimitiveModel p{
      models::Hmm<models::GaussianDiagEmission>(models::StateChain(initial, a),
                                                models::GaussianDiagEmission(means, variances)),
      {},
      kArcFrames,
      {}};
  const ConstFramesView view(frames.data(), frames.rows(), frames.cols());
  p.joint =
      generate::JointTimeMixture(p.hmm, std::span(&view, 1), {generate::TimeAxis::kFrames, 0.25});
  std::vector<Eigen::Index> outputs;
  for (int k = 0; k < dimensions; ++k) outputs.push_back(k + 1);
  p.generalized = generate::GaussianMixtureRegression(p.joint, {0}, outputs)
                      .PredictEach(generate::UniformTimes(kArcFrames, 0, kArcFrames - 1))
                      .mean;
  return p;
}

PrimitiveModel MakePrimitive(int start, int dimensions) {
  FrameMatrix frames(kArcFrames, dimensions);
  for (int t = 0; t < kArcFrames; ++t) frames.row(t) = PathAt(start + t, dimensions).transpose();
  return MakePrimitiveOf(frames);
}

// Seed 004's frame in miniature: the circle's position (2), its angular
// velocity as a sensor gives it (rad per second at 20 Hz; 1 value) and a
// "wrench" of 3 values that is pure noise of `wrench_sigma`, at path frame t.
constexpr int kSeedDims = 6;
Eigen::VectorXd SeedFrame(double t, double wrench_sigma, std::mt19937& rng) {
  Eigen::VectorXd x(kSeedDims);
  x.head<2>() = PathAt(t, 2);
  x(2) = 2.0 * std::numbers::pi / kPeriod * 20.0;
  x.tail<3>().setZero();
  if (wrench_sigma > 0) {
    std::normal_distribution<double> noise(0.0, wrench_sigma);
    for (int k = 3; k < kSeedDims; ++k) x(k) = noise(rng);
  }
  return x;
}

PrimitiveModel MakeSeedPrimitive(int start, double wrench_sigma, std::mt19937& rng) {
  FrameMatrix frames(kArcFrames, kSeedDims);
  for (int t = 0; t < kArcFrames; ++t)
    frames.row(t) = SeedFrame(start + t, wrench_sigma, rng).transpose();
  return MakePrimitiveOf(frames);
}

struct Arcs {
  explicit Arcs(int dimensions = 2)
      : previous(MakePrimitive(0, dimensions)),
        current(MakePrimitive(kArcFrames, dimensions)),
        next(MakePrimitive(2 * kArcFrames, dimensions)) {}
  PrimitiveModel previous, current, next;
};

// The path's frame at window frame 0 (the first kept frame of the window).
double WindowStart(const WindowModel& w) {
  return w.part_states[0] > 0 ? kArcFrames - w.part_frames[0] : kArcFrames;
}

// The stream over the window's span at `speed` times the model's pace (frame
// t of the stream is path frame start + t * speed), with noise of `sigma`.
FrameMatrix Stream(const WindowModel& w, double speed, double sigma, int dimensions = 2) {
  const auto frames = static_cast<int>(std::floor((w.generalized.rows() - 1) / speed)) + 1;
  FrameMatrix out(frames, dimensions);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int t = 0; t < frames; ++t) {
    out.row(t) = PathAt(WindowStart(w) + t * speed, dimensions).transpose();
    if (sigma > 0)
      for (int k = 0; k < dimensions; ++k) out(t, k) += noise(rng);
  }
  return out;
}

// Mean distance between the prediction and the path L stream frames ahead,
// over the frames from `warmup` whose target lies inside the window.
double MeanError(const WindowModel& w, const std::vector<Prediction>& p, double speed, int warmup) {
  double sum = 0;
  int count = 0;
  for (int t = warmup; t < static_cast<int>(p.size()); ++t) {
    const double target = t * speed + kHorizon * speed;
    if (target > w.generalized.rows() - 1) break;
    sum += (p[t].mean - PathAt(WindowStart(w) + target, 2)).norm();
    ++count;
  }
  EXPECT_GT(count, 10);
  return sum / count;
}

TEST(WindowModel, SizesAndJoinsPerPolicy) {
  const Arcs arcs;
  struct Case {
    WindowPolicy policy;
    bool previous, next;
    std::array<int32_t, 3> states;
  };
  for (const Case& c : {Case{WindowPolicy::kHalves, true, true, {7, 15, 8}},
                        Case{WindowPolicy::kFull, true, true, {15, 15, 15}},
                        Case{WindowPolicy::kCurrentAndNext, true, true, {0, 15, 15}},
                        Case{WindowPolicy::kHalves, false, true, {0, 15, 8}},
                        Case{WindowPolicy::kHalves, true, false, {7, 15, 0}},
                        Case{WindowPolicy::kFull, false, false, {0, 15, 0}}}) {
    SCOPED_TRACE(static_cast<int>(c.policy) * 4 + c.previous * 2 + c.next);
    const WindowModel w = BuildWindowModel(c.previous ? &arcs.previous : nullptr, arcs.current,
                                           c.next ? &arcs.next : nullptr, {c.policy});
    EXPECT_EQ(w.part_states, c.states);
    const int32_t total = c.states[0] + c.states[1] + c.states[2];
    ASSERT_EQ(w.hmm.num_states(), total);
    ASSERT_EQ(static_cast<int32_t>(w.joint.means.size()), total);
    ASSERT_EQ(static_cast<int32_t>(w.state_part.size()), total);
    EXPECT_EQ(w.part_first_state[1], c.states[0]);
    EXPECT_EQ(w.part_frames[1], kArcFrames);
    EXPECT_EQ(w.generalized.rows(), w.part_frames[0] + w.part_frames[1] + w.part_frames[2]);
    EXPECT_EQ(static_cast<Eigen::Index>(w.generalized_states.size()), w.generalized.rows());
    const Eigen::MatrixXd& a = w.hmm.chain().transitions();
    for (int32_t i = 0; i < total; ++i) {
      EXPECT_EQ(w.state_part[i], i < c.states[0] ? 0 : i < c.states[0] + c.states[1] ? 1 : 2);
      // Left-to-right: only the self loop and the step to the next state.
      for (int32_t j = 0; j < total; ++j) {
        if (j != i && j != i + 1) {
          EXPECT_EQ(a(i, j), 0.0) << i << " -> " << j;
        }
      }
    }
    // Each part's last state leads into the next part's first state.
    for (int k = 0; k + 1 < 3; ++k) {
      if (c.states[k] == 0 || c.states[k + 1] == 0) continue;
      const int32_t last = w.part_first_state[k] + c.states[k] - 1;
      EXPECT_GT(a(last, last + 1), 0.0);
      EXPECT_LT(a(last, last + 1), 1.0);
    }
    // The join from the current part: 1 / the frames its last state holds
    // on the current primitive's generalized path.
    if (c.states[2] > 0) {
      const ConstFramesView g(arcs.current.generalized.data(), arcs.current.generalized.rows(), 2);
      const std::vector<int32_t> own = arcs.current.hmm.Decode(g).states;
      const auto n = std::count(own.begin(), own.end(), kStates - 1);
      ASSERT_GT(n, 0);
      const int32_t last = w.part_first_state[1] + kStates - 1;
      EXPECT_NEAR(a(last, last + 1), 1.0 / static_cast<double>(n), 1e-12);
    }
    // The window's final state absorbs.
    EXPECT_DOUBLE_EQ(a(total - 1, total - 1), 1.0);
    // The generalized state sequence is left-to-right and visits every part.
    for (size_t t = 1; t < w.generalized_states.size(); ++t) {
      EXPECT_GE(w.generalized_states[t], w.generalized_states[t - 1]);
    }
  }
}

TEST(WindowModel, TimeAxisIsContinuous) {
  const Arcs arcs;
  for (WindowPolicy policy : {WindowPolicy::kHalves, WindowPolicy::kFull}) {
    const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next, {policy});
    // The window's generalized output is the circle sampled once per frame:
    // no jump at the joins (a step of the circle is 2 pi / 180 ~ 0.035).
    for (Eigen::Index t = 1; t < w.generalized.rows(); ++t) {
      EXPECT_LT((w.generalized.row(t) - w.generalized.row(t - 1)).norm(), 0.06) << t;
    }
    // Each joint component's time mean lies in its part's frames.
    for (size_t i = 0; i < w.joint.means.size(); ++i) {
      const int k = w.state_part[i];
      EXPECT_GE(w.joint.means[i](0), w.part_first_frame[k] - 0.5) << i;
      EXPECT_LE(w.joint.means[i](0), w.part_first_frame[k] + w.part_frames[k] - 0.5) << i;
    }
    // The time means increase along the chain.
    for (size_t i = 1; i < w.joint.means.size(); ++i) {
      EXPECT_GT(w.joint.means[i](0), w.joint.means[i - 1](0));
    }
  }
}

TEST(Prediction, PeriodicPathConverges) {
  const Arcs arcs;
  for (WindowPolicy policy :
       {WindowPolicy::kHalves, WindowPolicy::kFull, WindowPolicy::kCurrentAndNext}) {
    SCOPED_TRACE(static_cast<int>(policy));
    const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next, {policy});
    const FrameMatrix stream = Stream(w, 1.0, 0.0);
    const std::vector<Prediction> p =
        PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()));
    // On the unit circle the horizon of 6 frames covers 6 * 0.035 = 0.21:
    // 0.05 is a quarter of it.
    EXPECT_LT(MeanError(w, p, 1.0, 10), 0.05);
    for (size_t t = 10; t < p.size(); ++t) {
      EXPECT_NEAR(p[t].velocity_factor, 1.0, 0.2) << t;
      EXPECT_EQ(p[t].mean.size(), 2);
      EXPECT_EQ(p[t].covariance.rows(), 2);
      EXPECT_TRUE(p[t].covariance.allFinite());
    }
    // After the first window of 90 frames every prediction is within 0.08.
    for (int t = 90; t + kHorizon <= w.generalized.rows() - 1; ++t) {
      EXPECT_LT((p[t].mean - PathAt(WindowStart(w) + t + kHorizon, 2)).norm(), 0.08) << t;
    }
    // The state estimate crosses from the current part into the next.
    EXPECT_EQ(p.back().primitive, 2);
  }
}

TEST(Prediction, NoisyPathStillPredicted) {
  const Arcs arcs;
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  const FrameMatrix stream = Stream(w, 1.0, 0.02);
  const std::vector<Prediction> p =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()));
  EXPECT_LT(MeanError(w, p, 1.0, 10), 0.1);
}

TEST(Prediction, SlowAndFastExecutions) {
  const Arcs arcs;
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  // Seed 004: v_f = |xdot_l| / |xdot_c|, so a slower execution (the observed
  // twist smaller) has v_f > 1 and eq. 2 advances t_o by 1 / v_f per frame.
  for (double duration : {1.5, 1.0 / 1.5}) {
    SCOPED_TRACE(duration);
    const double speed = 1.0 / duration;
    const FrameMatrix stream = Stream(w, speed, 0.0);
    const std::vector<Prediction> p =
        PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()));
    const size_t middle = p.size() / 2;
    EXPECT_NEAR(p[middle].velocity_factor, duration, 0.1 * duration);
    EXPECT_LT(MeanError(w, p, speed, 10), 0.08);
    // The rate per observed frame follows the observed pace.
    const Eigen::VectorXd truth =
        (PathAt(WindowStart(w) + (middle + kHorizon) * speed + 0.5 * speed, 2) -
         PathAt(WindowStart(w) + (middle + kHorizon) * speed - 0.5 * speed, 2));
    EXPECT_LT((p[middle].rate - truth).norm(), 0.3 * truth.norm());
  }
}

TEST(Prediction, TrainedPrimitivesPredictTheCircle) {
  // The primitives as the online learner encodes them (EncodePrimitive:
  // Baum-Welch on 4 noisy demonstrations of each arc, 54 to 66 frames long).
  std::mt19937 rng(18);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<PrimitiveModel> trained;
  for (int arc = 0; arc < 3; ++arc) {
    std::vector<FrameMatrix> demos;
    for (int j = 0; j < 4; ++j) {
      const int frames = 54 + 4 * j;
      FrameMatrix demo(frames, 2);
      for (int t = 0; t < frames; ++t) {
        demo.row(t) =
            PathAt(arc * kArcFrames + t * static_cast<double>(kArcFrames) / frames, 2).transpose();
        demo(t, 0) += noise(rng);
        demo(t, 1) += noise(rng);
      }
      demos.push_back(std::move(demo));
    }
    std::vector<ConstFramesView> views;
    for (const FrameMatrix& d : demos) views.emplace_back(d.data(), d.rows(), d.cols());
    trained.push_back(EncodePrimitive(views));
  }
  const WindowModel w = BuildWindowModel(&trained[0], trained[1], &trained[2]);
  EXPECT_EQ(w.hmm.num_states(), 30);
  // One period of the circle from the previous primitive's start; the error
  // over the current primitive's frames, L = 6 frames ahead.
  FrameMatrix stream(kPeriod, 2);
  for (int t = 0; t < kPeriod; ++t) stream.row(t) = PathAt(t, 2).transpose();
  const std::vector<Prediction> p =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()));
  double sum = 0;
  int in_current = 0;
  for (int t = kArcFrames; t < 2 * kArcFrames; ++t) {
    sum += (p[t].mean - PathAt(t + kHorizon, 2)).norm();
    in_current += p[t].primitive == 1;
  }
  const double mean_error = sum / kArcFrames;
  // Measured 0.049: trained states are coarser than the hand-made ones, and
  // the error peaks where n_sc restarts at a state boundary.
  EXPECT_LT(mean_error, 0.08);
  EXPECT_GE(in_current, kArcFrames * 9 / 10);
}

TEST(Prediction, StreamingEqualsBatch) {
  const Arcs arcs;
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  const FrameMatrix stream = Stream(w, 1.2, 0.02);
  PredictOptions options;
  options.window = 30;
  options.twist_dimensions = {0, 1};
  const std::vector<Prediction> batch =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()), options);
  MotionPredictor predictor(w, options);
  ASSERT_EQ(static_cast<Eigen::Index>(batch.size()), stream.rows());
  for (Eigen::Index t = 0; t < stream.rows(); ++t) {
    const Prediction p = predictor.Push(stream.row(t).transpose());
    const Prediction& b = batch[static_cast<size_t>(t)];
    EXPECT_EQ(p.state, b.state);
    EXPECT_EQ(p.primitive, b.primitive);
    EXPECT_EQ(p.t_c, b.t_c);
    EXPECT_EQ(p.t_o, b.t_o);
    EXPECT_EQ(p.velocity_factor, b.velocity_factor);
    EXPECT_EQ(p.mean, b.mean);
    EXPECT_EQ(p.covariance, b.covariance);
    EXPECT_EQ(p.rate, b.rate);
  }
  EXPECT_EQ(predictor.frames(), stream.rows());
  predictor.Reset();
  EXPECT_EQ(predictor.frames(), 0);
  EXPECT_EQ(predictor.Push(stream.row(0).transpose()).t_o, batch[0].t_o);
}

TEST(Prediction, ObservedFramesAdvanceTheStateAsPushedOnes) {
  // A replay by Observe (no GMR) leaves the predictor where Push leaves it:
  // every later prediction equal bit for bit, across the window's slide (the
  // window and twist of StreamingEqualsBatch, a slower stream).
  const Arcs arcs;
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  const FrameMatrix stream = Stream(w, 0.8, 0.02);
  const PredictOptions options{.window = 30, .twist_dimensions = {0, 1}};
  for (const Eigen::Index observed : {1, 17, 45}) {
    MotionPredictor pushed(w, options), replayed(w, options);
    for (Eigen::Index t = 0; t < observed; ++t) {
      pushed.Push(stream.row(t).transpose());
      replayed.Observe(stream.row(t).transpose());
    }
    EXPECT_EQ(replayed.frames(), observed);
    for (Eigen::Index t = observed; t < observed + 40 && t < stream.rows(); ++t) {
      const Prediction p = pushed.Push(stream.row(t).transpose());
      const Prediction q = replayed.Push(stream.row(t).transpose());
      EXPECT_EQ(p.state, q.state) << "frame " << t;
      EXPECT_EQ(p.velocity_factor, q.velocity_factor) << "frame " << t;
      EXPECT_EQ(p.t_o, q.t_o) << "frame " << t;
      EXPECT_EQ(p.mean, q.mean) << "frame " << t;
      EXPECT_EQ(p.covariance, q.covariance) << "frame " << t;
      EXPECT_EQ(p.rate, q.rate) << "frame " << t;
    }
  }
  MotionPredictor predictor(w, options);
  EXPECT_THROW(predictor.Observe(Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_EQ(predictor.frames(), 0);
}

TEST(Prediction, DirectTwistFromVelocityDimensions) {
  // Dimensions 2, 3 of a 4-D path are a harmonic; the velocity factor from
  // them averaged (kDirect) is 1 on any path, as their values do not depend
  // on the pace, so only the kDifferenced case sees the pace.
  const Arcs arcs(4);
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  const FrameMatrix stream = Stream(w, 1.0, 0.0, 4);
  PredictOptions options;
  options.twist_source = TwistSource::kDirect;
  options.twist_dimensions = {2, 3};
  const std::vector<Prediction> p =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()), options);
  EXPECT_NEAR(p[p.size() / 2].velocity_factor, 1.0, 0.1);
  EXPECT_EQ(p[0].mean.size(), 4);
}

// The regression test of the velocity factor on seed 004's frame: with the
// twist of all dimensions differenced, the wrench noise (0.3 against a motion
// of 0.035 per frame) dominated the observed twist, v_f sat at its lower
// bound and the prediction ran ahead along the window; with the seed's twist
// (positions differenced, the angular velocity as given, the wrench left out)
// v_f follows the pace and the prediction stays near the path.
TEST(Prediction, WrenchNoiseDoesNotDriveTheVelocityFactor) {
  constexpr double kSigma = 0.3;
  constexpr double kSpeed = 1.25;
  std::mt19937 rng(11);
  const PrimitiveModel previous = MakeSeedPrimitive(0, kSigma, rng);
  const PrimitiveModel current = MakeSeedPrimitive(kArcFrames, kSigma, rng);
  const PrimitiveModel next = MakeSeedPrimitive(2 * kArcFrames, kSigma, rng);
  const WindowModel w = BuildWindowModel(&previous, current, &next);
  const double start = WindowStart(w);
  const auto frames = static_cast<int>(std::floor((w.generalized.rows() - 1) / kSpeed)) + 1;
  FrameMatrix stream(frames, kSeedDims);
  for (int t = 0; t < frames; ++t) {
    Eigen::VectorXd x = SeedFrame(start + t * kSpeed, kSigma, rng);
    x(2) *= kSpeed;  // the angular velocity scales with the pace
    stream.row(t) = x.transpose();
  }
  const ConstFramesView view(stream.data(), stream.rows(), stream.cols());
  // Mean position error against the path L frames ahead, and the share of
  // frames with v_f at a bound, over the frames whose target is in the window.
  auto score = [&](const PredictOptions& options, double* clamped) {
    const std::vector<Prediction> p = PredictSequence(w, view, options);
    double sum = 0;
    int count = 0, at_bound = 0;
    for (int t = 10; t < frames; ++t) {
      const double target = (t + kHorizon) * kSpeed;
      if (target > w.generalized.rows() - 1) break;
      sum += (p[t].mean.head<2>() - PathAt(start + target, 2)).norm();
      at_bound += p[t].velocity_factor <= options.min_velocity_factor ||
                  p[t].velocity_factor >= options.max_velocity_factor;
      ++count;
    }
    *clamped = static_cast<double>(at_bound) / count;
    return sum / count;
  };
  double clamped_all = 0, clamped_seed = 0;
  const double error_all = score(PredictOptions{}, &clamped_all);
  PredictOptions seed;
  seed.twist_dimensions = {0, 1};
  seed.direct_twist_dimensions = {2};
  seed.direct_twist_scale = 1.0 / 20.0;
  const double error_seed = score(seed, &clamped_seed);
  // The path moves 2 pi / 180 = 0.035 per frame, 0.26 over the horizon at
  // this pace: an error of a quarter of that is a prediction, not a guess.
  // Measured: 0.050 with the seed's twist (v_f never at a bound), 0.297 with
  // all dimensions differenced (v_f at a bound in 14 % of the frames).
  const double motion = 2.0 * std::numbers::pi / kPeriod * kHorizon * kSpeed;
  EXPECT_LT(error_seed, 0.25 * motion);
  EXPECT_LT(clamped_seed, 0.05);
  EXPECT_GT(error_all, 3 * error_seed);
}

TEST(Prediction, MixedTwistJoinsDirectDimensions) {
  // Only the direct dimension: the positions are not in the twist, so a
  // stream at the model's pace has v_f = 1 from the angular velocity alone.
  std::mt19937 rng(3);
  const PrimitiveModel current = MakeSeedPrimitive(kArcFrames, 0.0, rng);
  const WindowModel w = BuildWindowModel(nullptr, current, nullptr);
  FrameMatrix stream(kArcFrames, kSeedDims);
  for (int t = 0; t < kArcFrames; ++t)
    stream.row(t) = SeedFrame(kArcFrames + t, 0.0, rng).transpose();
  PredictOptions options;
  options.direct_twist_dimensions = {2};
  const std::vector<Prediction> p =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), stream.cols()), options);
  EXPECT_NEAR(p[kArcFrames / 2].velocity_factor, 1.0, 1e-9);
}

TEST(Prediction, AnchoredMeanClosedForms) {
  const Eigen::Vector3d model(1.0, -2.0, 0.5), now(0.2, 0.4, -1.0);
  const Eigen::Matrix3d covariance = Eigen::Vector3d(0.04, 1.0, 0.25).asDiagonal();
  // At a frame equal to the model's own output at the current time index,
  // every anchor is eq. 2's prediction, exactly.
  for (const auto& [name, anchor] : kPredictionAnchorNames) {
    EXPECT_EQ(AnchoredMean(anchor, model, now, covariance, now), model) << name;
  }
  // Elsewhere: the model's mean, the frame plus the model's displacement,
  // and per dimension between them by w = exp(-e^2 / (2 var)).
  const Eigen::Vector3d frame(0.4, 0.4, 0.0);  // offsets 0.2 (1 std), 0, 1 (2 std)
  EXPECT_EQ(AnchoredMean(PredictionAnchor::kModel, model, now, covariance, frame), model);
  const Eigen::Vector3d observed =
      AnchoredMean(PredictionAnchor::kObserved, model, now, covariance, frame);
  EXPECT_TRUE(observed.isApprox(frame + (model - now), 1e-15)) << observed.transpose();
  const Eigen::Vector3d blend =
      AnchoredMean(PredictionAnchor::kBlend, model, now, covariance, frame);
  EXPECT_NEAR(blend(0), model(0) + (1.0 - std::exp(-0.5)) * 0.2, 1e-15);
  EXPECT_EQ(blend(1), model(1));
  EXPECT_NEAR(blend(2), model(2) + (1.0 - std::exp(-2.0)) * 1.0, 1e-15);
  EXPECT_EQ(PredictionAnchorName(PredictionAnchor::kObserved), "observed");
  EXPECT_EQ(PredictionAnchorName(static_cast<PredictionAnchor>(7)), "");
}

TEST(Prediction, AnchorsShareTheTimeAlignment) {
  // The anchor moves the mean only: state, t_c, t_o, v_f, covariance and
  // rate are eq. 2's, and the observed anchor is eq. 2's mean plus the
  // reported offset x_t - mu(t_c).
  const Arcs arcs;
  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  const FrameMatrix stream = Stream(w, 1.2, 0.02);
  const ConstFramesView view(stream.data(), stream.rows(), stream.cols());
  PredictOptions model_options, observed_options, blend_options;
  model_options.anchor = PredictionAnchor::kModel;
  observed_options.anchor = PredictionAnchor::kObserved;
  blend_options.anchor = PredictionAnchor::kBlend;
  const std::vector<Prediction> model = PredictSequence(w, view, model_options);
  const std::vector<Prediction> observed = PredictSequence(w, view, observed_options);
  const std::vector<Prediction> blend = PredictSequence(w, view, blend_options);
  ASSERT_EQ(model.size(), observed.size());
  for (size_t t = 0; t < model.size(); ++t) {
    EXPECT_EQ(observed[t].t_c, model[t].t_c);
    EXPECT_EQ(observed[t].t_o, model[t].t_o);
    EXPECT_EQ(observed[t].velocity_factor, model[t].velocity_factor);
    EXPECT_EQ(observed[t].covariance, model[t].covariance);
    EXPECT_EQ(observed[t].rate, model[t].rate);
    EXPECT_EQ(observed[t].offset, model[t].offset);
    EXPECT_LT((observed[t].mean - (model[t].mean + model[t].offset)).norm(), 1e-12) << t;
    // The blend lies between the two, dimension by dimension.
    for (Eigen::Index k = 0; k < 2; ++k) {
      EXPECT_LE(std::min(model[t].mean(k), observed[t].mean(k)) - 1e-12, blend[t].mean(k));
      EXPECT_GE(std::max(model[t].mean(k), observed[t].mean(k)) + 1e-12, blend[t].mean(k));
    }
  }
}

TEST(Prediction, DisplacementOfALinearOutputIsExact) {
  // A generalized output on a line, a + b t, with every joint component's
  // regression line that line: the GMR mean is a + b t at any t, so the
  // anchored prediction is the frame plus b (t_o - t_c), whatever the frame.
  const Eigen::Vector2d a(1.0, -2.0), b(0.03, -0.01);
  FrameMatrix line(kArcFrames, 2);
  for (int t = 0; t < kArcFrames; ++t) line.row(t) = (a + b * t).transpose();
  const PrimitiveModel primitive = MakePrimitiveOf(line);
  WindowModel w = BuildWindowModel(nullptr, primitive, nullptr);
  for (size_t i = 0; i < w.joint.means.size(); ++i) {
    const double t = w.joint.means[i](0), s = w.joint.covariances[i](0, 0);
    w.joint.means[i].tail<2>() = a + b * t;
    w.joint.covariances[i].block<2, 1>(1, 0) = b * s;
    w.joint.covariances[i].block<1, 2>(0, 1) = (b * s).transpose();
    w.joint.covariances[i].block<2, 2>(1, 1) =
        b * b.transpose() * s + 1e-4 * Eigen::Matrix2d::Identity();
  }
  // The stream: the line at 1.3 times the model's pace, 0.2 off it.
  FrameMatrix stream(40, 2);
  for (int t = 0; t < 40; ++t)
    stream.row(t) = (a + b * (1.3 * t) + Eigen::Vector2d(0.2, 0.2)).transpose();
  PredictOptions model_options;
  model_options.anchor = PredictionAnchor::kModel;
  const std::vector<Prediction> model =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), 2), model_options);
  const std::vector<Prediction> observed =
      PredictSequence(w, ConstFramesView(stream.data(), stream.rows(), 2));
  const double last = static_cast<double>(w.generalized.rows() - 1);
  for (int t = 0; t < 40; ++t) {
    const Eigen::Vector2d x = stream.row(t).transpose();
    const double now = std::clamp(observed[t].t_c, 0.0, last);
    EXPECT_LT((model[t].mean - (a + b * observed[t].t_o)).norm(), 1e-12) << t;
    EXPECT_LT((observed[t].offset - (x - (a + b * now))).norm(), 1e-12) << t;
    EXPECT_LT((observed[t].mean - (x + b * (observed[t].t_o - now))).norm(), 1e-12) << t;
  }
}

TEST(Prediction, BadInputThrows) {
  const Arcs arcs;
  const Arcs wide(4);
  EXPECT_THROW(BuildWindowModel(&wide.previous, arcs.current, nullptr), InvalidArgument);
  PrimitiveModel broken = arcs.current;
  broken.generalized.resize(0, 2);
  EXPECT_THROW(BuildWindowModel(nullptr, broken, nullptr), InvalidArgument);
  broken = arcs.current;
  broken.joint.means.pop_back();
  EXPECT_THROW(BuildWindowModel(nullptr, broken, nullptr), InvalidArgument);
  broken = arcs.current;
  broken.joint.means[3](1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(BuildWindowModel(nullptr, broken, nullptr), InvalidArgument);

  const WindowModel w = BuildWindowModel(&arcs.previous, arcs.current, &arcs.next);
  auto bad = [&](auto change) {
    PredictOptions o;
    change(o);
    EXPECT_THROW(MotionPredictor(w, o), InvalidArgument);
  };
  bad([](PredictOptions& o) { o.window = 0; });
  bad([](PredictOptions& o) { o.horizon = -1; });
  bad([](PredictOptions& o) { o.horizon = std::numeric_limits<double>::infinity(); });
  bad([](PredictOptions& o) { o.velocity_frames = 0; });
  bad([](PredictOptions& o) { o.min_velocity_factor = 0; });
  bad([](PredictOptions& o) { o.max_velocity_factor = 0.5; });
  bad([](PredictOptions& o) { o.min_twist = -1; });
  bad([](PredictOptions& o) { o.twist_dimensions = {2}; });
  bad([](PredictOptions& o) { o.direct_twist_dimensions = {-1}; });
  bad([](PredictOptions& o) { o.direct_twist_scale = 0; });
  bad([](PredictOptions& o) { o.anchor = static_cast<PredictionAnchor>(7); });

  MotionPredictor predictor(w);
  EXPECT_THROW(predictor.Push(Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(predictor.Push(Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 0)),
               InvalidArgument);
  EXPECT_EQ(predictor.frames(), 0);
  EXPECT_NO_THROW(predictor.Push(Eigen::Vector2d(1, 0)));
  EXPECT_EQ(predictor.frames(), 1);
}

}  // namespace
}  // namespace apprentice::assist
