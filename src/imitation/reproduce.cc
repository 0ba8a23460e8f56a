// SPDX-License-Identifier: Apache-2.0
#include "apprentice/imitation/reproduce.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::imitation {
namespace {

using GaussianHmm = models::Hmm<models::GaussianDiagEmission>;

const GestureModel& GestureAt(const ImitationModel& model, size_t g) {
  if (g >= model.gestures.size()) {
    throw InvalidArgument(
        fmt::format("gesture {}: expected an index below {}", g, model.gestures.size()));
  }
  return model.gestures[g];
}

const TimeSeries* FindStream(const Demonstration& demo, const std::string& name) {
  for (const auto& [stream, series] : demo.streams) {
    if (stream == name) return &series;
  }
  return nullptr;
}

// The offset of modality m's channels in GestureModel::start.
Eigen::Index StartOffset(const ImitationModel& model, size_t m) {
  Eigen::Index at = 0;
  for (size_t k = 0; k < m; ++k)
    at += static_cast<Eigen::Index>(model.modalities[k].channels.size());
  return at;
}

// Seconds back to the normalised axis of Prepare (NormalizeLength by time):
// u = (t - t_0) / (t_last - t_0).
std::vector<double> Normalise(std::span<const double> seconds, double start, double duration) {
  std::vector<double> u(seconds.begin(), seconds.end());
  for (double& v : u) v = duration > 0 ? (v - start) / duration : 0.0;
  return u;
}

}  // namespace

Reproduction Reproduce(const ImitationModel& model, const Demonstration& demo, size_t g,
                       Subset observed, const ReproduceOptions& options) {
  const GestureModel& gm = GestureAt(model, g);
  generate::Validate(options.retrieval);
  if (observed == 0 || observed > FullSubset(model)) {
    throw InvalidArgument(
        fmt::format("observed modalities: expected a subset in 1 ... {}, found {}",
                    FullSubset(model), observed));
  }
  const Observation obs = Prepare(model, demo, observed);
  const FrameMatrix x = Scores(model, g, obs, observed);
  const models::ViterbiPath decoded =
      MarginalHmm(gm, observed).Decode(ConstFramesView(x.data(), x.rows(), x.cols()));
  if (!std::isfinite(decoded.log_probability) || decoded.states.empty()) {
    throw InvalidArgument(fmt::format(
        "demonstration {}: no state path of gesture {} has a non-zero probability for the "
        "observed {}",
        demo.id, gm.name, SubsetName(model, observed)));
  }
  Reproduction r;
  r.gesture = g;
  r.observed = observed;
  r.path = decoded.states;
  // The keypoints carry every modality's means: the states are shared
  // (seed 002 section 5), so the unobserved modality is retrieved with them.
  const auto& e = std::get<models::GaussianDiagEmissionParameters>(gm.hmm.emission);
  r.keypoints = generate::ExtractKeypoints(r.path, e.means, options.retrieval.ends);

  // The time axis: the first observed modality's stream.
  size_t first_observed = 0;
  while (!(observed & (1u << first_observed))) ++first_observed;
  const TimeSeries& reference = demo.stream(model.modalities[first_observed].stream);
  // Prepare's time normalisation spans the first to the last frame's time.
  const double start = reference.Time(0);
  const double duration = reference.Time(reference.num_frames() - 1) - start;
  r.start_seconds = start;
  r.duration_seconds = duration;
  for (double u : r.keypoints.times) r.keypoint_seconds.push_back(start + u * duration);

  const Eigen::Index frames =
      options.retrieval.num_frames > 0 ? options.retrieval.num_frames : model.frames;
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    const Modality& mod = model.modalities[m];
    ReproducedModality out;
    out.observed = (observed & (1u << m)) != 0;
    const auto channels = static_cast<Eigen::Index>(mod.channels.size());
    // Undo the shift: the observed first frame where it is known.
    out.offset = Eigen::RowVectorXd::Zero(channels);
    if (model.shift_start) {
      out.offset =
          out.observed
              ? obs.first[m]
              : Eigen::RowVectorXd(gm.start.segment(StartOffset(model, m), channels).transpose());
    }
    // Fig. 6: back-projection of the keypoints (the spline is linear in its
    // values, so projecting the keypoints and interpolating equals
    // interpolating the scores and projecting the signal).
    out.keypoints = signal::Reproject(
        gm.pca[m],
        r.keypoints.values.middleCols(DimensionOffset(gm, m), gm.pca[m].num_components()));
    out.keypoints.rowwise() += out.offset;
    // Each modality at its own rate: its stream's times when present.
    if (const TimeSeries* own = FindStream(demo, mod.stream)) {
      out.times.resize(static_cast<size_t>(own->num_frames()));
      for (int64_t t = 0; t < own->num_frames(); ++t)
        out.times[static_cast<size_t>(t)] = own->Time(t);
    } else {
      for (double u : generate::UniformTimes(frames)) out.times.push_back(start + u * duration);
    }
    r.modalities.push_back(std::move(out));
  }
  for (size_t m = 0; m < r.modalities.size(); ++m) {
    r.modalities[m].values = EvaluateModality(r, m, r.modalities[m].times, options);
  }
  return r;
}

FrameMatrix EvaluateModality(const Reproduction& reproduction, size_t m,
                             std::span<const double> seconds, const ReproduceOptions& options) {
  if (m >= reproduction.modalities.size()) {
    throw InvalidArgument(
        fmt::format("modality {}: expected an index below {}", m, reproduction.modalities.size()));
  }
  return generate::InterpolateKeypoints(
      reproduction.keypoints.times, reproduction.modalities[m].keypoints,
      Normalise(seconds, reproduction.start_seconds, reproduction.duration_seconds),
      options.retrieval);
}

std::vector<double> ModalityWeights(const ImitationModel& model, const Reproduction& reproduction) {
  const GestureModel& gm = GestureAt(model, reproduction.gesture);
  const auto& e = std::get<models::GaussianDiagEmissionParameters>(gm.hmm.emission);
  std::vector<double> w;
  const auto T = static_cast<double>(reproduction.path.size());
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    const Modality& mod = model.modalities[m];
    const Eigen::Index offset = DimensionOffset(gm, m), k_m = gm.pca[m].num_components();
    double sum = 0;
    for (Eigen::Index k = 0; k < k_m; ++k) {
      double sigma = 0;
      for (int32_t q : reproduction.path) sigma += std::sqrt(e.variances(q, offset + k));
      sum += Weight(sigma / T, mod.sigma_min, mod.sigma_max);  // eq. 6
    }
    w.push_back(sum / static_cast<double>(k_m));
  }
  return w;
}

Demonstration AsDemonstration(const ImitationModel& model, const Reproduction& reproduction,
                              const Demonstration& like) {
  Demonstration d;
  d.id = like.id;
  d.subject = like.subject;
  d.trial = like.trial;
  d.metadata = like.metadata;
  // Modalities of one stream share its times (Reproduce takes them from
  // the same stream, or the same uniform grid): one stream each.
  std::vector<bool> done(model.modalities.size(), false);
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    if (done[m]) continue;
    const std::string& stream = model.modalities[m].stream;
    std::vector<size_t> members;
    Eigen::Index width = 0;
    for (size_t k = m; k < model.modalities.size(); ++k) {
      if (model.modalities[k].stream != stream) continue;
      members.push_back(k);
      done[k] = true;
      width += reproduction.modalities[k].values.cols();
    }
    const ReproducedModality& first = reproduction.modalities[m];
    FrameMatrix values(first.values.rows(), width);
    std::vector<Channel> channels;
    Eigen::Index at = 0;
    for (size_t k : members) {
      values.middleCols(at, reproduction.modalities[k].values.cols()) =
          reproduction.modalities[k].values;
      at += reproduction.modalities[k].values.cols();
      for (const std::string& c : model.modalities[k].channels) channels.push_back({c, ""});
    }
    d.streams.emplace_back(
        stream, TimeSeries::WithTimestamps(std::move(values), std::move(channels), first.times));
  }
  return d;
}

// --- the generalised trajectory ----------------------------------------------------------

Generation Generate(const ImitationModel& model, size_t g, Eigen::Index frames) {
  const GestureModel& gm = GestureAt(model, g);
  if (frames < 1) {
    throw InvalidArgument(fmt::format("generate: expected at least 1 frame, found {}", frames));
  }
  Generation out;
  out.gesture = g;
  out.times = generate::UniformTimes(frames);
  generate::TimeStatistics ts;
  ts.axis = generate::TimeAxis::kNormalized;
  ts.means = gm.time_means;
  ts.variances = gm.time_variances;
  ts.occupancy = Eigen::VectorXd::Ones(gm.time_means.size());
  const auto& e = std::get<models::GaussianDiagEmissionParameters>(gm.hmm.emission);
  out.scores = generate::RegressOverTime(ts, e.means, e.variances, out.times);
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    const signal::Pca& pca = gm.pca[m];
    const Eigen::Index offset = DimensionOffset(gm, m), k = pca.num_components();
    const auto channels = static_cast<Eigen::Index>(model.modalities[m].channels.size());
    GeneratedModality gen;
    gen.mean = signal::Reproject(pca, out.scores.mean.middleCols(offset, k));
    if (model.shift_start) {
      gen.mean.rowwise() += gm.start.segment(StartOffset(model, m), channels).transpose();
    }
    gen.stddev.resize(frames, channels);
    for (Eigen::Index t = 0; t < frames; ++t) {
      // x = mean + scores V: the covariance of x is V^T S V.
      const Eigen::MatrixXd s =
          out.scores.covariances[static_cast<size_t>(t)].block(offset, offset, k, k);
      Eigen::MatrixXd c = pca.components.transpose() * s * pca.components;
      c = 0.5 * (c + c.transpose());
      gen.stddev.row(t) = c.diagonal().cwiseMax(0.0).cwiseSqrt().transpose();
      gen.covariances.push_back(std::move(c));
    }
    out.modalities.push_back(std::move(gen));
  }
  return out;
}

// --- reproduction by the arm ---------------------------------------------------------------

namespace {

std::optional<double> UnitFactor(const std::string& unit, bool angle) {
  if (angle) {
    if (unit == "deg") return std::numbers::pi / 180.0;
    if (unit == "rad") return 1.0;
  } else {
    if (unit == "m") return 1.0;
    if (unit == "cm") return 0.01;
    if (unit == "mm") return 0.001;
  }
  return std::nullopt;
}

double ModalityUnit(const Modality& mod, std::span<const StreamDefinition> streams, bool angle) {
  for (const StreamDefinition& s : streams) {
    if (s.name != mod.stream) continue;
    std::optional<double> factor;
    for (const std::string& c : mod.channels) {
      for (const Channel& ch : s.channels) {
        if (ch.name != c) continue;
        const std::optional<double> f = UnitFactor(ch.unit, angle);
        if (!f || (factor && *factor != *f)) {
          throw InvalidArgument(fmt::format(
              "modality {}: channel {} has unit \"{}\", expected {} (the same for every channel)",
              mod.name, c, ch.unit, angle ? "\"deg\" or \"rad\"" : "\"m\", \"cm\" or \"mm\""));
        }
        factor = f;
      }
    }
    if (factor) return *factor;
  }
  throw InvalidArgument(fmt::format("modality {}: the dataset has no stream {} with its channels",
                                    mod.name, mod.stream));
}

}  // namespace

ArmModalities FindArmModalities(const ImitationModel& model,
                                std::span<const StreamDefinition> streams) {
  std::vector<size_t> hands, joints;
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    const size_t n = model.modalities[m].channels.size();
    if (n == 3) hands.push_back(m);
    if (n == static_cast<size_t>(kinematics::kArmJoints)) joints.push_back(m);
  }
  if (hands.size() != 1 || joints.size() != 1) {
    throw InvalidArgument(fmt::format(
        "the arm reproduction expects exactly one modality of 3 channels (the hand path) and one "
        "of 4 (the joint angles), found {} and {}",
        hands.size(), joints.size()));
  }
  ArmModalities a;
  a.hand = hands.front();
  a.joints = joints.front();
  a.hand_to_m = ModalityUnit(model.modalities[a.hand], streams, false);
  a.joints_to_rad = ModalityUnit(model.modalities[a.joints], streams, true);
  return a;
}

ArmReproduction ReproduceArm(const ImitationModel& model, const Reproduction& reproduction,
                             const Demonstration& like, const ArmModalities& modalities,
                             const ArmReproductionOptions& options) {
  options.arm.Validate();
  options.ik.Validate();
  const size_t nm = model.modalities.size();
  if (modalities.hand >= nm || modalities.joints >= nm || modalities.hand == modalities.joints ||
      model.modalities[modalities.hand].channels.size() != 3 ||
      model.modalities[modalities.joints].channels.size() !=
          static_cast<size_t>(kinematics::kArmJoints) ||
      !(modalities.hand_to_m > 0) || !(modalities.joints_to_rad > 0)) {
    throw InvalidArgument(
        "the arm reproduction expects two different modalities, a hand path of 3 channels and 4 "
        "joint angles, with positive unit factors");
  }
  const Modality& hand_mod = model.modalities[modalities.hand];
  const Modality& joint_mod = model.modalities[modalities.joints];
  ArmReproduction out;
  const std::vector<double> w = ModalityWeights(model, reproduction);
  out.w_hand = w[modalities.hand];
  out.w_joints = w[modalities.joints];
  // Each squared error in units of its modality's spread (sigma_max in SI
  // units), as f() normalises e in eq. 2; neither modality consistent
  // (both weights 0) leaves nothing to prefer: equal weights.
  const double sx = hand_mod.sigma_max * modalities.hand_to_m;
  const double st = joint_mod.sigma_max * modalities.joints_to_rad;
  const bool none = !(out.w_hand > 0) && !(out.w_joints > 0);
  out.weights.hand = (none ? 1.0 : out.w_hand) / (sx * sx);
  out.weights.joints = (none ? 1.0 : out.w_joints) / (st * st);

  out.times = reproduction.modalities[modalities.joints].times;
  const Eigen::MatrixXd hand_targets =
      EvaluateModality(reproduction, modalities.hand, out.times) * modalities.hand_to_m;
  const Eigen::MatrixXd joint_targets =
      reproduction.modalities[modalities.joints].values * modalities.joints_to_rad;
  const kinematics::JointVector start =
      options.arm.Clamp(joint_targets.row(0).transpose().head<kinematics::kArmJoints>());
  const std::vector<kinematics::IkResult> solved = kinematics::SolveWeightedPath(
      options.arm, hand_targets, joint_targets, out.weights, start, options.ik);
  const auto T = static_cast<Eigen::Index>(solved.size());
  out.joints.resize(T, kinematics::kArmJoints);
  out.hand.resize(T, 3);
  for (Eigen::Index t = 0; t < T; ++t) {
    const kinematics::IkResult& s = solved[static_cast<size_t>(t)];
    out.joints.row(t) = s.joints.transpose() / modalities.joints_to_rad;
    // Element by element: GCC 12's array-bounds check misreads a 3-vector's
    // vectorised row assignment under -march=native.
    const Eigen::Vector3d p = kinematics::HandPosition(options.arm, s.joints);
    for (int c = 0; c < 3; ++c) out.hand(t, c) = p(c) / modalities.hand_to_m;
    if (!s.converged) ++out.not_converged;
    out.max_hand_residual_m = std::max(out.max_hand_residual_m, s.residual);
  }
  // The cost of what the arm does: both modalities observed, at the joints'
  // times (Prepare normalises each by time).
  Reproduction result = reproduction;
  result.modalities[modalities.hand].values = out.hand;
  result.modalities[modalities.hand].times = out.times;
  result.modalities[modalities.joints].values = out.joints;
  Demonstration demo = AsDemonstration(model, result, like);
  const Subset both = static_cast<Subset>((1u << modalities.hand) | (1u << modalities.joints));
  out.cost = ComputeCost(model, demo, reproduction.gesture, both);
  return out;
}

}  // namespace apprentice::imitation
