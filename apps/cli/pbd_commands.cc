// SPDX-License-Identifier: Apache-2.0
// `apprentice pbd generate|train|recognize|segment|classify|evaluate|live`:
// seed 003's programming-by-demonstration system over an information-system
// folder. Every algorithm is in the library (pbd/, demonstrator/); this file
// parses options, calls it and prints.

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/live.h"
#include "apprentice/pbd/system.h"
#include "apprentice/pbd/tuning.h"
#include "apprentice/primitives/calibration.h"
#include "apprentice/report/pbd_report.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;

// The trees a command reads (the information system and recording folders),
// for RefuseInputsAsOutputs.
std::vector<std::string> TreesOf(const std::string& root, const std::vector<std::string>& folders) {
  std::vector<std::string> files = TreeFiles(root);
  for (const auto& f : folders) {
    std::vector<std::string> more = TreeFiles(f);
    files.insert(files.end(), more.begin(), more.end());
  }
  return files;
}

std::string Percent(double fraction) { return fmt::format("{:.1f}", 100 * fraction); }

int Threads(const Context& context) {
  return context.threads > 0 ? context.threads : omp_get_max_threads();
}

// The recognition options every command that segments shares.
struct RecogniseFlags {
  std::string location_rule = "dwell";
  double threshold = 0.3;
  int window = 4;
  int polynomial_order = 0;

  void Add(CLI::App* cmd) {
    cmd->add_option("--polynomial-order", polynomial_order,
                    "Algorithm 1: fixed polynomial order of the timeline fits (0 = chosen by "
                    "generalised cross-validation)")
        ->check(CLI::Range(0, 100))
        ->capture_default_str();
    cmd->add_option(
           "--location-rule", location_rule,
           "Where an operation's location is read: 'dwell' (where the actuation point "
           "rests longest during the operation) or 'start' (seed 003's rule: at its start)")
        ->check(CLI::IsMember({"dwell", "start"}))
        ->capture_default_str();
    cmd->add_option("--threshold", threshold,
                    "Algorithm 1 acceptance and Algorithm 2 rejection threshold (seed: 0.3)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--window", window,
                    "Algorithm 1: transition-probability window in timeline points (seed: 4)")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
  }
  void Apply(pbd::SystemOptions& o) const {
    o.segment.location_rule = location_rule == "start" ? pbd::SegmentOptions::LocationRule::kStart
                                                       : pbd::SegmentOptions::LocationRule::kDwell;
    o.segment.threshold = threshold;
    o.segment.window = window;
    o.segment.order = polynomial_order;
    o.classify.threshold = threshold;
  }
};

pbd::SystemOptions BaseOptions(const Context& context) {
  pbd::SystemOptions o;
  o.threads = context.threads;
  o.reporter = context.reporter;
  return o;
}

// ---------------------------------------------------------------------------

void AddGenerate(CLI::App& parent, Context& context) {
  struct Options {
    std::string out, config, thresholds;
    std::vector<std::string> sensors;
    demonstrator::GenerateOptions generate;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "generate", "Write an information system of demonstrations from the built-in demonstrator");
  cmd->footer(
      R"(The demonstrator performs the operations and processes of seed 003 Table 2 (bottles,
screwdriver, hammers, taping gun, cutting pliers) as a data glove and wrist tracker record
them (docs/demonstrator.md). OUT receives the seed's information system (§3.2.1): per object
and operation the demonstrations, per object the processes in folders named by their ground
truth, raw streams beside the primitive files, and a dataset.json indexing the raw streams.
OUT must not exist or be empty; it appears only once complete. Deterministic from --seed.

Examples:
  apprentice pbd generate --out pbd-data
  apprentice pbd generate --out small --subjects 2 --demos-per-operation 6 --processes-per-object 10 --objects bottle_big
  apprentice pbd generate --out glove-only --sensors glove,orientation)");
  cmd->add_option("--out", o->out, "Information-system folder to create")->required();
  cmd->add_option("--subjects", o->generate.subjects, "Subjects (1-4)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  cmd->add_option("--demos-per-operation", o->generate.demos_per_operation,
                  "Demonstrations of every operation")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--processes-per-object", o->generate.processes_per_object,
                  "Process demonstrations of every object")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--repetitions", o->generate.process_repetitions,
                  "Demonstrations of each process configuration (one subject, same locations; "
                  "seed 003 classifies from five)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", o->generate.seed, "Random seed")->capture_default_str();
  cmd->add_option("--objects", o->generate.objects, "Only these objects (default: all)")
      ->delimiter(',');
  cmd->add_option("--config", o->config,
                  "Demonstrator configuration JSON (default: version 1, docs/demonstrator.md)");
  cmd->add_option("--thresholds", o->thresholds,
                  "Primitive configuration JSON (thresholds, channel map, step)");
  cmd->add_option("--sensors", o->sensors,
                  "Sensor groups the set-up has: glove, orientation, position (default: those "
                  "of --thresholds, else all three); the others' channels are not written and "
                  "their variables are left out (docs/pbd.md, \"Sensor set-ups\")")
      ->delimiter(',');
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--out", o->out}}, {o->config, o->thresholds});
    const demonstrator::DemonstratorConfig config =
        o->config.empty() ? demonstrator::DefaultConfig() : demonstrator::ReadConfig(o->config);
    primitives::PrimitiveConfig primitives = o->thresholds.empty()
                                                 ? primitives::PrimitiveConfig{}
                                                 : primitives::ReadConfig(o->thresholds);
    if (!o->sensors.empty()) {
      primitives.streams.sensors = primitives::ParseSensors(o->sensors);
      primitives::Validate(primitives.streams);
    }
    primitives::ReportAbsentSensors(primitives.streams, context.reporter);
    const demonstrator::GeneratedSummary s = demonstrator::GenerateInformationSystem(
        o->out, config, pbd::DefaultCatalogue(), o->generate, primitives, context.reporter);
    if (!context.quiet) {
      fmt::print("wrote {}: {} objects, {} operation demonstrations, {} processes, {} frames\n",
                 o->out, s.objects, s.operation_demonstrations, s.processes, s.frames);
    }
  });
}

void AddTrain(CLI::App& parent, Context& context) {
  struct Options {
    std::string root;
    std::vector<std::string> objects;
    bool no_optimise = false;
    pbd::OptimiseOptions optimise;
    double smoothing = pbd::MarkovOptions{}.smoothing;
    int order = 2;
    RecogniseFlags recognise;
    bool tune = false;
    std::string tune_grid;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "train", "Train and calibrate the operation models of an information system");
  cmd->footer(
      R"(Seed 003 §3.2.2: for every object, the 1st-, 2nd- and 3rd-order Markov models of every
primitive variable of every operation (written to <object>/<OP>/models/markov.json), the
variables' orders and weights by the seed's coordinate search maximising the performance P
over the object's processes, and the leave-one-out confusion matrix (both in
<object>/configuration/). Objects are trained one after another, each in parallel.
--tune-thresholds first chooses the bending and pressure thresholds over a grid by
cross-validation over the subjects (the primitives re-extracted from the raw streams in
memory; P, then accuracy), makes them the configuration (primitives.json and every
recording's primitive files rewritten; an interrupted rewrite is completed by a rerun) and
writes the trace to ROOT/threshold-tuning.json (docs/pbd.md §3.6).

Examples:
  apprentice pbd train pbd-data
  apprentice pbd train pbd-data --objects bottle_big,hammer_big --no-optimise
  apprentice pbd train pbd-data --tune-thresholds)");
  cmd->add_option("ROOT", o->root, "Information-system folder")->required();
  cmd->add_option("--objects", o->objects, "Only these objects (default: all)")->delimiter(',');
  cmd->add_flag("--no-optimise", o->no_optimise,
                "Equal weights and --order for every variable instead of the search");
  cmd->add_option("--sweeps", o->optimise.sweeps, "Passes of the coordinate search")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--step", o->optimise.step, "Weight step of the coordinate search")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--smoothing", o->smoothing, "Markov models' pseudo-count α")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--order", o->order, "Initial order of every variable's model (1-3)")
      ->check(CLI::Range(1, 3))
      ->capture_default_str();
  o->recognise.Add(cmd);
  cmd->add_flag("--tune-thresholds", o->tune,
                "First choose the bending and pressure thresholds by leave-one-subject-out "
                "cross-validation (one subject: leave-one-demonstration-out), rewrite "
                "primitives.json and every recording's primitive files with them, then train");
  cmd->add_option("--tune-grid", o->tune_grid,
                  "--tune-thresholds: candidate thresholds JSON (default: 3 x 3 per group around "
                  "primitives.json, coordinate search)")
      ->check(CLI::ExistingFile);
  cmd->callback([&context, o] {
    if (!o->tune_grid.empty() && !o->tune) {
      throw CLI::ValidationError("--tune-grid", "requires --tune-thresholds");
    }
    if (!o->tune) pbd::CheckNoPendingRewrite(o->root);
    pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    pbd::SystemOptions options = BaseOptions(context);
    options.objects = o->objects;
    options.optimise_settings = !o->no_optimise;
    options.optimise = o->optimise;
    options.train.markov.smoothing = o->smoothing;
    options.train.initial_order = o->order;
    o->recognise.Apply(options);
    const Provenance provenance =
        CurrentProvenance(context.command_line, std::nullopt, Threads(context));
    if (o->tune) {
      const pbd::RewriteSummary s = pbd::TuneAndRewrite(system, o->tune_grid, options, provenance);
      if (!context.quiet) {
        fmt::print("threshold tuning ({} over {}; P, then accuracy %; * = chosen)\n",
                   s.tuning.protocol == "subjects" ? "leave-one-subject-out"
                                                   : "leave-one-demonstration-out",
                   fmt::join(s.tuning.subjects, ", "));
        fmt::print("{}", FormatTable({"stage", "bending open/closed", "pressure contact/strong",
                                      "P", "accuracy %", ""},
                                     pbd::TuningTable(s.tuning)));
        fmt::print("{} of the files of {} recordings rewritten; trace in {}/{}\n",
                   s.files_rewritten, s.recordings, o->root, pbd::kTuningFile);
      }
      system = pbd::OpenInformationSystem(o->root);
    }
    const auto trained = pbd::TrainInformationSystem(system, options, provenance);
    if (context.quiet) return;
    std::vector<std::vector<std::string>> rows;
    for (const auto& entry : system.objects) {
      auto it = trained.find(entry.spec.name);
      if (it == trained.end()) continue;
      const pbd::ObjectSystem& t = it->second;
      std::string settings;
      for (const auto& s : t.model.settings()) {
        settings += fmt::format("{}{}:{}/{:.2f}", settings.empty() ? "" : " ", s.variable, s.order,
                                s.weight);
      }
      rows.push_back({entry.spec.name, std::to_string(entry.spec.operations.size()),
                      Percent(t.confusion.Accuracy()),
                      // No processes: nothing to search over, P has no cases.
                      entry.processes.empty() ? std::string("–")
                                              : fmt::format("{:.3f}", t.optimisation.performance),
                      std::to_string(t.optimisation.trace.size())});
    }
    fmt::print("{}",
               FormatTable({"object", "operations", "LOO accuracy %", "P", "evaluations"}, rows));
    fmt::print("models and configuration written under {}\n", o->root);
  });
}

// The recordings named on the command line: recording folders (a
// demonstration's or a process's), read as the recogniser sees them.
std::vector<pbd::PrimitiveRecording> ReadFolders(const pbd::InformationSystem& system,
                                                 const std::vector<std::string>& folders,
                                                 const pbd::ObjectModel& model) {
  std::vector<pbd::PrimitiveRecording> out;
  for (const auto& f : folders) {
    out.push_back(pbd::ReadRecordingFolder(f, model.variables(), system.config));
  }
  return out;
}

void AddRecognize(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, object, json;
    std::vector<std::string> folders;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      parent.add_subcommand("recognize", "Recognise the single operation of demonstration folders");
  cmd->footer(
      R"(Seed 003 §3.2.3: op = argmax_i Σ_j W_j · P(obs_j | λ_ij) with the trained models and
settings of OBJECT; prints the best operation, its score and the margin to the runner-up.

Example:
  apprentice pbd recognize pbd-data --object bottle_big pbd-data/bottle_big/PW/demonstrations/*)");
  cmd->add_option("ROOT", o->root, "Information-system folder (trained)")->required();
  cmd->add_option("--object", o->object, "Object whose operations to consider")->required();
  cmd->add_option("FOLDER", o->folders, "Recording folders")->required();
  cmd->add_option("--json", o->json, "Also write the results as JSON ('-' = stdout)");
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--json", o->json}}, TreesOf(o->root, o->folders));
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, system.object(o->object));
    const auto recordings = ReadFolders(system, o->folders, trained.model);
    std::vector<std::vector<std::string>> rows;
    io::Json json = io::Json::array();
    for (size_t i = 0; i < recordings.size(); ++i) {
      const pbd::OperationScores s = pbd::RecogniseOperation(trained.model, recordings[i]);
      const auto& ops = trained.model.operations();
      const std::string best = ops[static_cast<size_t>(s.best)];
      const std::string second = s.runner_up >= 0 ? ops[static_cast<size_t>(s.runner_up)] : "-";
      rows.push_back({recordings[i].id, best,
                      fmt::format("{:.4f}", s.scores[static_cast<size_t>(s.best)]), second,
                      fmt::format("{:.4f}", s.margin)});
      io::Json scores = io::Json::object();
      for (size_t k = 0; k < ops.size(); ++k) scores[ops[k]] = s.scores[k];
      json.push_back({{"recording", recordings[i].id},
                      {"folder", o->folders[i]},
                      {"operation", best},
                      {"runner_up", s.runner_up >= 0 ? io::Json(second) : io::Json(nullptr)},
                      {"margin", s.margin},
                      {"scores", scores}});
    }
    if (!o->json.empty()) WriteJsonOutput(o->json, json);
    if (o->json != "-" && !context.quiet) {
      fmt::print("{}",
                 FormatTable({"recording", "operation", "score", "runner-up", "margin"}, rows));
    }
  });
}

void AddSegment(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, object, folder, json;
    RecogniseFlags recognise;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      parent.add_subcommand("segment", "Segment a process demonstration into operations");
  cmd->footer(R"(Seed 003 Algorithm 1: the starting and transition probability timelines of every
operation, fitted by a polynomial of the order generalised cross-validation picks; an
operation starts at a maximum of its starting curve when its transition curve leads over
the next --window points above --threshold. Each operation's location comes from the hand
coordinates and its calibration vector × the object's length (§3.3).

Example:
  apprentice pbd segment pbd-data --object hammer_big 'pbd-data/hammer_big/processes/G@L1-H@L2-P@L4~s1-000')");
  cmd->add_option("ROOT", o->root, "Information-system folder (trained)")->required();
  cmd->add_option("--object", o->object, "Object")->required();
  cmd->add_option("FOLDER", o->folder, "Process recording folder")->required();
  cmd->add_option("--json", o->json,
                  "Also write the segmentation and its timelines as JSON ('-' = stdout)");
  o->recognise.Add(cmd);
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--json", o->json}}, TreesOf(o->root, {o->folder}));
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    const pbd::ObjectEntry& entry = system.object(o->object);
    const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
    pbd::SystemOptions options = BaseOptions(context);
    o->recognise.Apply(options);
    const pbd::PrimitiveRecording rec =
        pbd::ReadRecordingFolder(o->folder, trained.model.variables(), system.config);
    const pbd::Timelines timelines = pbd::ComputeTimelines(trained.model, rec);
    pbd::Segmentation s =
        pbd::Segment(timelines, std::max(rec.end_s, timelines.times.back()), options.segment);
    pbd::AssignLocations(s, rec, trained.model, entry.spec, system.workbench,
                         options.segment.location_rule);
    if (!o->json.empty()) {
      io::Json ops = io::Json::array();
      for (const auto& op : s.operations) {
        ops.push_back(
            {{"operation", trained.model.operations()[static_cast<size_t>(op.operation)]},
             {"location", op.location.empty() ? io::Json(nullptr) : io::Json(op.location)},
             {"start_s", op.start_s},
             {"end_s", op.end_s},
             {"score", op.score}});
      }
      io::Json j;
      j["recording"] = rec.id;
      j["object"] = o->object;
      j["polynomial_order"] = s.order;
      j["operations"] = ops;
      j["times"] = timelines.times;
      io::Json curves = io::Json::object();
      for (Eigen::Index k = 0; k < s.initial_fit.rows(); ++k) {
        const std::string& code = trained.model.operations()[static_cast<size_t>(k)];
        std::vector<double> a(timelines.times.size()), b(a.size()), c(a.size()), d(a.size());
        for (size_t t = 0; t < a.size(); ++t) {
          const auto T = static_cast<Eigen::Index>(t);
          a[t] = timelines.initial(k, T);
          b[t] = timelines.transition(k, T);
          c[t] = s.initial_fit(k, T);
          d[t] = s.transition_fit(k, T);
        }
        curves[code] = {
            {"initial", a}, {"transition", b}, {"initial_fit", c}, {"transition_fit", d}};
      }
      j["timelines"] = curves;
      WriteJsonOutput(o->json, j);
    }
    if (o->json == "-" || context.quiet) return;
    std::vector<std::vector<std::string>> rows;
    for (const auto& op : s.operations) {
      rows.push_back({trained.model.operations()[static_cast<size_t>(op.operation)],
                      op.location.empty() ? "-" : op.location, fmt::format("{:.2f}", op.start_s),
                      fmt::format("{:.2f}", op.end_s), fmt::format("{:.3f}", op.score)});
    }
    fmt::print("{}: {} operations (polynomial order {})\n", rec.id, s.operations.size(), s.order);
    fmt::print("{}", FormatTable({"operation", "location", "start s", "end s", "score"}, rows));
  });
}

void AddClassify(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, object, plan;
    std::vector<std::string> folders;
    RecogniseFlags recognise;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = parent.add_subcommand(
      "classify", "Recognise the process of one or more demonstrations and write its action plan");
  cmd->footer(R"(Seed 003 Algorithm 2 over the Algorithm 1 segmentation of every FOLDER: each
order-preserving choice of the segmented operations (at most two skipped between chosen
ones, "no operation" padding at the ends) is compared with every process of OBJECT through
the leave-one-out confusion matrix; below --threshold the process is rejected. Several
FOLDERs (demonstrations of one process) are averaged (§3.2.4). The action plan lists the
operations of the best match with their locations and times (docs/schemas/action-plan.schema.json).

Examples:
  apprentice pbd classify pbd-data --object bottle_big 'pbd-data/bottle_big/processes/G@L1-PW@L3-P@L2~s1-000' --plan plan.json)");
  cmd->add_option("ROOT", o->root, "Information-system folder (trained)")->required();
  cmd->add_option("--object", o->object, "Object")->required();
  cmd->add_option("FOLDER", o->folders, "Process recording folders (one process)")->required();
  cmd->add_option("--plan", o->plan, "Write the action plan JSON here ('-' = stdout)");
  o->recognise.Add(cmd);
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--plan", o->plan}}, TreesOf(o->root, o->folders));
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    const pbd::ObjectEntry& entry = system.object(o->object);
    const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
    pbd::SystemOptions options = BaseOptions(context);
    o->recognise.Apply(options);
    const pbd::ActionPlan plan =
        pbd::RecognizeProcess(trained, entry.spec, system.workbench,
                              ReadFolders(system, o->folders, trained.model), options)
            .plan;
    if (!o->plan.empty()) {
      if (o->plan == "-") {
        WriteJsonOutput("-", pbd::ToJson(plan));
      } else {
        pbd::WriteActionPlan(o->plan, plan);
      }
    }
    if (o->plan == "-" || context.quiet) return;
    fmt::print("process: {} (confidence {:.1f} %)\n",
               plan.process ? *plan.process : std::string("none (rejected)"),
               100 * plan.confidence);
    std::vector<std::vector<std::string>> rows;
    auto number = [](const std::optional<double>& v, const char* format) {
      return v ? fmt::format(fmt::runtime(format), *v) : std::string("-");
    };
    for (const auto& op : plan.operations) {
      rows.push_back({op.operation, op.location ? *op.location : "-",
                      op.detected ? *op.detected : "-", number(op.start_s, "{:.2f}"),
                      number(op.end_s, "{:.2f}"), number(op.score, "{:.3f}")});
    }
    fmt::print(
        "{}",
        FormatTable({"operation", "location", "segmented as", "start s", "end s", "score"}, rows));
    if (!o->plan.empty()) fmt::print("action plan: {}\n", o->plan);
  });
}

// "–" for a metric without cases (no process, nothing segmented, no group of five).
// `accuracy` NaN: no demonstration recognised.
std::vector<std::string> MetricsRow(const std::string& name, const pbd::ProcessMetrics& m,
                                    double accuracy) {
  const auto percent = [](const std::optional<double>& v) {
    return v ? Percent(*v) : std::string("–");
  };
  return {name,
          std::isnan(accuracy) ? std::string("–") : Percent(accuracy),
          percent(m.op_perfect),
          percent(m.op_100),
          percent(m.op_50),
          percent(m.wrong_op),
          percent(m.loc_perfect),
          percent(m.loc_100),
          percent(m.proc_classification),
          percent(m.proc_perfect),
          percent(m.proc_classification5),
          percent(m.proc_perfect5),
          m.performance ? fmt::format("{:.3f}", *m.performance) : std::string("–")};
}

void AddEvaluate(CLI::App& parent, Context& context) {
  struct Options {
    std::string root, report, json, protocol = "both";
    std::vector<std::string> objects;
    RecogniseFlags recognise;
    bool no_optimise = false;
    int sweeps = pbd::OptimiseOptions{}.sweeps;
    bool tune = false;
    std::string tune_grid;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      parent.add_subcommand("evaluate", "Every metric of seed 003 §4, with an HTML report");
  cmd->footer(R"(Protocols: 'seed' — the trained models of ROOT, single operations by leave-one-out,
processes segmented and classified with the settings optimised on them (as seed 003 reports);
'subjects' — for every subject, train and calibrate on the others and evaluate on that
subject's demonstrations and processes (retrains, so it takes longer; an operation no other
subject demonstrated is left out of that fold and counted); 'both' (default).
Prints the metrics (percent) and writes --report (one self-contained HTML page) and --json.

Example:
  apprentice pbd evaluate pbd-data --report report.html --json metrics.json)");
  cmd->add_option("ROOT", o->root, "Information-system folder (trained, for 'seed')")->required();
  cmd->add_option("--report", o->report, "Write the HTML report here");
  cmd->add_option("--json", o->json, "Write the metrics JSON here ('-' = stdout)");
  cmd->add_option("--protocol", o->protocol, "seed, subjects or both")
      ->check(CLI::IsMember({"seed", "subjects", "both"}))
      ->capture_default_str();
  cmd->add_option("--objects", o->objects, "Only these objects (default: all)")->delimiter(',');
  cmd->add_flag("--no-optimise", o->no_optimise,
                "'subjects': equal weights instead of the settings search in every fold");
  cmd->add_option("--sweeps", o->sweeps, "'subjects': passes of the coordinate search per fold")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  o->recognise.Add(cmd);
  cmd->add_flag("--tune-thresholds", o->tune,
                "'subjects': choose the bending and pressure thresholds inside every fold on "
                "its training subjects (as `pbd train --tune-thresholds`, in memory)");
  cmd->add_option("--tune-grid", o->tune_grid, "--tune-thresholds: candidate thresholds JSON")
      ->check(CLI::ExistingFile);
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"--report", o->report}, {"--json", o->json}}, TreeFiles(o->root));
    if (o->tune && o->protocol == "seed") {
      throw CLI::ValidationError("--tune-thresholds", "needs --protocol subjects or both");
    }
    if (!o->tune_grid.empty() && !o->tune) {
      throw CLI::ValidationError("--tune-grid", "requires --tune-thresholds");
    }
    pbd::CheckNoPendingRewrite(o->root);
    const pbd::InformationSystem system = pbd::OpenInformationSystem(o->root, context.reporter);
    pbd::SystemOptions options = BaseOptions(context);
    options.objects = o->objects;
    options.optimise_settings = !o->no_optimise;
    options.optimise.sweeps = o->sweeps;
    o->recognise.Apply(options);
    std::vector<pbd::Evaluation> evaluations;
    if (o->protocol != "subjects")
      evaluations.push_back(pbd::EvaluateSeedProtocol(system, options));
    std::map<std::string, pbd::TuningResult> tunings;
    if (o->protocol != "seed") {
      evaluations.push_back(
          o->tune ? pbd::EvaluateHeldOutSubjectsTuned(system, o->tune_grid, options, &tunings)
                  : pbd::EvaluateHeldOutSubjects(system, options));
    }
    const Provenance provenance =
        CurrentProvenance(context.command_line, std::nullopt, Threads(context));
    if (!o->json.empty()) WriteJsonOutput(o->json, pbd::EvaluationToJson(evaluations, provenance));
    if (!o->report.empty()) {
      report::WriteEvaluationReport(o->report, system, evaluations, provenance);
    }
    if (o->json == "-" || context.quiet) return;
    const std::vector<std::string> header = {
        "object",      "op acc",        "op_perfect", "op_100",     "op_50",
        "wrong_op",    "loc_perfect",   "loc_100",    "proc_class", "proc_perfect",
        "proc_class5", "proc_perfect5", "P"};
    for (const auto& ev : evaluations) {
      fmt::print("protocol: {} (percent)\n", ev.protocol == "seed"
                                                 ? "seed (as seed 003 §4 reports)"
                                                 : "held-out subjects (train on the others)");
      std::vector<std::vector<std::string>> rows;
      for (const auto& obj : ev.objects) {
        rows.push_back(MetricsRow(obj.object, obj.metrics,
                                  obj.operations.counts.sum() > 0
                                      ? obj.operations.Accuracy()
                                      : std::numeric_limits<double>::quiet_NaN()));
      }
      rows.push_back(MetricsRow("all", ev.overall, ev.operation_accuracy));
      fmt::print("{}\n", FormatTable(header, rows));
      // Held-out subjects: what a fold could not train, per object.
      for (const auto& obj : ev.objects) {
        std::string parts;
        for (const auto& f : obj.folds) {
          for (const auto& l : f.left_out) {
            parts += fmt::format("{}{} when holding out {} ({} demonstrations, {} processes)",
                                 parts.empty() ? "" : "; ", l.operation, f.subject,
                                 l.demonstrations, l.processes);
          }
        }
        const bool none = std::none_of(obj.folds.begin(), obj.folds.end(),
                                       [](const pbd::FoldEvaluation& f) { return f.evaluated; });
        if (!obj.folds.empty() && none) {
          fmt::print("{}: no fold could be evaluated (no operation demonstrated by two subjects)\n",
                     obj.object);
        }
        if (!parts.empty()) {
          fmt::print("{}: left out, no other subject demonstrated it: {}\n", obj.object, parts);
        }
      }
    }
    if (!tunings.empty()) {
      // The thresholds each held-out-subjects fold chose on its training subjects.
      std::vector<std::vector<std::string>> rows;
      for (const auto& [subject, t] : tunings) {
        const auto table = pbd::TuningTable(t);
        const auto& chosen = table[t.chosen_point];
        rows.push_back({subject, chosen[1], chosen[2], chosen[3], chosen[4]});
      }
      fmt::print("thresholds tuned per fold (on the other subjects)\n{}\n",
                 FormatTable({"held out", "bending open/closed", "pressure contact/strong",
                              "inner P", "inner accuracy %"},
                             rows));
    }
    const auto& pub = pbd::PublishedFigures();
    fmt::print(
        "seed 003 published (without the screwdriver for processes): op acc {}, op_perfect ~{}, "
        "op_100 ~{}, op_50 >{}, loc_perfect ~{}, proc_class >{}, proc_perfect ~{}, "
        "proc_class5 ~{}, proc_perfect5 ~{}\n",
        Percent(pub.at("operation_accuracy")), Percent(pub.at("op_perfect")),
        Percent(pub.at("op_100")), Percent(pub.at("op_50")), Percent(pub.at("loc_perfect")),
        Percent(pub.at("proc_classification")), Percent(pub.at("proc_perfect")),
        Percent(pub.at("proc_classification5")), Percent(pub.at("proc_perfect5")));
    if (!o->report.empty()) fmt::print("report: {}\n", o->report);
    if (!o->json.empty()) fmt::print("metrics: {}\n", o->json);
  });
}

}  // namespace

// pbd_live.cc
void AddLive(CLI::App& parent, Context& context);
// pbd_import_commands.cc
void AddImport(CLI::App& parent, Context& context);
void AddExport(CLI::App& parent, Context& context);

void AddPbdCommands(CLI::App& app, Context& context) {
  CLI::App* pbd = app.add_subcommand(
      "pbd", "Programming by demonstration (seed 003): generate, train, recognise, evaluate");
  pbd->footer(R"(Every command but generate and import reads an information-system folder (ROOT);
recognize, segment, classify and live need the files pbd train writes.

Examples:
  apprentice pbd generate --out pbd-data
  apprentice pbd import recordings/ --catalogue catalogue.json --out pbd-data
  apprentice pbd train pbd-data
  apprentice pbd evaluate pbd-data --report report.html --json metrics.json
  apprentice pbd live pbd-data --object bottle_big < frames.csv
Run 'apprentice pbd COMMAND --help' for a command's options and examples.)");
  AddGenerate(*pbd, context);
  AddImport(*pbd, context);
  AddExport(*pbd, context);
  AddTrain(*pbd, context);
  AddRecognize(*pbd, context);
  AddSegment(*pbd, context);
  AddClassify(*pbd, context);
  AddEvaluate(*pbd, context);
  AddLive(*pbd, context);
}

}  // namespace apprentice::cli
