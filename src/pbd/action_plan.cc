// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/action_plan.h"

#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/io/model_file.h"

namespace apprentice::pbd {

namespace {

const OperationSpec& OperationAt(const ObjectSpec& object, int32_t index, std::string_view what) {
  if (index < 0 || static_cast<size_t>(index) >= object.operations.size()) {
    throw InvalidArgument(
        fmt::format("{}: expected an operation index in [0, {}) (the operations of {}), found {}",
                    what, object.operations.size(), object.name, index));
  }
  return object.operations[static_cast<size_t>(index)];
}

const std::vector<std::string>& BestProcess(const ObjectSpec& object,
                                            const ProcessClassification& c) {
  if (static_cast<size_t>(c.best) >= object.processes.size() ||
      static_cast<size_t>(c.best) >= c.matches.size()) {
    throw InvalidArgument(fmt::format(
        "process classification: expected a best process in [0, {}) (the processes of {}), found "
        "{}",
        object.processes.size(), object.name, c.best));
  }
  return object.processes[static_cast<size_t>(c.best)];
}

// A step from one segmented operation (times, score, location, actuation).
ActionStep FromSegmented(const ObjectSpec& object, const OperationSpec& planned,
                         const SegmentedOperation& s, const PrimitiveRecording& recording) {
  ActionStep step;
  step.operation = planned.code;
  step.name = planned.name;
  if (!s.location.empty()) step.location = s.location;
  step.start_s = s.start_s;
  step.end_s = s.end_s;
  step.score = s.score;
  step.detected = OperationAt(object, s.operation, "segmented operation").code;
  step.actuation_point =
      ActuationPointAt(recording, s.start_s, planned, ActuationLength(object, recording));
  return step;
}

io::Json OptionalString(const std::optional<std::string>& s) {
  return s ? io::Json(*s) : io::Json(nullptr);
}

io::Json OptionalNumber(const std::optional<double>& v, std::string_view what) {
  return v ? io::FiniteNumber(*v, what) : io::Json(nullptr);
}

std::optional<std::string> ReadOptionalName(const io::JsonValue& v) {
  if (v.is_null()) return std::nullopt;
  return v.Name();
}

std::optional<double> ReadOptionalNumber(const io::JsonValue& v) {
  if (v.is_null()) return std::nullopt;
  return v.Number();
}

double ReadUnit(const io::JsonValue& v) {
  const double d = v.Number();
  if (d < 0 || d > 1) v.Fail(fmt::format("expected a number in [0, 1], found {}", v.raw().dump()));
  return d;
}

}  // namespace

ActionPlan MakeActionPlan(const ObjectSpec& object, const Segmentation& segmentation,
                          const ProcessClassification& classification,
                          const PrimitiveRecording& recording) {
  ActionPlan plan;
  plan.object = object.name;
  plan.confidence = classification.confidence;
  const auto m = static_cast<int32_t>(segmentation.operations.size());
  if (classification.best < 0) {
    // Rejected (seed 003 Algorithm 2 line 25): the segmentation as it is.
    for (const SegmentedOperation& s : segmentation.operations) {
      const OperationSpec& op = OperationAt(object, s.operation, "segmented operation");
      plan.operations.push_back(FromSegmented(object, op, s, recording));
    }
    return plan;
  }
  const std::vector<std::string>& process = BestProcess(object, classification);
  plan.process = ObjectSpec::ProcessName(process);
  const ProcessMatch& match = classification.matches[static_cast<size_t>(classification.best)];
  for (size_t i = 0; i < process.size(); ++i) {
    const OperationSpec& op = object.operation(process[i]);
    const int32_t position = i < match.positions.size() ? match.positions[i] : -1;
    if (position > m) {
      throw InvalidArgument(fmt::format(
          "process match step {}: expected a position in [-1, {}] (the segmentation's {} "
          "operations), found {}",
          i, m, m, position));
    }
    if (position >= 0 && position < m) {
      ActionStep step = FromSegmented(
          object, op, segmentation.operations[static_cast<size_t>(position)], recording);
      // Line 26: the location of the matched segmented operation.
      if (i < match.locations.size() && !match.locations[i].empty()) {
        step.location = match.locations[i];
      }
      plan.operations.push_back(std::move(step));
    } else {
      plan.operations.push_back(ActionStep{.operation = op.code, .name = op.name});
    }
  }
  return plan;
}

ActionPlan MakeActionPlan(const ObjectSpec& object, const ProcessClassification& averaged) {
  ActionPlan plan;
  plan.object = object.name;
  plan.confidence = averaged.confidence;
  if (averaged.best < 0) return plan;
  const std::vector<std::string>& process = BestProcess(object, averaged);
  plan.process = ObjectSpec::ProcessName(process);
  const ProcessMatch& match = averaged.matches[static_cast<size_t>(averaged.best)];
  for (size_t i = 0; i < process.size(); ++i) {
    const OperationSpec& op = object.operation(process[i]);
    ActionStep step{.operation = op.code, .name = op.name};
    if (i < match.locations.size() && !match.locations[i].empty()) {
      step.location = match.locations[i];
    }
    plan.operations.push_back(std::move(step));
  }
  return plan;
}

io::Json ToJson(const ActionPlan& plan) {
  io::Json root = io::Json::object();
  root["format"] = kActionPlanFormat;
  root["version"] = kActionPlanVersion;
  root["object"] = plan.object;
  root["process"] = OptionalString(plan.process);
  root["confidence"] = io::FiniteNumber(plan.confidence, "action plan confidence");
  io::Json steps = io::Json::array();
  for (const ActionStep& s : plan.operations) {
    io::Json step = io::Json::object();
    step["operation"] = s.operation;
    step["name"] = s.name;
    step["location"] = OptionalString(s.location);
    step["start_s"] = OptionalNumber(s.start_s, "action plan start_s");
    step["end_s"] = OptionalNumber(s.end_s, "action plan end_s");
    step["score"] = OptionalNumber(s.score, "action plan score");
    step["detected"] = OptionalString(s.detected);
    step["actuation_point"] =
        s.actuation_point ? io::VectorToJson(*s.actuation_point, "action plan actuation point")
                          : io::Json(nullptr);
    steps.push_back(std::move(step));
  }
  root["operations"] = std::move(steps);
  return root;
}

ActionPlan ActionPlanFromJson(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (an action plan)");
  root.CheckKeys({"format", "version", "object", "process", "confidence", "operations"});
  io::CheckFormatHeader(root, kActionPlanFormat, kActionPlanVersion, "action plan");
  ActionPlan plan;
  plan.object = root.At("object").Name();
  plan.process = ReadOptionalName(root.At("process"));
  plan.confidence = ReadUnit(root.At("confidence"));
  const io::JsonValue steps = root.At("operations");
  const size_t n = steps.ArraySize();
  std::vector<std::string> codes;
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue s = steps.At(i);
    if (!s.is_object()) s.Fail("expected an action step object");
    s.CheckKeys({"operation", "name", "location", "start_s", "end_s", "score", "detected",
                 "actuation_point"});
    ActionStep step;
    step.operation = s.At("operation").Name();
    step.name = s.At("name").String();
    step.location = ReadOptionalName(s.At("location"));
    step.start_s = ReadOptionalNumber(s.At("start_s"));
    step.end_s = ReadOptionalNumber(s.At("end_s"));
    if (step.start_s.has_value() != step.end_s.has_value()) {
      s.At(step.start_s ? "end_s" : "start_s")
          .Fail("expected start_s and end_s both numbers or both null, found one of them null");
    }
    if (step.start_s && *step.end_s < *step.start_s) {
      s.At("end_s").Fail(
          fmt::format("expected a time >= start_s ({}), found {}", *step.start_s, *step.end_s));
    }
    step.score = ReadOptionalNumber(s.At("score"));
    step.detected = ReadOptionalName(s.At("detected"));
    if (const io::JsonValue a = s.At("actuation_point"); !a.is_null()) {
      const Eigen::VectorXd v = a.Vector(3);
      step.actuation_point = Eigen::Vector3d(v(0), v(1), v(2));
    }
    codes.push_back(step.operation);
    plan.operations.push_back(std::move(step));
  }
  if (plan.process && ObjectSpec::ProcessName(codes) != *plan.process) {
    steps.Fail(fmt::format("expected the operations of process {}, found {}", *plan.process,
                           QuoteFound(ObjectSpec::ProcessName(codes))));
  }
  return plan;
}

void WriteActionPlan(const std::string& path, const ActionPlan& plan) {
  io::WriteJsonFile(path, ToJson(plan));
}

ActionPlan ReadActionPlan(const std::string& path) {
  return ActionPlanFromJson(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

}  // namespace apprentice::pbd
