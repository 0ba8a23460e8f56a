// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/prediction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

constexpr const char* kPartNames[3] = {"previous", "current", "next"};

void CheckPrimitive(const PrimitiveModel& p, const char* name, Eigen::Index dimensions) {
  const Eigen::Index n = p.hmm.num_states();
  const Eigen::Index d = p.hmm.emission().num_dimensions();
  if (d != dimensions) {
    throw InvalidArgument(
        fmt::format("window model: the {} primitive has frames of {} values, "
                    "expected {} as the current one",
                    name, d, dimensions));
  }
  if (static_cast<Eigen::Index>(p.joint.means.size()) != n ||
      static_cast<Eigen::Index>(p.joint.covariances.size()) != n || p.joint.priors.size() != n) {
    throw InvalidArgument(
        fmt::format("window model: the {} primitive has {} states, expected as "
                    "many joint components, found {}",
                    name, n, p.joint.means.size()));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (p.joint.means[i].size() != d + 1 || p.joint.covariances[i].rows() != d + 1 ||
        p.joint.covariances[i].cols() != d + 1) {
      throw InvalidArgument(
          fmt::format("window model: the {} primitive's joint component {} is not "
                      "over (t, x) of {} dimensions",
                      name, i, d + 1));
    }
    if (!p.joint.means[i].allFinite() || !p.joint.covariances[i].allFinite()) {
      throw InvalidArgument(fmt::format(
          "window model: the {} primitive's joint component {} is not finite", name, i));
    }
  }
  if (p.generalized.rows() < 1 || p.generalized.cols() != d || !p.generalized.allFinite()) {
    throw InvalidArgument(
        fmt::format("window model: the {} primitive's generalized output must be "
                    "finite, with at least 1 row of {} values; found {} x {}",
                    name, d, p.generalized.rows(), p.generalized.cols()));
  }
}

// One part of the window: states [first_state, first_state + states) of a
// primitive and the frames of its generalized output they cover.
struct Part {
  const PrimitiveModel* model = nullptr;
  Eigen::Index first_state = 0, states = 0;
  Eigen::Index first_frame = 0, frames = 0;
  // The primitive's own Viterbi path of its generalized output.
  std::vector<int32_t> path;
};

Part MakePart(const PrimitiveModel& p, Eigen::Index first_state, Eigen::Index states) {
  Part part;
  part.model = &p;
  part.first_state = first_state;
  part.states = states;
  const ConstFramesView g(p.generalized.data(), p.generalized.rows(), p.generalized.cols());
  part.path = p.hmm.Decode(g).states;
  const auto t_count = static_cast<Eigen::Index>(part.path.size());
  // The frames whose state on the primitive's own generalized path is kept;
  // a left-to-right path makes them one run. A state range the path skips
  // keeps the frame nearest to it, so every part has a frame.
  Eigen::Index begin = t_count, end = 0;
  for (Eigen::Index t = 0; t < t_count; ++t) {
    if (part.path[t] >= first_state && part.path[t] < first_state + states) {
      begin = std::min(begin, t);
      end = t + 1;
    }
  }
  if (begin >= end) {
    begin = first_state == 0 ? 0 : t_count - 1;
    end = begin + 1;
  }
  part.first_frame = begin;
  part.frames = end - begin;
  return part;
}

// Frames the primitive's generalized path spends in `state` (>= 1).
double ExpectedFrames(const Part& part, Eigen::Index state) {
  const auto count = std::count(part.path.begin(), part.path.end(), static_cast<int32_t>(state));
  return static_cast<double>(std::max<decltype(count)>(count, 1));
}

}  // namespace

WindowModel BuildWindowModel(const PrimitiveModel* previous, const PrimitiveModel& current,
                             const PrimitiveModel* next, const WindowOptions& options) {
  const Eigen::Index d = current.hmm.emission().num_dimensions();
  CheckPrimitive(current, kPartNames[1], d);
  if (previous != nullptr) CheckPrimitive(*previous, kPartNames[0], d);
  if (next != nullptr) CheckPrimitive(*next, kPartNames[2], d);

  std::array<Part, 3> parts;
  if (previous != nullptr && options.policy != WindowPolicy::kCurrentAndNext) {
    const Eigen::Index n = previous->hmm.num_states();
    const Eigen::Index keep = options.policy == WindowPolicy::kHalves ? n / 2 : n;
    if (keep > 0) parts[0] = MakePart(*previous, n - keep, keep);
  }
  parts[1] = MakePart(current, 0, current.hmm.num_states());
  if (next != nullptr) {
    const Eigen::Index n = next->hmm.num_states();
    const Eigen::Index keep = options.policy == WindowPolicy::kHalves ? (n + 1) / 2 : n;
    parts[2] = MakePart(*next, 0, keep);
  }

  Eigen::Index total_states = 0, total_frames = 0;
  for (const Part& part : parts) {
    total_states += part.states;
    total_frames += part.frames;
  }
  Eigen::MatrixXd transitions = Eigen::MatrixXd::Zero(total_states, total_states);
  Eigen::MatrixXd means(total_states, d), variances(total_states, d);
  // Everything of the WindowModel but its HMM, which is built last.
  generate::GaussianMixture joint;
  joint.priors.resize(total_states);
  FrameMatrix generalized(total_frames, d);
  std::vector<int32_t> state_part;
  std::array<int32_t, 3> part_first_state{}, part_states{};
  std::array<int64_t, 3> part_first_frame{}, part_frames{};
  Eigen::Index state = 0, frame = 0;
  for (size_t k = 0; k < parts.size(); ++k) {
    const Part& part = parts[k];
    part_first_state[k] = static_cast<int32_t>(state);
    part_states[k] = static_cast<int32_t>(part.states);
    part_first_frame[k] = frame;
    part_frames[k] = part.frames;
    if (part.model == nullptr) continue;
    const PrimitiveModel& p = *part.model;
    const Eigen::MatrixXd& a = p.hmm.chain().transitions();
    // Is another part joined after this one?
    bool followed = false;
    for (size_t j = k + 1; j < parts.size(); ++j) followed = followed || parts[j].model != nullptr;
    // The window axis: this part's frame first_frame is window frame `frame`.
    const double shift = static_cast<double>(frame - part.first_frame);
    for (Eigen::Index i = 0; i < part.states; ++i) {
      const Eigen::Index src = part.first_state + i, dst = state + i;
      means.row(dst) = p.hmm.emission().means().row(src);
      variances.row(dst) = p.hmm.emission().variances().row(src);
      Eigen::VectorXd mean = p.joint.means[src];
      mean(0) += shift;
      joint.means.push_back(std::move(mean));
      joint.covariances.push_back(p.joint.covariances[src]);
      joint.priors(dst) = p.joint.priors(src);
      state_part.push_back(static_cast<int32_t>(k));
      if (i + 1 == part.states && followed) {
        // Seed 004 section IV joins the last state to the next part's first
        // state. A trained left-to-right chain has no outgoing mass there
        // (its last state absorbs), so the leaving probability is 1 / the
        // frames the state holds on its own generalized output: a geometric
        // stay with the generalized duration as its mean.
        const double leave = 1.0 / ExpectedFrames(part, src);
        transitions(dst, dst) = 1.0 - leave;
        transitions(dst, state + part.states) = leave;
        continue;
      }
      double kept = 0;
      for (Eigen::Index j = 0; j < part.states; ++j) {
        transitions(dst, state + j) = a(src, part.first_state + j);
        kept += a(src, part.first_state + j);
      }
      // Mass to dropped states or to the primitive's exit stays in the state.
      transitions(dst, dst) += std::max(0.0, 1.0 - kept);
    }
    generalized.middleRows(frame, part.frames) =
        p.generalized.middleRows(part.first_frame, part.frames);
    state += part.states;
    frame += part.frames;
  }
  // Rows renormalised against the rounding of the sums above.
  for (Eigen::Index i = 0; i < total_states; ++i) transitions.row(i) /= transitions.row(i).sum();
  // The stream may reach the predictor anywhere in the window (it is rebuilt
  // mid-motion as the current primitive changes): a uniform start.
  const Eigen::VectorXd initial =
      Eigen::VectorXd::Constant(total_states, 1.0 / static_cast<double>(total_states));
  WindowModel w{
      .hmm = models::Hmm<models::GaussianDiagEmission>(
          models::StateChain(initial, std::move(transitions)),
          models::GaussianDiagEmission(std::move(means), std::move(variances))),
      .joint = std::move(joint),
      .generalized = std::move(generalized),
      .generalized_states = {},
      .state_part = std::move(state_part),
      .part_first_state = part_first_state,
      .part_states = part_states,
      .part_first_frame = part_first_frame,
      .part_frames = part_frames,
  };
  const ConstFramesView g(w.generalized.data(), w.generalized.rows(), w.generalized.cols());
  models::ViterbiPath path = w.hmm.Decode(g);
  if (!std::isfinite(path.log_probability)) {
    throw InvalidArgument(
        "window model: no path of the window HMM explains its generalized output");
  }
  w.generalized_states = std::move(path.states);
  return w;
}

namespace {

const PredictOptions& CheckOptions(const PredictOptions& o, Eigen::Index dimensions) {
  if (o.window < 1) {
    throw InvalidArgument(fmt::format("predict: window must be >= 1 frame, found {}", o.window));
  }
  if (!std::isfinite(o.horizon) || o.horizon < 0) {
    throw InvalidArgument(
        fmt::format("predict: horizon must be finite and >= 0 frames, found {}", o.horizon));
  }
  if (o.velocity_frames < 1) {
    throw InvalidArgument(
        fmt::format("predict: velocity_frames must be >= 1, found {}", o.velocity_frames));
  }
  if (!(o.min_velocity_factor > 0 && o.min_velocity_factor <= 1 && o.max_velocity_factor >= 1 &&
        std::isfinite(o.max_velocity_factor))) {
    throw InvalidArgument(fmt::format(
        "predict: expected velocity factor bounds 0 < min <= 1 <= max (finite), found [{}, {}]",
        o.min_velocity_factor, o.max_velocity_factor));
  }
  if (!(o.min_twist >= 0) || !std::isfinite(o.min_twist)) {
    throw InvalidArgument(
        fmt::format("predict: min_twist must be finite and >= 0, found {}", o.min_twist));
  }
  if (!(o.direct_twist_scale > 0) || !std::isfinite(o.direct_twist_scale)) {
    throw InvalidArgument(fmt::format(
        "predict: direct_twist_scale must be finite and > 0, found {}", o.direct_twist_scale));
  }
  if (PredictionAnchorName(o.anchor).empty()) {
    throw InvalidArgument(
        fmt::format("predict: expected an anchor model, observed or blend, found {}",
                    static_cast<int>(o.anchor)));
  }
  for (const auto* dims : {&o.twist_dimensions, &o.direct_twist_dimensions}) {
    for (Eigen::Index k : *dims) {
      if (k < 0 || k >= dimensions) {
        throw InvalidArgument(fmt::format(
            "predict: twist dimension {} is outside the frame's [0, {})", k, dimensions));
      }
    }
  }
  return o;
}

std::vector<Eigen::Index> OutputDimensions(Eigen::Index d) {
  std::vector<Eigen::Index> out(static_cast<size_t>(d));
  for (Eigen::Index k = 0; k < d; ++k) out[static_cast<size_t>(k)] = k + 1;
  return out;
}

}  // namespace

MotionPredictor::MotionPredictor(const WindowModel& model, const PredictOptions& options)
    : model_(&model),
      options_(CheckOptions(options, model.generalized.cols())),
      gmr_(model.joint, {0}, OutputDimensions(model.generalized.cols())),
      viterbi_(model.hmm.chain(), options.window) {
  const Eigen::Index d = model.generalized.cols();
  if (options_.twist_dimensions.empty() && options_.direct_twist_dimensions.empty()) {
    for (Eigen::Index k = 0; k < d; ++k) options_.twist_dimensions.push_back(k);
  }
  // t_sc: where each state begins on the generalized state sequence; a state
  // the sequence skips begins at its joint time mean.
  const Eigen::Index n = model.hmm.num_states();
  const auto frames = static_cast<int64_t>(model.generalized_states.size());
  state_start_.assign(static_cast<size_t>(n), -1);
  for (int64_t t = frames - 1; t >= 0; --t) state_start_[model.generalized_states[t]] = t;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (state_start_[i] < 0) {
      state_start_[i] = std::clamp<int64_t>(std::llround(model.joint.means[i](0)), 0, frames - 1);
    }
  }
  recent_.resize(options_.velocity_frames + 1, d);
}

void MotionPredictor::Reset() {
  viterbi_.Reset();
  recent_count_ = 0;
  velocity_factor_ = 1.0;
}

Eigen::VectorXd MotionPredictor::GeneralizedAt(double t) const {
  // Linear interpolation of the generalized output, held at its ends.
  const FrameMatrix& g = model_->generalized;
  const double last = static_cast<double>(g.rows() - 1);
  t = std::clamp(t, 0.0, last);
  const auto i = static_cast<Eigen::Index>(std::floor(t));
  const Eigen::Index j = std::min<Eigen::Index>(i + 1, g.rows() - 1);
  const double f = t - static_cast<double>(i);
  return (1.0 - f) * g.row(i).transpose() + f * g.row(j).transpose();
}

Eigen::VectorXd MotionPredictor::Twist(const FrameMatrix& rows, double end) const {
  // The twist over the last m + 1 rows of `rows` (observed) when end < 0, else
  // over the generalized output at end - m .. end: a backward difference of
  // positions or a mean of velocities, on the twist dimensions only.
  const Eigen::Index count = end < 0 ? recent_count_ : options_.velocity_frames + 1;
  const Eigen::Index m = std::min<Eigen::Index>(options_.velocity_frames, count - 1);
  const auto& dims = options_.twist_dimensions;
  const auto& direct = options_.direct_twist_dimensions;
  const auto n_dims = static_cast<Eigen::Index>(dims.size());
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n_dims + static_cast<Eigen::Index>(direct.size()));
  // On the generalized output the span end - m .. end is kept inside the
  // window, so that the output held at an end does not read as a pause.
  if (end >= 0) {
    const double last = static_cast<double>(model_->generalized.rows() - 1);
    end = std::clamp(end, std::min(static_cast<double>(m), last), last);
  }
  auto value = [&](Eigen::Index back) -> Eigen::VectorXd {
    if (end < 0) return rows.row(count - 1 - back).transpose();
    return GeneralizedAt(end - static_cast<double>(back));
  };
  const Eigen::Index used = std::max<Eigen::Index>(m, 1);
  if (options_.twist_source == TwistSource::kDifferenced) {
    // A single frame has no difference yet: the differenced part stays 0.
    if (m >= 1) {
      const Eigen::VectorXd now = value(0), before = value(m);
      for (size_t k = 0; k < dims.size(); ++k) out(k) = (now(dims[k]) - before(dims[k])) / m;
    }
  }
  for (Eigen::Index b = 0; b < used; ++b) {
    const Eigen::VectorXd v = value(b);
    if (options_.twist_source == TwistSource::kDirect) {
      for (size_t k = 0; k < dims.size(); ++k) out(k) += v(dims[k]) / used;
    }
    for (size_t k = 0; k < direct.size(); ++k) {
      out(n_dims + k) += options_.direct_twist_scale * v(direct[k]) / used;
    }
  }
  return out;
}

MotionPredictor::Step MotionPredictor::Advance(const Eigen::Ref<const Eigen::VectorXd>& frame) {
  const Eigen::Index d = model_->generalized.cols();
  if (frame.size() != d) {
    throw InvalidArgument(
        fmt::format("predict: expected a frame of {} values, found {}", d, frame.size()));
  }
  if (!frame.allFinite()) {
    throw InvalidArgument(
        fmt::format("predict: frame {} has a value that is not finite", frames()));
  }
  const Eigen::VectorXd x = frame;
  model_->hmm.emission().LogLikelihood(ConstFramesView(x.data(), 1, d), loglik_);
  // Throws before any state changes if no window path reaches the frame.
  const models::ViterbiPath& path = viterbi_.Push(loglik_.row(0).transpose());

  const Eigen::Index capacity = recent_.rows();
  if (recent_count_ == capacity) {
    for (Eigen::Index r = 0; r + 1 < capacity; ++r) recent_.row(r) = recent_.row(r + 1);
  } else {
    ++recent_count_;
  }
  recent_.row(recent_count_ - 1) = x.transpose();

  Step step;
  step.state = path.states.back();
  int64_t n_sc = 0;
  for (auto it = path.states.rbegin(); it != path.states.rend() && *it == step.state; ++it) ++n_sc;
  step.t_sc = static_cast<double>(state_start_[step.state]);
  step.n_sc = static_cast<double>(n_sc);
  // x_l is taken from o^(t_c) (seed 004 section IV), and t_c depends on v_f:
  // the twist of the generalized output is read at t_c with the previous
  // frame's v_f, which changes slowly.
  const Eigen::VectorXd observed = Twist(recent_, -1.0);
  const Eigen::VectorXd learned = Twist(recent_, step.t_sc + step.n_sc / velocity_factor_);
  const double observed_norm = observed.norm(), learned_norm = learned.norm();
  if (observed_norm > options_.min_twist && learned_norm > options_.min_twist) {
    velocity_factor_ = std::clamp(learned_norm / observed_norm, options_.min_velocity_factor,
                                  options_.max_velocity_factor);
  }
  return step;
}

void MotionPredictor::Observe(const Eigen::Ref<const Eigen::VectorXd>& frame) { Advance(frame); }

Prediction MotionPredictor::Push(const Eigen::Ref<const Eigen::VectorXd>& frame) {
  const Step step = Advance(frame);
  const Eigen::Index d = model_->generalized.cols();
  const double t_sc = step.t_sc, n = step.n_sc;
  Prediction out;
  out.state = step.state;
  out.velocity_factor = velocity_factor_;
  out.t_c = t_sc + n / velocity_factor_;
  const double last = static_cast<double>(model_->generalized.rows() - 1);
  out.t_o = std::clamp((options_.horizon + n) / velocity_factor_ + t_sc, 0.0, last);
  generate::GmrPrediction at = gmr_.Predict(Eigen::VectorXd::Constant(1, out.t_o));
  // The current time index on the same axis, t_o(t_c) = t_c (eq. 2 with
  // L = 0), clamped as t_o is: the anchored mean moves the frame by the
  // generalized output's displacement between the two.
  const generate::GmrPrediction now =
      gmr_.Predict(Eigen::VectorXd::Constant(1, std::clamp(out.t_c, 0.0, last)));
  out.offset = frame - now.mean;
  out.mean = AnchoredMean(options_.anchor, at.mean, now.mean, now.covariance, frame);
  out.covariance = std::move(at.covariance);
  // The slope by a central difference of half a frame each side (one-sided
  // at the window's ends).
  const double lo = std::max(0.0, out.t_o - 0.5), hi = std::min(last, out.t_o + 0.5);
  if (hi > lo) {
    const Eigen::VectorXd up = gmr_.Predict(Eigen::VectorXd::Constant(1, hi)).mean;
    const Eigen::VectorXd down = gmr_.Predict(Eigen::VectorXd::Constant(1, lo)).mean;
    out.rate = (up - down) / ((hi - lo) * velocity_factor_);
  } else {
    out.rate = Eigen::VectorXd::Zero(d);
  }
  out.primitive = model_->state_part[out.state];
  return out;
}

std::string_view PredictionAnchorName(PredictionAnchor anchor) {
  for (const auto& [name, a] : kPredictionAnchorNames) {
    if (a == anchor) return name;
  }
  return {};
}

Eigen::VectorXd AnchoredMean(PredictionAnchor anchor, const Eigen::VectorXd& model_mean,
                             const Eigen::VectorXd& now_mean, const Eigen::MatrixXd& now_covariance,
                             const Eigen::VectorXd& frame) {
  // kObserved: x_t + (mu(t_o) - mu(t_c)) = mu(t_o) + (x_t - mu(t_c)).
  const Eigen::VectorXd offset = frame - now_mean;
  switch (anchor) {
    case PredictionAnchor::kModel:
      return model_mean;
    case PredictionAnchor::kObserved:
      return model_mean + offset;
    case PredictionAnchor::kBlend:
      break;
  }
  Eigen::VectorXd out = model_mean;
  for (Eigen::Index k = 0; k < out.size(); ++k) {
    // w = 1 at the model's output, 0 far outside its spread; a zero variance
    // (never from the GMR, whose variances are floored) weighs only the
    // exact output as the model's.
    const double v = now_covariance(k, k), e = offset(k);
    const double w = v > 0 ? std::exp(-0.5 * e * e / v) : (e == 0 ? 1.0 : 0.0);
    out(k) += (1.0 - w) * e;
  }
  return out;
}

std::vector<Prediction> PredictSequence(const WindowModel& model, ConstFramesView frames,
                                        const PredictOptions& options) {
  MotionPredictor predictor(model, options);
  std::vector<Prediction> out;
  out.reserve(static_cast<size_t>(frames.rows()));
  for (Eigen::Index t = 0; t < frames.rows(); ++t)
    out.push_back(predictor.Push(frames.row(t).transpose()));
  return out;
}

}  // namespace apprentice::assist
