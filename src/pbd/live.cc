// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/live.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/pbd/process.h"

namespace apprentice::pbd {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

}  // namespace

void Validate(const LiveOptions& o) {
  if (!std::isfinite(o.window_s) || !(o.window_s > 0)) {
    throw InvalidArgument(
        fmt::format("window_s: expected a finite number of seconds > 0, found {}", o.window_s));
  }
  if (!std::isfinite(o.lag_s) || o.lag_s < 0) {
    throw InvalidArgument(
        fmt::format("lag_s: expected a finite number of seconds >= 0, found {}", o.lag_s));
  }
  if (!std::isfinite(o.edge_s) || o.edge_s < 0) {
    throw InvalidArgument(
        fmt::format("edge_s: expected a finite number of seconds >= 0, found {}", o.edge_s));
  }
  // Every operation start must pass through a window's commit zone
  // [from + edge_s, now - lag_s) as the window slides.
  if (!(o.lag_s + o.edge_s < o.window_s)) {
    throw InvalidArgument(
        fmt::format("window_s: expected more than lag_s + edge_s = {} s, found {} s",
                    o.lag_s + o.edge_s, o.window_s));
  }
  if (o.every_steps < 1) {
    throw InvalidArgument(
        fmt::format("every_steps: expected an integer >= 1, found {}", o.every_steps));
  }
  if (o.confirmations < 1) {
    throw InvalidArgument(
        fmt::format("confirmations: expected an integer >= 1, found {}", o.confirmations));
  }
  primitives::Validate(o.streams);
}

LiveSegmenter::LiveSegmenter(ObjectModel model, ObjectSpec object, Workbench workbench,
                             const primitives::Thresholds& thresholds, const LiveOptions& options)
    : LiveSegmenter(std::make_shared<const ObjectModel>(std::move(model)),
                    std::make_shared<const ObjectSpec>(std::move(object)),
                    std::make_shared<const Workbench>(std::move(workbench)), thresholds, options) {}

LiveSegmenter::LiveSegmenter(std::shared_ptr<const ObjectModel> model,
                             std::shared_ptr<const ObjectSpec> object,
                             std::shared_ptr<const Workbench> workbench,
                             const primitives::Thresholds& thresholds, const LiveOptions& options)
    : model_(std::move(model)),
      object_(std::move(object)),
      workbench_(std::move(workbench)),
      options_(options),
      streams_(thresholds, options.streams) {
  if (!model_ || !object_ || !workbench_) {
    throw InvalidArgument("LiveSegmenter: expected a model, an object and a workbench, found null");
  }
  Validate(options_);
  for (const std::string& code : model_->operations()) {
    object_->operation(code);  // throws naming the object's codes
  }
  (void)object_->LengthFor(options_.variant);  // throws naming the object's variants
  for (const std::string& v : model_->variables()) stream_of_.push_back(streams_.StreamIndex(v));
  weights_ = model_->NormalisedWeights();
  for (const std::string& v : model_->variables()) window_.variables[v];
  Reset();
}

void LiveSegmenter::Reset() {
  streams_.Reset();
  recording_ = PrimitiveRecording{.id = "live", .variant = options_.variant};
  step_times_.clear();
  for (const std::string& name : streams_.stream_names()) recording_.variables[name];
  window_.id = "live-window";
  window_.variant = options_.variant;
  segmentation_ = Segmentation{};
  committed_.clear();
  newly_committed_.clear();
  candidates_.clear();
  next_candidates_.clear();
  segmentations_ = 0;
  steps_at_last_segmentation_ = 0;
  started_ = false;
}

std::vector<ProcessStep> LiveSegmenter::RunningPlan() const {
  std::vector<ProcessStep> plan;
  plan.reserve(committed_.size());
  for (const SegmentedOperation& op : committed_) {
    plan.push_back({.operation = model_->operations()[static_cast<size_t>(op.operation)],
                    .location = op.location});
  }
  return plan;
}

void LiveSegmenter::Absorb(const primitives::LiveUpdate& update) {
  // The recording ToRecording would build, grown as the streams become final.
  for (const primitives::LiveStep& step : update.steps) {
    if (!started_) {
      recording_.start_s = recording_.end_s = step.time;
      started_ = true;
    }
    step_times_.push_back(step.time);
    // Without a position sensor the sample's position is the neutral 0 of
    // StreamingPrimitives: no hand coordinates, as ToRecording.
    if (streams_.options().sensors.position) {
      recording_.hand_times.push_back(step.time);
      recording_.hand_positions.push_back(step.sample.position);
    }
    recording_.end_s = std::max(recording_.end_s, step.time);
  }
  const std::vector<std::string>& names = streams_.stream_names();
  for (const primitives::LiveEvent& e : update.events) {
    SymbolSequence& seq = recording_.variables[names[static_cast<size_t>(e.stream)]];
    seq.symbols.push_back(e.event.symbol);
    seq.times.push_back(e.event.time);
    recording_.start_s = std::min(recording_.start_s, e.event.time);
    recording_.end_s = std::max(recording_.end_s, e.event.time);
  }
}

const std::vector<SegmentedOperation>& LiveSegmenter::Push(const primitives::RawFrame& frame) {
  newly_committed_.clear();
  Absorb(streams_.Push(frame));
  const double now = streams_.complete_until();
  if (!started_ || !std::isfinite(now)) return newly_committed_;
  // Steps final before now; segment once every_steps of them are new, and not
  // before an operation could be older than the lag.
  const auto final_steps = static_cast<size_t>(
      std::lower_bound(step_times_.begin(), step_times_.end(), now) - step_times_.begin());
  if (final_steps < steps_at_last_segmentation_ + static_cast<size_t>(options_.every_steps)) {
    return newly_committed_;
  }
  if (now - recording_.start_s <= options_.lag_s) return newly_committed_;
  steps_at_last_segmentation_ = final_steps;
  SegmentWindow(now, false);
  return newly_committed_;
}

const std::vector<SegmentedOperation>& LiveSegmenter::Finish(std::optional<double> end_s) {
  newly_committed_.clear();
  Absorb(streams_.Finish(end_s));
  if (!started_) return newly_committed_;
  SegmentWindow(kInfinity, true);
  // The last operation ends with the recording (seed 003 Algorithm 1's rule).
  if (!committed_.empty()) committed_.back().end_s = recording_.end_s;
  if (!newly_committed_.empty()) newly_committed_.back().end_s = recording_.end_s;
  return newly_committed_;
}

void LiveSegmenter::BuildWindow(double from, double now) {
  // The recording restricted to [from, now): the steps and events in it, and
  // for every variable the symbol in force at `from` (its last event before
  // it) re-timed to `from`, so that the window reads as a recording that
  // starts there.
  window_.hand_times.clear();
  window_.hand_positions.clear();
  const auto& times = step_times_;
  const bool located = streams_.options().sensors.position;
  const auto first = std::lower_bound(times.begin(), times.end(), from) - times.begin();
  const auto last = std::lower_bound(times.begin(), times.end(), now) - times.begin();
  double end = from;
  for (auto k = first; k < last; ++k) {
    if (located) {
      window_.hand_times.push_back(times[static_cast<size_t>(k)]);
      window_.hand_positions.push_back(recording_.hand_positions[static_cast<size_t>(k)]);
    }
    end = std::max(end, times[static_cast<size_t>(k)]);
  }
  const std::vector<std::string>& names = streams_.stream_names();
  for (size_t j = 0; j < stream_of_.size(); ++j) {
    const SymbolSequence& all = recording_.variables.at(names[static_cast<size_t>(stream_of_[j])]);
    SymbolSequence& seq = window_.variables.at(model_->variables()[j]);
    seq.symbols.clear();
    seq.times.clear();
    auto begin = std::lower_bound(all.times.begin(), all.times.end(), from) - all.times.begin();
    const auto stop = std::lower_bound(all.times.begin(), all.times.end(), now) - all.times.begin();
    if (begin > 0 && (begin == stop || all.times[static_cast<size_t>(begin)] > from)) {
      seq.symbols.push_back(all.symbols[static_cast<size_t>(begin - 1)]);
      seq.times.push_back(from);
    }
    for (auto i = begin; i < stop; ++i) {
      seq.symbols.push_back(all.symbols[static_cast<size_t>(i)]);
      seq.times.push_back(all.times[static_cast<size_t>(i)]);
      end = std::max(end, all.times[static_cast<size_t>(i)]);
    }
  }
  window_.start_s = from;
  window_.end_s = end;
}

void LiveSegmenter::SegmentWindow(double now, bool final) {
  const double end = final ? recording_.end_s : now;
  const double from = std::max(recording_.start_s, end - options_.window_s);
  BuildWindow(from, final ? kInfinity : now);
  // ComputeTimelines needs a symbol in a variable that has a weight.
  bool any = false;
  for (size_t j = 0; j < stream_of_.size(); ++j) {
    any = any || (weights_[j] > 0 && window_.variables.at(model_->variables()[j]).size() > 0);
  }
  if (!any) return;
  segmentation_ = Segment(ComputeTimelines(*model_, window_), window_.end_s, options_.segment);
  AssignLocations(segmentation_, window_, *model_, *object_, *workbench_,
                  options_.segment.location_rule);
  ++segmentations_;
  const bool truncated = from > recording_.start_s;
  next_candidates_.clear();
  for (const SegmentedOperation& op : segmentation_.operations) {
    // How many consecutive windows have found this operation.
    int windows = 1;
    for (const Candidate& c : candidates_) {
      if (c.operation == op.operation && std::abs(c.start_s - op.start_s) <= options_.lag_s / 2) {
        windows = std::max(windows, c.windows + 1);
      }
    }
    next_candidates_.push_back(
        {.operation = op.operation, .start_s = op.start_s, .windows = windows});
    if (!final && windows < options_.confirmations) continue;
    // Too recent: the fit after it has not settled.
    if (!final && !(op.start_s < now - options_.lag_s)) continue;
    // At a cut window's start, the cut may look like a start.
    if (truncated && op.start_s < from + options_.edge_s) continue;
    // The plan only grows at its end.
    if (!committed_.empty() && !(op.start_s > committed_.back().start_s)) continue;
    // The same operation seen again, its start moved by the sliding fit.
    const bool duplicate =
        std::any_of(committed_.begin(), committed_.end(), [&](const SegmentedOperation& c) {
          return c.operation == op.operation &&
                 std::abs(c.start_s - op.start_s) <= options_.lag_s / 2;
        });
    if (duplicate) continue;
    if (!committed_.empty()) committed_.back().end_s = op.start_s;
    committed_.push_back(op);
    newly_committed_.push_back(op);
  }
  std::swap(candidates_, next_candidates_);
}

ActionPlan LivePlan(const LiveSegmenter& live, const ObjectSpec& object,
                    const Eigen::MatrixXd& confusion) {
  std::vector<int32_t> seg;
  std::vector<std::string> locations;
  for (const auto& op : live.committed()) {
    seg.push_back(op.operation);
    locations.push_back(op.location);
  }
  const ProcessClassification c = ClassifyProcess(seg, locations, object, confusion);
  Segmentation segmentation;
  segmentation.operations = live.committed();
  return MakeActionPlan(object, segmentation, c, live.recording());
}

}  // namespace apprentice::pbd
