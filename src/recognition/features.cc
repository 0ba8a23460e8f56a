// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/features.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/features/steps.h"

namespace apprentice::recognition {

namespace {

constexpr std::string_view kDposSuffix = "+dpos";

// The 20 channels per arm pair that the scikit-learn baseline of issue 6 and
// seed 001's "positions and velocities" recipe use: positions, linear and
// rotational velocities and the gripper angle.
std::vector<std::string> ArmPatterns(const std::string& arm, bool rotations) {
  std::vector<std::string> out = {arm + "_*_pos_?"};
  if (rotations) out.push_back(arm + "_*_rot_r??");
  out.push_back(arm + "_*_lin_vel_?");
  out.push_back(arm + "_*_rot_vel_?");
  out.push_back(arm + "_*_gripper_angle");
  return out;
}

std::string BaseSet(const std::string& set) {
  if (set.ends_with(kDposSuffix)) return set.substr(0, set.size() - kDposSuffix.size());
  return set;
}

}  // namespace

std::vector<std::string> FeatureSetNames() {
  return {"seed001", "slave", "slave+master", "all", "seed001+dpos"};
}

std::vector<std::string> FeatureSetPatterns(const std::string& set) {
  const std::string base = BaseSet(set);
  if (base == "seed001") return ArmPatterns("slave", false);
  if (base == "slave") return ArmPatterns("slave", true);
  if (base == "slave+master") {
    std::vector<std::string> out = ArmPatterns("slave", false);
    for (auto& p : ArmPatterns("master", false)) out.push_back(std::move(p));
    return out;
  }
  if (base == "all") return {"*"};
  throw InvalidArgument(fmt::format(
      "feature set: expected seed001, slave, slave+master or all (optionally with +dpos), found {}",
      QuoteFound(set)));
}

io::Json FeaturePipelineSpec(const FeatureOptions& options) {
  io::Json steps = io::Json::array();
  steps.push_back({{"select", {{"keep", FeatureSetPatterns(options.set)}}}});
  if (options.median_window > 0) {
    if (options.median_window % 2 == 0 || options.median_repeat < 1) {
      throw InvalidArgument(fmt::format(
          "median filter: expected an odd window and repeat >= 1, found window {} repeat {}",
          options.median_window, options.median_repeat));
    }
    // seed 001 section 4.3: "The length of the filter was 7 and it was applied twice."
    steps.push_back(
        {{"median", {{"window", options.median_window}, {"repeat", options.median_repeat}}}});
  }
  if (options.gaussian_sigma < 0) {
    throw InvalidArgument(
        fmt::format("gaussian sigma: expected >= 0, found {}", options.gaussian_sigma));
  }
  // seed 001 section 4.3: a Gaussian filter against the remaining noise (here on
  // every channel: the measured velocities are as noisy as the positions).
  if (options.gaussian_sigma > 0) {
    steps.push_back({{"gaussian", {{"sigma", options.gaussian_sigma}}}});
  }
  if (options.set.ends_with(kDposSuffix)) {
    // seed 001 section 4.3: velocity "by time differences between two consecutive time instants".
    steps.push_back({{"velocity", {{"append", true}, {"channels", {"*_pos_?"}}}}});
  }
  if (options.scaling == "min-max" || options.scaling == "z-score") {
    steps.push_back({{"scale", {{"type", options.scaling}}}});
  } else if (options.scaling != "none") {
    throw InvalidArgument(fmt::format("scaling: expected min-max, z-score or none, found {}",
                                      QuoteFound(options.scaling)));
  }
  const auto modes = TrialNormalisationNames();
  if (std::find(modes.begin(), modes.end(), options.trial_normalisation) == modes.end()) {
    throw InvalidArgument(
        fmt::format("trial normalisation: expected none, center or z-score, found {}",
                    QuoteFound(options.trial_normalisation)));
  }
  for (int k : options.context_offsets) {
    if (k < 1) {
      throw InvalidArgument(fmt::format("context offset: expected an integer >= 1, found {}", k));
    }
  }
  return steps;
}

io::Json FeatureOptionsToJson(const FeatureOptions& options) {
  return {{"set", options.set},
          {"scaling", options.scaling},
          {"median_window", options.median_window},
          {"median_repeat", options.median_repeat},
          {"gaussian_sigma", options.gaussian_sigma},
          {"context_offsets", options.context_offsets},
          {"trial_normalisation", options.trial_normalisation},
          {"trial_normalisation_channels", options.trial_normalisation_channels},
          {"stream", options.stream}};
}

FeatureOptions FeatureOptionsFromJson(const io::JsonValue& json) {
  json.CheckKeys({"set", "scaling", "median_window", "median_repeat", "gaussian_sigma",
                  "context_offsets", "trial_normalisation", "trial_normalisation_channels",
                  "stream"});
  FeatureOptions o;
  o.set = json.At("set").Name();
  o.scaling = json.At("scaling").Name();
  o.median_window = static_cast<int>(json.At("median_window").Int(0, 1 << 20));
  o.median_repeat = static_cast<int>(json.At("median_repeat").Int(0, 1 << 20));
  o.gaussian_sigma = json.At("gaussian_sigma").Number();
  const io::JsonValue offsets = json.At("context_offsets");
  for (size_t k = 0; k < offsets.ArraySize(); ++k) {
    o.context_offsets.push_back(static_cast<int>(offsets.At(k).Int(1, INT32_MAX)));
  }
  const io::JsonValue mode = json.At("trial_normalisation");
  o.trial_normalisation = mode.String();
  const auto modes = TrialNormalisationNames();
  if (std::find(modes.begin(), modes.end(), o.trial_normalisation) == modes.end()) {
    mode.Fail(fmt::format("expected one of {}, found {}", fmt::join(modes, ", "),
                          QuoteFound(o.trial_normalisation)));
  }
  o.trial_normalisation_channels = json.At("trial_normalisation_channels").Strings();
  o.stream = json.At("stream").String();
  try {
    FeaturePipelineSpec(o);
  } catch (const InvalidArgument& e) {
    json.Fail(e.what());
  }
  return o;
}

std::vector<std::string> TrialNormalisationNames() { return {"none", "center", "z-score"}; }

FrameMatrix NormaliseTrial(const FrameMatrix& frames, const std::string& mode,
                           const std::vector<Eigen::Index>& columns) {
  if (mode != "none" && mode != "center" && mode != "z-score") {
    throw InvalidArgument(fmt::format(
        "trial normalisation: expected none, center or z-score, found {}", QuoteFound(mode)));
  }
  FrameMatrix out = frames;
  if (mode == "none" || frames.rows() == 0) return out;
  const auto t_count = static_cast<double>(frames.rows());
  for (Eigen::Index c : columns) {
    if (c < 0 || c >= frames.cols()) {
      throw InvalidArgument(fmt::format(
          "trial normalisation: expected a column in [0, {}), found {}", frames.cols(), c));
    }
    const double mean = frames.col(c).sum() / t_count;
    out.col(c).array() -= mean;
    if (mode == "z-score") {
      const double sd = std::sqrt(out.col(c).squaredNorm() / t_count);
      // A constant channel carries no scale: centred only, never divided by ~0.
      if (sd > 1e-12) out.col(c) /= sd;
    }
  }
  return out;
}

FrameFeatures::FrameFeatures(features::Pipeline pipeline, FeatureOptions options)
    : pipeline_(std::move(pipeline)), options_(std::move(options)) {
  APPRENTICE_DEMAND(pipeline_.fitted());
  if (options_.trial_normalisation == "none") return;
  const auto& channels = pipeline_.output_channels();
  for (size_t c = 0; c < channels.size(); ++c) {
    const bool match =
        options_.trial_normalisation_channels.empty() ||
        std::any_of(options_.trial_normalisation_channels.begin(),
                    options_.trial_normalisation_channels.end(),
                    [&](const std::string& p) { return features::MatchGlob(p, channels[c].name); });
    if (match) normalised_columns_.push_back(static_cast<Eigen::Index>(c));
  }
  if (normalised_columns_.empty()) {
    throw InvalidArgument(fmt::format(
        "trial normalisation channels: expected patterns matching a feature channel, found {}",
        QuoteFound(fmt::format("{}", fmt::join(options_.trial_normalisation_channels, ",")))));
  }
}

FrameMatrix FrameFeatures::Apply(const TimeSeries& series) const {
  const TimeSeries out = pipeline_.Apply(series);
  // Per-trial statistics after the global scaling (centring commutes with the
  // min-max scaling, see docs/recognition.md section 2), before the context stacking so
  // the appended frames are normalised with the trial's own statistics too.
  if (options_.trial_normalisation == "none") {
    if (options_.context_offsets.empty()) return out.frames();
    return StackContext(out.frames(), options_.context_offsets);
  }
  FrameMatrix x = NormaliseTrial(out.frames(), options_.trial_normalisation, normalised_columns_);
  if (options_.context_offsets.empty()) return x;
  return StackContext(x, options_.context_offsets);
}

FrameMatrix FrameFeatures::Apply(const Demonstration& demonstration) const {
  return Apply(options_.stream.empty() ? demonstration.primary_stream()
                                       : demonstration.stream(options_.stream));
}

Eigen::Index FrameFeatures::dimension() const {
  const auto d = static_cast<Eigen::Index>(pipeline_.output_channels().size());
  return d * static_cast<Eigen::Index>(1 + 2 * options_.context_offsets.size());
}

io::Json FrameFeatures::ToJson() const {
  return {{"options", FeatureOptionsToJson(options_)},
          {"pipeline", features::PipelineToJson(pipeline_)}};
}

FrameMatrix StackContext(const FrameMatrix& frames, const std::vector<int>& offsets) {
  const Eigen::Index t_count = frames.rows(), d = frames.cols();
  FrameMatrix out(t_count, d * static_cast<Eigen::Index>(1 + 2 * offsets.size()));
  out.leftCols(d) = frames;
  for (size_t j = 0; j < offsets.size(); ++j) {
    const Eigen::Index k = offsets[j];
    const Eigen::Index before = d * static_cast<Eigen::Index>(1 + 2 * j);
    for (Eigen::Index t = 0; t < t_count; ++t) {
      // Edges clamped: the first and last frames stand in for frames outside the trial.
      out.row(t).segment(before, d) = frames.row(std::max<Eigen::Index>(t - k, 0));
      out.row(t).segment(before + d, d) = frames.row(std::min<Eigen::Index>(t + k, t_count - 1));
    }
  }
  return out;
}

FrameFeatures FitFrameFeatures(const Dataset& dataset, const std::vector<size_t>& train,
                               const FeatureOptions& options) {
  if (train.empty()) {
    throw InvalidArgument("feature fit: expected at least one training trial, found none");
  }
  const io::Json spec = FeaturePipelineSpec(options);
  const io::JsonDocument doc(spec, "<feature set " + options.set + ">");
  features::Pipeline pipeline = features::Pipeline::FromSpec(doc.root());
  auto series = [&](size_t i) -> const TimeSeries& {
    const Demonstration& d = dataset[train[i]];
    return options.stream.empty() ? d.primary_stream() : d.stream(options.stream);
  };
  // The feature set's windows against the training trials, before anything
  // is allocated (issue 15: a window longer than every trial is refused).
  std::vector<features::SeriesLength> lengths;
  lengths.reserve(train.size());
  for (size_t i = 0; i < train.size(); ++i) lengths.push_back(features::LengthOf(series(i)));
  pipeline.CheckLengths(lengths, "fitted on");
  pipeline.Fit(series(0).channels(), train.size(), [&](size_t i) { return series(i); });
  return FrameFeatures(std::move(pipeline), options);
}

}  // namespace apprentice::recognition
