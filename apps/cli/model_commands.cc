// SPDX-License-Identifier: Apache-2.0
// `apprentice model check`.

#include <memory>
#include <string>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/hmm_file.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/pbd/system.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {

void AddModelCommands(CLI::App& app, Context& /*context*/) {
  CLI::App* model = app.add_subcommand("model", "Inspect and validate model files");
  model->footer(R"(Examples:
  apprentice model check model.json
Run 'apprentice model COMMAND --help' for a command's options and examples.)");

  auto path = std::make_shared<std::string>();
  auto json_out = std::make_shared<std::string>();
  CLI::App* check = model->add_subcommand("check", "Validate a model file and print what it holds");
  check->footer(R"(Checks the format, version, kind and every parameter (shapes, finite values,
stochastic rows within 1e-9, positive variances). Errors name the file and the JSON
Pointer of the value, e.g.  model.json:/transmat/3: row sums to 0.97, expected 1.

Examples:
  apprentice model check model.json
  apprentice model check model.json --json -)");
  check->add_option("FILE", *path, "Model file")->required();
  check->add_option("--json", *json_out,
                    "Write the description as JSON to FILE ('-' = stdout only)");
  check->callback([path, json_out] {
    RefuseInputsAsOutputs({{"--json", *json_out}}, {*path});
    // The pbd system files (seed 003 models, confusion, settings) have their
    // own reader; every other kind goes to the "hmm" reader, which rejects
    // unknown kinds by name.
    {
      const io::JsonDocument doc = io::ReadJsonFile(*path);
      if (io::PeekModelKind(doc.root()).rfind("pbd-", 0) == 0) {
        const std::string description = pbd::DescribeSystemFile(*path);
        if (*json_out != "-") fmt::print("{}: {}\n", *path, description);
        if (!json_out->empty()) {
          WriteJsonOutput(*json_out, io::Json{{"file", *path},
                                              {"kind", io::PeekModelKind(doc.root())},
                                              {"description", description}});
        }
        return;
      }
    }
    const io::HmmModelFile m = io::ReadHmmModel(*path);
    const auto& h = m.hmm;
    const std::string emission = models::EmissionTypeName(h.emission);
    const models::FrameWidth frame = models::FrameWidthOf(io::EngineHmm(m, *path));
    if (*json_out != "-") {
      fmt::print("{}: valid {} model (version {}), {} states, {} emission over {} {}{}\n", *path,
                 m.header.kind, m.header.version, h.num_states(), emission, frame.count, frame.unit,
                 h.exit ? ", with exit probabilities" : "");
      fmt::print("written by apprentice {} ({}), command: {}\n",
                 m.header.provenance.apprentice_version, m.header.provenance.git_commit,
                 m.header.provenance.command_line.empty() ? "(library call)"
                                                          : m.header.provenance.command_line);
    }
    if (!json_out->empty()) {
      WriteJsonOutput(*json_out, io::HmmModelDescription(*path, m, frame));
    }
  });
}

}  // namespace apprentice::cli
