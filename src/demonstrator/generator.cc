// SPDX-License-Identifier: Apache-2.0
#include "apprentice/demonstrator/generator.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/demonstrator/scripts.h"
#include "apprentice/demonstrator/sensors.h"
#include "apprentice/demonstrator/subject.h"

namespace apprentice::demonstrator {

namespace {

// One recording to make.
struct Job {
  const pbd::ObjectSpec* object = nullptr;
  bool is_process = false;
  std::vector<std::string> steps;  // the intended operations
  int subject = 0;
  int trial = 0;
  uint64_t index = 0;          // within (object, kind): with the seed, the whole random stream
  uint64_t configuration = 0;  // processes: with the seed, the locations
  std::string kind;            // "operation G" or "process"
  std::string id;
};

std::string Join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? std::string(separator) : "") + items[i];
  return out;
}

void CheckOptions(const DemonstratorConfig& config, const GenerateOptions& o) {
  const auto profiles = static_cast<int>(config.subjects.size());
  if (o.subjects < 1 || o.subjects > profiles) {
    throw InvalidArgument(fmt::format(
        "demonstrator subjects: expected 1 to {} (the configuration's subject profiles), found {}",
        profiles, o.subjects));
  }
  if (o.demos_per_operation < 0) {
    throw InvalidArgument(
        fmt::format("demonstrator demos_per_operation: expected a count >= 0, found {}",
                    o.demos_per_operation));
  }
  if (o.processes_per_object < 0) {
    throw InvalidArgument(
        fmt::format("demonstrator processes_per_object: expected a count >= 0, found {}",
                    o.processes_per_object));
  }
  if (o.process_repetitions < 1) {
    throw InvalidArgument(
        fmt::format("demonstrator process_repetitions: expected a count >= 1, found {}",
                    o.process_repetitions));
  }
}

void CheckWorkbench(const pbd::Workbench& bench) {
  if (bench.areas.empty()) {
    throw InvalidArgument("demonstrator: expected a workbench with location areas, found none");
  }
  for (const auto& a : bench.areas) {
    // The scripts place objects at random points of a disc (PointInDisc).
    if (a.shape != pbd::AreaShape::kDisc) {
      throw InvalidArgument(fmt::format(
          "demonstrator: area {}: expected a disc (the demonstrator places objects in discs), "
          "found a rectangle or polygon",
          QuoteFound(a.name)));
    }
    if (!a.centre.allFinite() || !(a.radius_m > 0) || !std::isfinite(a.radius_m)) {
      throw InvalidArgument(fmt::format(
          "demonstrator: area {}: expected a finite centre and a radius > 0, found radius {}",
          QuoteFound(a.name), a.radius_m));
    }
  }
}

// Everything the scripts will rely on, checked before the parallel loop so
// that nothing throws inside it.
void CheckObject(const DemonstratorConfig& config, const pbd::ObjectSpec& object) {
  config.object(object.name);  // throws naming the profiles
  if (!(object.length_m > 0) || !std::isfinite(object.length_m)) {
    throw InvalidArgument(fmt::format("demonstrator: object {}: expected a length > 0 m, found {}",
                                      object.name, object.length_m));
  }
  const auto& known = KnownOperations();
  std::vector<std::string> codes;
  for (const auto& op : object.operations) {
    if (std::find(known.begin(), known.end(), op.code) == known.end()) {
      throw InvalidArgument(fmt::format(
          "demonstrator: object {}: operation {} has no motion script, expected one of: {}",
          object.name, QuoteFound(op.code), Join(known, ", ")));
    }
    if (!op.calibration.allFinite()) {
      throw InvalidArgument(
          fmt::format("demonstrator: object {}: operation {}: expected a finite calibration vector",
                      object.name, op.code));
    }
    codes.push_back(op.code);
  }
  for (const auto& process : object.processes) {
    if (process.empty()) {
      throw InvalidArgument(fmt::format(
          "demonstrator: object {}: expected processes of at least one operation, found an empty "
          "one",
          object.name));
    }
    for (const auto& code : process) {
      if (std::find(codes.begin(), codes.end(), code) == codes.end()) {
        throw InvalidArgument(fmt::format(
            "demonstrator: object {}: process {} names operation {}, expected one of: {}",
            object.name, Join(process, "-"), QuoteFound(code), Join(codes, ", ")));
      }
    }
  }
}

void Check(const DemonstratorConfig& config, const pbd::Catalogue& catalogue,
           const pbd::ObjectSpec& object, const GenerateOptions& options) {
  Validate(config);
  CheckOptions(config, options);
  CheckWorkbench(catalogue.workbench);
  CheckObject(config, object);
}

std::vector<Job> OperationJobs(const DemonstratorConfig& config, const pbd::ObjectSpec& object,
                               const GenerateOptions& options) {
  std::vector<Job> jobs;
  const int subjects = options.subjects;
  for (const auto& op : object.operations) {
    uint64_t index = 0;
    for (int s = 0; s < subjects; ++s) {
      // demos_per_operation spread evenly, the first subjects taking the rest.
      const int trials =
          options.demos_per_operation / subjects + (s < options.demos_per_operation % subjects);
      for (int trial = 0; trial < trials; ++trial) {
        jobs.push_back({.object = &object,
                        .is_process = false,
                        .steps = {op.code},
                        .subject = s,
                        .trial = trial,
                        .index = index++,
                        .kind = "operation " + op.code,
                        .id = fmt::format("{}-{}-{}-{:03d}", object.name, op.code,
                                          config.subjects[static_cast<size_t>(s)].name, trial)});
      }
    }
  }
  return jobs;
}

std::vector<Job> ProcessJobs(const DemonstratorConfig& config, const pbd::ObjectSpec& object,
                             const GenerateOptions& options) {
  std::vector<Job> jobs;
  if (object.processes.empty()) return jobs;
  const auto processes = static_cast<int>(object.processes.size());
  const int repetitions = options.process_repetitions;
  for (int i = 0; i < options.processes_per_object; ++i) {
    // Configurations cycle over the processes and the subjects; each is
    // repeated `repetitions` times (GenerateOptions::process_repetitions).
    const int c = i / repetitions;
    const int s = (c + c / processes) % options.subjects;
    jobs.push_back({.object = &object,
                    .is_process = true,
                    .steps = object.processes[static_cast<size_t>(c % processes)],
                    .subject = s,
                    .trial = i,
                    .index = static_cast<uint64_t>(i),
                    .configuration = static_cast<uint64_t>(c),
                    .kind = "process",
                    .id = fmt::format("{}-proc-{}-{:03d}", object.name,
                                      config.subjects[static_cast<size_t>(s)].name, i)});
  }
  return jobs;
}

// Uniformly among the areas other than `excluded` (all of them when that
// leaves none).
std::string AreaExcept(const pbd::Workbench& bench, std::string_view excluded, Rng& rng) {
  std::vector<const pbd::LocationArea*> candidates;
  for (const auto& a : bench.areas) {
    if (a.name != excluded) candidates.push_back(&a);
  }
  if (candidates.empty()) {
    for (const auto& a : bench.areas) candidates.push_back(&a);
  }
  const int k = rng.UniformInt(0, static_cast<int>(candidates.size()) - 1);
  return candidates[static_cast<size_t>(k)]->name;
}

// Where operation `code` happens, given where things are.
std::string ChooseArea(std::string_view code, const WorldState& state, const pbd::Workbench& bench,
                       Rng& rng) {
  // A grasp takes the object where it lies.
  if (IsGrasp(code)) return state.object_area;
  // Screwing strongly after screwing lightly: the same screw.
  if (code == "SS" && state.last_operation == "SL") return state.last_action_area;
  // An action happens at another area than the one the object came from
  // (the glass, the screw, the nail, the box or the wire stands there).
  if (IsAction(code)) return AreaExcept(bench, state.object_area, rng);
  // A place avoids the area where the last action happened.
  return AreaExcept(bench, state.last_action_area, rng);
}

GeneratedRecording Run(const DemonstratorConfig& config, const pbd::Catalogue& catalogue,
                       const Job& job, uint64_t seed) {
  const pbd::ObjectSpec& object = *job.object;
  const pbd::Workbench& bench = catalogue.workbench;
  const SubjectProfile& subject = config.subjects[static_cast<size_t>(job.subject)];
  Rng rng(DeriveSeed(seed, object.name, job.kind, job.index));
  const ScriptContext context{.config = config,
                              .subject = subject,
                              .profile = config.object(object.name),
                              .object = object,
                              .bench = bench,
                              .rng = rng};
  const bool top = std::any_of(job.steps.begin(), job.steps.end(),
                               [](const std::string& c) { return IsTopGrip(c); });
  // Where things are: one layout per process configuration (the same for its
  // repetitions), drawn from its own stream so that the motions' randomness
  // does not move the objects.
  Rng layout(DeriveSeed(seed, object.name, "layout", job.configuration));
  const int first_area = layout.UniformInt(0, static_cast<int>(bench.areas.size()) - 1);
  WorldState state;
  HandPlan plan = StartPlan(context, state, job.steps.front(),
                            bench.areas[static_cast<size_t>(first_area)].name, top);
  plan.HoldAll(rng.Uniform(config.timing.rest_s.min, config.timing.rest_s.max));

  std::vector<pbd::TruthSegment> truth;
  std::vector<std::string> locations;
  for (size_t i = 0; i < job.steps.size(); ++i) {
    const std::string& code = job.steps[i];
    const std::string area = ChooseArea(code, state, bench, layout);
    truth.push_back(PerformOperation(context, plan, state, code, area));
    locations.push_back(area);
    if (!job.is_process || !IsGrasp(code)) continue;
    // Seed 003 section 3.2.4: inefficient executions. A regrasp repeats the grasp;
    // a superfluous set-down puts the object on another area and takes it
    // again before the process goes on.
    if (rng.Bernoulli(config.disturbances.regrasp_probability)) {
      truth.push_back(PerformRegrasp(context, plan, state));
    }
    if (i + 1 < job.steps.size() && rng.Bernoulli(config.disturbances.superfluous_probability)) {
      const std::string other = AreaExcept(bench, state.object_area, rng);
      truth.push_back(PerformOperation(context, plan, state, code == "GT" ? "PT" : "P", other));
      truth.push_back(PerformOperation(context, plan, state, code, state.object_area));
    }
  }
  plan.HoldAll(rng.Uniform(config.timing.rest_s.min, config.timing.rest_s.max));

  // Sample the plan at the devices' rate, add the subject's involuntary
  // motion, then measure.
  const double end = plan.end_time();
  // Every duration and speed of the configuration has its range, but their
  // products do not: a reach.base_s of 1e7 s ran out of memory. A recording
  // is refused before its frames are allocated (issue 15).
  constexpr double kMaxRecordingS = 3600;
  if (!(end <= kMaxRecordingS)) {
    throw InvalidArgument(fmt::format(
        "demonstrator: the {} {} of object {} would last {:.6g} s, expected at most {} s (check "
        "the configuration's durations and speeds)",
        job.kind, job.index, object.name, end, kMaxRecordingS));
  }
  const auto frames = static_cast<int64_t>(std::floor(end * config.rate_hz + 1e-9)) + 1;
  std::vector<HandState> states(static_cast<size_t>(frames));
  Rng body_rng(DeriveSeed(seed, object.name, job.kind + " body", job.index));
  const std::vector<Eigen::Vector3d> involuntary =
      InvoluntaryMotion(frames, config.rate_hz, subject, body_rng);
  for (size_t f = 0; f < states.size(); ++f) {
    states[f] = plan.At(static_cast<double>(f) / config.rate_hz);
    states[f].position += involuntary[f];
  }
  Rng sensor_rng(DeriveSeed(seed, object.name, job.kind + " sensors", job.index));
  SensorFrames measured = MeasureHand(states, config.rate_hz, config.sensors, sensor_rng);

  GeneratedRecording out;
  out.object = object.name;
  out.is_process = job.is_process;
  Demonstration& d = out.demonstration;
  d.id = job.id;
  d.subject = subject.name;
  d.trial = job.trial;
  d.metadata["object"] = object.name;
  d.metadata["subject"] = subject.name;
  d.metadata[job.is_process ? "process" : "operation"] = Join(job.steps, "-");
  d.metadata["locations"] = Join(locations, "-");
  if (job.is_process) d.metadata["configuration"] = fmt::format("c{:03d}", job.configuration);
  std::vector<std::string> performed, performed_locations;
  for (const auto& s : truth) {
    performed.push_back(s.operation);
    performed_locations.push_back(s.location);
  }
  d.metadata["performed"] = Join(performed, "-");
  d.metadata["performed_locations"] = Join(performed_locations, "-");
  d.metadata["generator"] = fmt::format("{} {}", kConfigFormat, kConfigVersion);
  d.metadata["seed"] = std::to_string(seed);
  d.streams.emplace_back(
      "glove", TimeSeries::WithRate(std::move(measured.glove), GloveChannels(), config.rate_hz));
  d.streams.emplace_back("tracker", TimeSeries::WithRate(std::move(measured.tracker),
                                                         TrackerChannels(), config.rate_hz));
  out.truth = std::move(truth);
  return out;
}

// Runs the jobs in parallel. Every job has its own random streams, so the
// result does not depend on the number of threads or on the schedule.
std::vector<GeneratedRecording> RunAll(const DemonstratorConfig& config,
                                       const pbd::Catalogue& catalogue,
                                       const std::vector<Job>& jobs, uint64_t seed) {
  std::vector<GeneratedRecording> out(jobs.size());
  ParallelFor(static_cast<int64_t>(jobs.size()), 0, [&](int64_t j) {
    out[static_cast<size_t>(j)] = Run(config, catalogue, jobs[static_cast<size_t>(j)], seed);
  });
  return out;
}

const pbd::ObjectSpec& FindObject(const pbd::Catalogue& catalogue, const std::string& name) {
  std::vector<std::string> names;
  for (const auto& o : catalogue.objects) {
    if (o.name == name) return o;
    names.push_back(o.name);
  }
  throw InvalidArgument(
      fmt::format("demonstrator: no object {} in the catalogue, expected one of: {}",
                  QuoteFound(name), Join(names, ", ")));
}

}  // namespace

std::vector<GeneratedRecording> GenerateOperationDemonstrations(const DemonstratorConfig& config,
                                                                const pbd::Catalogue& catalogue,
                                                                const pbd::ObjectSpec& object,
                                                                const GenerateOptions& options) {
  Check(config, catalogue, object, options);
  return RunAll(config, catalogue, OperationJobs(config, object, options), options.seed);
}

std::vector<GeneratedRecording> GenerateProcesses(const DemonstratorConfig& config,
                                                  const pbd::Catalogue& catalogue,
                                                  const pbd::ObjectSpec& object,
                                                  const GenerateOptions& options) {
  Check(config, catalogue, object, options);
  return RunAll(config, catalogue, ProcessJobs(config, object, options), options.seed);
}

std::vector<GeneratedRecording> Generate(const DemonstratorConfig& config,
                                         const pbd::Catalogue& catalogue,
                                         const GenerateOptions& options) {
  std::vector<const pbd::ObjectSpec*> objects;
  if (options.objects.empty()) {
    for (const auto& o : catalogue.objects) objects.push_back(&o);
  } else {
    for (const auto& name : options.objects) objects.push_back(&FindObject(catalogue, name));
  }
  std::vector<Job> jobs;
  for (const pbd::ObjectSpec* object : objects) {
    Check(config, catalogue, *object, options);
    for (auto& j : OperationJobs(config, *object, options)) jobs.push_back(std::move(j));
    for (auto& j : ProcessJobs(config, *object, options)) jobs.push_back(std::move(j));
  }
  return RunAll(config, catalogue, jobs, options.seed);
}

}  // namespace apprentice::demonstrator
