// SPDX-License-Identifier: Apache-2.0
// `apprentice model check`.

#include <memory>
#include <string>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/io/hhmm_file.h"
#include "apprentice/io/hmm_file.h"
#include "apprentice/io/imitation_file.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"
#include "apprentice/io/primitive_tree_file.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/pbd/system.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {

namespace {

// `model check` of an "hhmm" file: both levels, the counts, the shared and
// free primitives, each activity's primitives.
void CheckHhmm(const std::string& path, const std::string& json_out) {
  const io::HhmmModelFile m = io::ReadHhmmModel(path);
  const io::Json d = io::HhmmModelDescription(path, m);
  if (json_out != "-") {
    const models::HhmmParameters& h = m.hhmm;
    const models::FrameWidth frame = models::FrameWidthOf(models::MakeEmission(h.emission));
    fmt::print(
        "{}: valid hhmm model (version {}), {} activities ({}) over {} primitives ({}), "
        "{} production and {} product states, {} emission over {} {}\n",
        path, m.header.version, h.activities.size(), h.activity_level, h.primitives.size(),
        h.primitive_level, d["production_states"].get<int64_t>(),
        d["product_states"].get<int64_t>(), models::EmissionTypeName(h.emission), frame.count,
        frame.unit);
    const auto list = [](const io::Json& names) {
      std::string s;
      for (const auto& n : names) s += (s.empty() ? "" : ", ") + n.get<std::string>();
      return s.empty() ? std::string("none") : s;
    };
    fmt::print("shared primitives: {}\nfree primitives: {}\n", list(d["shared_primitives"]),
               list(d["free_primitives"]));
    for (const auto& a : h.activities) {
      fmt::print("  {}: {}\n", a.name, list(d["activity_primitives"][a.name]));
    }
    fmt::print("written by apprentice {} ({}), command: {}\n",
               m.header.provenance.apprentice_version, m.header.provenance.git_commit,
               m.header.provenance.command_line.empty() ? "(library call)"
                                                        : m.header.provenance.command_line);
  }
  if (!json_out.empty()) WriteJsonOutput(json_out, d);
}

// `model check` of a "primitive-tree" file: channels, nodes, segments, graph.
void CheckPrimitiveTree(const std::string& path, const std::string& json_out) {
  const io::PrimitiveTreeModelFile m = io::ReadPrimitiveTreeModel(path);
  const io::Json d = io::PrimitiveTreeModelDescription(path, m);
  if (json_out != "-") {
    fmt::print(
        "{}: valid primitive-tree model (version {}), {} channels, {} states per primitive, "
        "{} nodes ({} top-level), {} segments, {} graph edges\n",
        path, m.header.version, m.model.channels.size(), d["states"].get<int>(),
        m.model.nodes.size(), d["top_level"].size(), m.model.segments.size(),
        m.model.graph.counts().size());
    for (const auto& n : m.model.nodes) {
      fmt::print("  node {}: parent {}, {} members, {} children, {:.1f} frames{}{}\n", n.id,
                 n.parent, n.members.size(), n.children.size(), n.model.duration,
                 n.merged ? ", merged" : "", n.label.empty() ? "" : ", label '" + n.label + "'");
    }
    fmt::print("written by apprentice {} ({}), command: {}\n",
               m.header.provenance.apprentice_version, m.header.provenance.git_commit,
               m.header.provenance.command_line.empty() ? "(library call)"
                                                        : m.header.provenance.command_line);
  }
  if (!json_out.empty()) WriteJsonOutput(json_out, d);
}

// `model check` of an "imitation" file: the modalities, and per gesture its
// states and PCA components per modality.
void CheckImitation(const std::string& path, const std::string& json_out) {
  const io::ImitationModelFile m = io::ReadImitationModel(path);
  const io::Json d = io::ImitationModelDescription(path, m);
  if (json_out != "-") {
    const imitation::ImitationModel& x = m.model;
    std::string modalities;
    for (const auto& mod : x.modalities) {
      modalities += fmt::format("{}{} ({} channels of {})", modalities.empty() ? "" : ", ",
                                mod.name, mod.channels.size(), mod.stream);
    }
    fmt::print(
        "{}: valid imitation model (version {}), {} gestures by '{}', {} frames, "
        "modalities {}, rejection rule {}\n",
        path, m.header.version, x.gestures.size(), x.label_key, x.frames, modalities,
        imitation::ToString(x.rule));
    for (const auto& g : x.gestures) {
      std::string components;
      for (size_t k = 0; k < g.pca.size(); ++k) {
        components += fmt::format("{}{} {}", components.empty() ? "" : ", ", x.modalities[k].name,
                                  g.pca[k].num_components());
      }
      fmt::print("  {}: {} states, components {}, {} demonstrations\n", g.name, g.hmm.num_states(),
                 components, g.demonstrations);
    }
    fmt::print("written by apprentice {} ({}), command: {}\n",
               m.header.provenance.apprentice_version, m.header.provenance.git_commit,
               m.header.provenance.command_line.empty() ? "(library call)"
                                                        : m.header.provenance.command_line);
  }
  if (!json_out.empty()) WriteJsonOutput(json_out, d);
}

// `model check` of an "svm-hmm-recognizer" file (from 'recognize fit').
void CheckSvmHmmRecognizer(const std::string& path, const std::string& json_out) {
  const recognition::SvmHmmRecognizerFile m = recognition::ReadSvmHmmRecognizer(path);
  const io::Json d = recognition::SvmHmmRecognizerDescription(path, m);
  if (json_out != "-") {
    const io::Json& decoder = d["decoder"];
    fmt::print(
        "{}: valid svm-hmm-recognizer (version {}), {} labels at level '{}' ({}), {} features "
        "from {} input channels, SVM C {} gamma {:.6g} with {} support vectors, HMM of {} states "
        "({} emission, {} durations, {} decoding, weight {})\n",
        path, m.header.version, d["labels"].size(), m.recognizer.level(),
        fmt::join(m.recognizer.labels().names(), ", "), m.recognizer.dimension(),
        d["input_channels"].size(), m.recognizer.svm().parameters().c,
        m.recognizer.svm().parameters().gamma, m.recognizer.svm().num_support_vectors(),
        decoder["states"].get<int64_t>(), decoder["emission"].get<std::string>(),
        decoder["duration"].get<std::string>(), decoder["decode"].get<std::string>(),
        decoder["emission_weight"].get<double>());
    const Provenance& p = m.header.provenance;
    fmt::print("written by apprentice {} ({}), command: {}\n", p.apprentice_version, p.git_commit,
               p.command_line.empty() ? "(library call)" : p.command_line);
  }
  if (!json_out.empty()) WriteJsonOutput(json_out, d);
}

}  // namespace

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
Kinds: hmm (from 'hmm fit'), hhmm (from 'hhmm fit': prints both levels, the counts, the
shared and free primitives and each activity's primitives), imitation (from 'imitate fit':
the modalities, and per gesture its states and PCA components), svm-hmm-recognizer (from
'recognize fit': labels, features, the SVM and the HMM decoder) and the pbd system files.

Examples:
  apprentice model check model.json
  apprentice model check hhmm.json
  apprentice model check model.json --json -)");
  check->add_option("FILE", *path, "Model file")->required();
  check->add_option("--json", *json_out,
                    "Write the description as JSON to FILE ('-' = stdout only)");
  check->callback([path, json_out] {
    RefuseInputsAsOutputs({{"--json", *json_out}}, {*path});
    // The pbd system files (seed 003 models, confusion, settings) and the
    // hhmm files have their own readers; every other kind goes to the "hmm"
    // reader, which rejects unknown kinds by name.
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
      if (io::PeekModelKind(doc.root()) == "hhmm") {
        CheckHhmm(*path, *json_out);
        return;
      }
      if (io::PeekModelKind(doc.root()) == "primitive-tree") {
        CheckPrimitiveTree(*path, *json_out);
        return;
      }
      if (io::PeekModelKind(doc.root()) == "imitation") {
        CheckImitation(*path, *json_out);
        return;
      }
      if (io::PeekModelKind(doc.root()) == recognition::kSvmHmmRecognizerKind) {
        CheckSvmHmmRecognizer(*path, *json_out);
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
