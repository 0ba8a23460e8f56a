// SPDX-License-Identifier: Apache-2.0
// `apprentice assist simulate`: the assisted co-manipulation experiment of
// seed 004 section VII in simulation (assist/experiment.h; docs/assist.md,
// "The simulation experiment").

#include <omp.h>

#include <chrono>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apprentice/assist/experiment.h"
#include "apprentice/core/provenance.h"
#include "apprentice/report/assist_report.h"
#include "assist_anchor.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

struct SimulateSettings {
  int trials = 9, paths = 3;
  uint64_t seed = 20261224;
  double kp = 0.0, kd = 30.0;
  double relative_cutoff = assist::TreeOptions{}.relative_cutoff;
  std::string anchor, json, report;
};

void RunSimulate(const SimulateSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--json", s.json}, {"--report", s.report}}, {});
  assist::ExperimentOptions o;
  o.trials = s.trials;
  o.paths = s.paths;
  o.seed = s.seed;
  // The frame carries no yaw angle, so the position gain acts on x, y only;
  // --kd replaces the seed's x, y damping gains, yaw keeps 0.1 N m s/rad.
  o.simulation.law.kp.diagonal() << s.kp, s.kp, 0.0;
  o.simulation.law.kd.diagonal().head<2>().setConstant(s.kd);
  o.assistant.learner.tree.relative_cutoff = s.relative_cutoff;
  if (!s.anchor.empty()) o.assistant.learner.predict.anchor = AnchorNamed(s.anchor);
  o.reporter = context.reporter;
  const auto started = std::chrono::steady_clock::now();
  const assist::ExperimentResult r = assist::RunExperiment(o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (s.json != "-") {
    fmt::print(
        "trial path      effort unassisted / assisted / oracle (N s)   furcation |F_y| "
        "(N s)   queries\n");
    for (const assist::TrialRecord& t : r.trials) {
      fmt::print(
          "{:5} {:<9} {:8.1f} / {:8.1f} / {:8.1f}   {:6.1f} / {:6.1f} / {:6.1f}   {}\n",
          t.script.trial,
          t.script.switch_path >= 0 ? fmt::format("{}->{}", t.script.path, t.script.switch_path)
                                    : fmt::format("{}", t.script.path),
          t.unassisted.metrics.effort_n_s, t.assisted.metrics.effort_n_s,
          t.oracle.metrics.effort_n_s, t.unassisted.furcation_effort_n_s,
          t.assisted.furcation_effort_n_s, t.oracle.furcation_effort_n_s, t.dialogue.queries);
    }
    fmt::print("criterion (last {} trials): assisted {:.1f} N s vs unassisted {:.1f} N s: {}\n",
               r.criterion.trials, r.criterion.assisted_effort_n_s,
               r.criterion.unassisted_effort_n_s, r.criterion.holds ? "holds" : "does not hold");
    fmt::print("wall time {:.1f} s\n", seconds);
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, report::AssistSimulationToJson(r));
  if (!s.report.empty()) {
    report::WriteAssistSimulationReport(
        s.report, r, CurrentProvenance(context.command_line, s.seed, omp_get_max_threads()));
  }
}

}  // namespace

void AddAssistSimulate(CLI::App& assist, Context& context) {
  auto s = std::make_shared<SimulateSettings>();
  CLI::App* simulate = assist.add_subcommand(
      "simulate", "Simulated co-manipulation: the online learner assisting a scripted partner");
  simulate->footer(R"(Per trial (MakeTrials: trial i intends path i mod --paths; the fifth
switches path mid-trial), the same script is run unassisted (a passive follower),
with an oracle that reads the intended motion 0.3 s ahead (the upper bound), and
assisted by the online learner as it stands after the previous trials; the
learner then learns from the assisted run. Effort = integral of |u_h| dt (N s).
The criterion: over the last 3 trials the mean assisted effort is below the
unassisted one. docs/assist.md, "The simulation experiment".

Examples:
  apprentice assist simulate --json r.json --report r.html
  apprentice assist simulate --trials 12 --seed 3 --kp 50 --json -)");
  simulate->add_option("--trials", s->trials, "Trials in the session")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  simulate->add_option("--paths", s->paths, "Paths used (of the 3 built in)")
      ->check(CLI::Range(1, 3))
      ->capture_default_str();
  simulate->add_option("--seed", s->seed, "Seed of the trials' timing, deviation and noise")
      ->capture_default_str();
  simulate
      ->add_option("--kp", s->kp,
                   "Eq. 4 position gain on x and y (N/m); the seed's 0 leaves only the velocity")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  simulate->add_option("--kd", s->kd, "Eq. 4 velocity gain on x and y (N s/m), the seed's 30")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  simulate
      ->add_option("--relative-cutoff", s->relative_cutoff,
                   "The learner's tree threshold relative to the median distance among the 16 "
                   "most recent segments (TreeOptions::relative_cutoff)")
      ->check(CLI::Range(1e-9, 0.999999))
      ->capture_default_str();
  AddAnchorOption(simulate, s->anchor,
                  "Where the learner's predictions stand: observed = the frame plus the model's "
                  "displacement over the horizon (default), model = seed 004's eq. 2 as written, "
                  "blend = the model's while the frame is within its spread");
  simulate->add_option("--json", s->json, "Write the results as JSON to FILE ('-' = stdout only)");
  simulate->add_option("--report", s->report, "Write the HTML report to FILE");
  simulate->callback([&context, s] { RunSimulate(*s, context); });
}

}  // namespace apprentice::cli
