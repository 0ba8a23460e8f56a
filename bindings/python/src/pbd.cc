// SPDX-License-Identifier: Apache-2.0
// apprentice.pbd: seed 003's programming-by-demonstration system over an
// information-system folder, as the `pbd` commands drive it (apps/cli/
// pbd_commands.cc): generate one with the built-in demonstrator, train and
// calibrate it (Figs. 5-6), segment a process recording (Algorithm 1) and
// classify it into an action plan (Algorithm 2), evaluate (section 4).

#include <omp.h>

#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/system.h"
#include "apprentice/pbd/tuning.h"
#include "apprentice/primitives/calibration.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

// The recognition options the segmenting commands share (RecogniseFlags).
struct Recognise {
  double threshold = 0.3;
  int window = 4;
  int polynomial_order = 0;
  std::string location_rule = "dwell";

  pbd::SystemOptions Apply(pbd::SystemOptions o) const {
    if (location_rule != "dwell" && location_rule != "start") {
      throw InvalidArgument(
          fmt::format("location_rule {}: expected dwell or start", QuoteFound(location_rule)));
    }
    o.segment.location_rule = location_rule == "start" ? pbd::SegmentOptions::LocationRule::kStart
                                                       : pbd::SegmentOptions::LocationRule::kDwell;
    o.segment.threshold = threshold;
    o.segment.window = window;
    o.segment.order = polynomial_order;
    o.classify.threshold = threshold;
    return o;
  }
};

pbd::SystemOptions Base(int threads) {
  pbd::SystemOptions o;
  o.threads = threads;
  return o;
}

int ThreadsUsed(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

py::list SegmentationToPython(const pbd::Segmentation& s, const pbd::ObjectModel& model) {
  py::list out;
  for (const auto& op : s.operations) {
    py::dict d;
    d["operation"] = model.operations()[static_cast<size_t>(op.operation)];
    d["location"] = op.location.empty() ? py::object(py::none()) : py::str(op.location);
    d["start_s"] = op.start_s;
    d["end_s"] = op.end_s;
    d["score"] = op.score;
    out.append(d);
  }
  return out;
}

}  // namespace

void BindPbd(py::module_& m) {
  py::module_ sub = m.def_submodule("pbd", "Seed 003's programming-by-demonstration system.");
  py::class_<Recognise>(sub, "RecogniseOptions",
                        "Algorithm 1 / 2 options (the pbd commands' --threshold, --window, "
                        "--polynomial-order, --location-rule).")
      .def(py::init(
               [](double threshold, int window, int polynomial_order, std::string location_rule) {
                 return Recognise{threshold, window, polynomial_order, std::move(location_rule)};
               }),
           py::kw_only(), py::arg("threshold") = 0.3, py::arg("window") = 4,
           py::arg("polynomial_order") = 0, py::arg("location_rule") = "dwell")
      .def_readwrite("threshold", &Recognise::threshold)
      .def_readwrite("window", &Recognise::window)
      .def_readwrite("polynomial_order", &Recognise::polynomial_order)
      .def_readwrite("location_rule", &Recognise::location_rule);
  sub.def(
      "generate",
      [](const std::string& out, int subjects, int demos_per_operation, int processes_per_object,
         int repetitions, uint64_t seed, std::vector<std::string> objects) {
        demonstrator::GenerateOptions g;
        g.subjects = subjects;
        g.demos_per_operation = demos_per_operation;
        g.processes_per_object = processes_per_object;
        g.process_repetitions = repetitions;
        g.seed = seed;
        g.objects = std::move(objects);
        py::gil_scoped_release release;
        const demonstrator::GeneratedSummary s = demonstrator::GenerateInformationSystem(
            out, demonstrator::DefaultConfig(), pbd::DefaultCatalogue(), g);
        py::gil_scoped_acquire gil;
        py::dict d;
        d["objects"] = s.objects;
        d["operation_demonstrations"] = s.operation_demonstrations;
        d["processes"] = s.processes;
        d["frames"] = s.frames;
        return d;
      },
      py::arg("out"), py::kw_only(), py::arg("subjects") = 4, py::arg("demos_per_operation") = 40,
      py::arg("processes_per_object") = 40, py::arg("repetitions") = 5, py::arg("seed") = 1,
      py::arg("objects") = std::vector<std::string>{},
      R"(`apprentice pbd generate`: the built-in demonstrator's information system of
seed 003 Table 2 written to `out` (absent or empty; it appears only once
complete). Returns the counts written.)");
  sub.def(
      "train",
      [](const std::string& root, std::vector<std::string> objects, bool optimise, int order,
         int threads, const Recognise& r, const std::string& command_line) {
        py::gil_scoped_release release;
        pbd::CheckNoPendingRewrite(root);
        const pbd::InformationSystem system = pbd::OpenInformationSystem(root);
        pbd::SystemOptions o = r.Apply(Base(threads));
        o.objects = std::move(objects);
        o.optimise_settings = optimise;
        o.train.initial_order = order;
        const auto trained = pbd::TrainInformationSystem(
            system, o, CurrentProvenance(command_line, std::nullopt, ThreadsUsed(threads)));
        py::gil_scoped_acquire gil;
        py::dict out;
        for (const auto& [name, t] : trained) {
          py::dict d;
          d["operations"] = t.model.operations();
          d["loo_accuracy"] = t.confusion.Accuracy();
          d["performance"] = t.optimisation.performance;
          py::list settings;
          for (const auto& s : t.model.settings()) {
            settings.append(py::make_tuple(s.variable, s.order, s.weight));
          }
          d["settings"] = settings;
          out[py::str(name)] = d;
        }
        return out;
      },
      py::arg("root"), py::kw_only(), py::arg("objects") = std::vector<std::string>{},
      py::arg("optimise") = true, py::arg("order") = 2, py::arg("threads") = 0,
      py::arg("recognise") = Recognise{}, py::arg("command_line") = "",
      R"(`apprentice pbd train`: the Markov models of every operation (Fig. 5), the
leave-one-out confusion matrix and the optimised weights and orders (Fig. 6),
written into the information system. Returns per object its operations,
LOO accuracy, performance P and settings (variable, order, weight).)");
  sub.def(
      "segment",
      [](const std::string& root, const std::string& object, const std::string& folder,
         const Recognise& r) {
        const pbd::InformationSystem system = pbd::OpenInformationSystem(root);
        const pbd::ObjectEntry& entry = system.object(object);
        const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
        const pbd::SystemOptions o = r.Apply(Base(0));
        const pbd::PrimitiveRecording rec =
            pbd::ReadRecordingFolder(folder, trained.model.variables(), system.config);
        const pbd::Segmentation s =
            pbd::SegmentProcess(trained.model, rec, entry.spec, system.workbench, o.segment);
        return SegmentationToPython(s, trained.model);
      },
      py::arg("root"), py::arg("object"), py::arg("folder"), py::kw_only(),
      py::arg("recognise") = Recognise{},
      R"(`apprentice pbd segment`: seed 003 Algorithm 1 on a process recording folder
of a trained information system; per operation found its code, location,
start_s, end_s and score.)");
  sub.def(
      "classify",
      [](const std::string& root, const std::string& object,
         const std::vector<std::string>& folders, const Recognise& r, const std::string& plan) {
        if (folders.empty()) throw InvalidArgument("folders: expected at least one recording");
        std::string json;
        {
          py::gil_scoped_release release;
          const pbd::InformationSystem system = pbd::OpenInformationSystem(root);
          const pbd::ObjectEntry& entry = system.object(object);
          const pbd::ObjectSystem trained = pbd::LoadObjectSystem(system, entry);
          std::vector<pbd::PrimitiveRecording> recordings;
          for (const auto& f : folders) {
            recordings.push_back(
                pbd::ReadRecordingFolder(f, trained.model.variables(), system.config));
          }
          const pbd::ActionPlan action_plan =
              pbd::RecognizeProcess(trained, entry.spec, system.workbench, recordings,
                                    r.Apply(Base(0)))
                  .plan;
          if (!plan.empty()) pbd::WriteActionPlan(plan, action_plan);
          json = io::DumpJson(pbd::ToJson(action_plan));
        }
        return JsonToPython(json);
      },
      py::arg("root"), py::arg("object"), py::arg("folders"), py::kw_only(),
      py::arg("recognise") = Recognise{}, py::arg("plan") = "",
      R"(`apprentice pbd classify`: seed 003 Algorithm 2 over the segmentations of one
or more demonstrations of one process; returns the action plan (written to
`plan` too when given; docs/schemas/action-plan.schema.json).)");
  sub.def(
      "evaluate",
      [](const std::string& root, const std::string& protocol, int threads, const Recognise& r,
         const std::string& command_line) {
        std::string json;
        {
          py::gil_scoped_release release;
          pbd::CheckNoPendingRewrite(root);
          const pbd::InformationSystem system = pbd::OpenInformationSystem(root);
          const pbd::SystemOptions o = r.Apply(Base(threads));
          std::vector<pbd::Evaluation> evaluations;
          if (protocol == "seed") {
            evaluations.push_back(pbd::EvaluateSeedProtocol(system, o));
          } else if (protocol == "subjects") {
            evaluations.push_back(pbd::EvaluateHeldOutSubjects(system, o));
          } else {
            throw InvalidArgument(
                fmt::format("protocol {}: expected seed or subjects", QuoteFound(protocol)));
          }
          json = io::DumpJson(pbd::EvaluationToJson(
              evaluations, CurrentProvenance(command_line, std::nullopt, ThreadsUsed(threads))));
        }
        return JsonToPython(json);
      },
      py::arg("root"), py::kw_only(), py::arg("protocol") = "seed", py::arg("threads") = 0,
      py::arg("recognise") = Recognise{}, py::arg("command_line") = "",
      R"(`apprentice pbd evaluate`: every metric of seed 003 section 4 under the seed's
protocol ("seed": trained models, leave-one-out) or held-out subjects
("subjects"); the metrics JSON as a dict.)");
}

}  // namespace apprentice::python
