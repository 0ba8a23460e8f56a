// SPDX-License-Identifier: Apache-2.0
// `apprentice hmm fit|score|decode`.

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/models/hmm_parameters.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"
#include "context.h"

namespace apprentice::cli {
namespace {

using GaussianHmm = models::Hmm<models::GaussianDiagEmission>;

// --topology: "ergodic", "left-right" or "left-right:MAXJUMP".
struct Topology {
  bool ergodic = true;
  int max_jump = 1;
};

Topology ParseTopology(const std::string& text) {
  if (text == "ergodic") return {};
  const std::string prefix = "left-right";
  if (text == prefix) return {.ergodic = false, .max_jump = 1};
  if (text.starts_with(prefix + ":")) {
    const std::string jump = text.substr(prefix.size() + 1);
    int value = 0;
    auto [end, ec] = std::from_chars(jump.data(), jump.data() + jump.size(), value);
    if (ec == std::errc() && end == jump.data() + jump.size() && value >= 1) {
      return {.ergodic = false, .max_jump = value};
    }
  }
  throw InvalidArgument(fmt::format(
      "--topology {}: expected ergodic, left-right or left-right:MAXJUMP (MAXJUMP an integer >= 1)",
      text));
}

// The stream to use: `requested`, or the primary (first) stream.
const StreamDefinition& FindStream(const Dataset& d, const std::string& requested) {
  if (requested.empty()) return d.streams().front();
  std::string names;
  for (const auto& s : d.streams()) {
    if (s.name == requested) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw InvalidArgument(
      fmt::format("--stream {}: no such stream, expected one of: {}", requested, names));
}

// One view per demonstration of the stream `name` (views into `d`, no copies).
std::vector<ConstFramesView> Sequences(const Dataset& d, const std::string& name) {
  std::vector<ConstFramesView> out;
  out.reserve(d.size());
  for (const auto& demo : d.demonstrations()) {
    const FrameMatrix& f = demo.stream(name).frames();
    out.emplace_back(f.data(), f.rows(), f.cols());
  }
  return out;
}

int64_t TotalFrames(const std::vector<ConstFramesView>& sequences) {
  int64_t total = 0;
  for (const auto& x : sequences) total += x.rows();
  return total;
}

// A Gaussian HMM from a model file whose dimensions match the stream; every
// mismatch is invalid input in the model file.
struct LoadedModel {
  models::HmmModelFile file;
  GaussianHmm hmm;
};

LoadedModel LoadModel(const std::string& path, const StreamDefinition& def) {
  models::HmmModelFile file = models::ReadHmmModel(path);
  const Location where{.file = path};
  std::optional<GaussianHmm> hmm;
  try {
    hmm.emplace(models::GaussianDiagHmm(file.hmm));
  } catch (const InvalidArgument& e) {
    ThrowInputError(where, e.what());
  }
  const Eigen::Index dims = hmm->emission().num_dimensions();
  const auto channels = static_cast<Eigen::Index>(def.channels.size());
  if (dims != channels) {
    ThrowInputError(
        where, fmt::format("model has {} dimensions, expected {} (the channels of stream {})", dims,
                           channels, def.name));
  }
  return {std::move(file), std::move(*hmm)};
}

// Runs `f`, turning the library's InvalidArgument (a sequence the model
// cannot explain) into invalid input of the model file.
template <class F>
auto AsModelInput(const std::string& model_path, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    ThrowInputError(Location{.file = model_path}, e.what());
  }
}

// True when `inner` is `outer` or lies below it (after resolving both).
bool IsInside(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  std::error_code ec;
  const auto a = std::filesystem::weakly_canonical(inner, ec);
  const auto b = std::filesystem::weakly_canonical(outer, ec);
  auto [end_b, end_a] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
  if (end_b == b.end()) return true;
  // A trailing "" element (path ends in '/') of the outer path does not count.
  return std::next(end_b) == b.end() && end_b->empty();
}

void AddFit(CLI::App& hmm, Context& context) {
  struct Options {
    std::string dataset, stream, topology = "ergodic", output, json;
    int states = 0;
    int iterations = 100;
    double tolerance = 1e-6;
    double variance_floor = 1e-3;
    uint64_t seed = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* fit =
      hmm.add_subcommand("fit", "Train a Gaussian HMM on a dataset's demonstrations (Baum-Welch)");
  fit->footer(
      R"(One sequence per demonstration: its primary (first) stream, or --stream NAME. Emissions
are Gaussians with diagonal covariance. Start models: ergodic = uniform start, stay 0.5,
emissions from k-means (k-means++ seeded with --seed); left-right[:MAXJUMP] = start in
state 0, stay 0.9, jumps of up to MAXJUMP (default 1) states forward, emissions from
cutting every sequence into N equal parts. Training stops after --iterations updates or
when an update gains less than --tolerance relative log-likelihood. The model file is
identical for any --threads.

Examples:
  apprentice hmm fit examples/workbench --states 3 --topology left-right -o model.json
  apprentice hmm fit examples/workbench --states 5 --seed 7 -o model.json --json trace.json
  apprentice hmm fit data/ --states 8 --topology left-right:2 --stream glove -o m.json -q)");
  fit->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  fit->add_option("--states", o->states, "Number of hidden states")
      ->required()
      ->check(CLI::Range(1, 100000));
  fit->add_option("--topology", o->topology, "ergodic, left-right or left-right:MAXJUMP")
      ->capture_default_str();
  fit->add_option("--stream", o->stream, "Stream to train on (default: the primary stream)");
  fit->add_option("--iterations", o->iterations, "Parameter updates at most")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  fit->add_option("--tolerance", o->tolerance,
                  "Relative log-likelihood gain to stop at (< 0: never stop early)")
      ->capture_default_str();
  fit->add_option("--variance-floor", o->variance_floor,
                  "Smallest variance of any state and dimension")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fit->add_option("--seed", o->seed, "Seed of the k-means initialisation (ergodic)")
      ->capture_default_str();
  fit->add_option("-o,--output", o->output, "Model file to write")->required();
  fit->add_option("--json", o->json,
                  "Also write the training trace as JSON to FILE ('-' = stdout only)");
  fit->callback([&context, o] {
    const Topology topology = ParseTopology(o->topology);
    Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::string stream = FindStream(d, o->stream).name;
    const std::vector<ConstFramesView> sequences = Sequences(d, stream);
    const Eigen::Index n = o->states;
    const train::EmissionInitOptions init{.seed = o->seed, .variance_floor = o->variance_floor};
    GaussianHmm start =
        topology.ergodic
            ? GaussianHmm(train::ErgodicChain(n), train::KMeansGaussian(sequences, n, init))
            : GaussianHmm(train::LeftToRightChain(n, topology.max_jump),
                          train::UniformSegmentationGaussian(sequences, n, init));
    train::BaumWelchOptions options;
    options.max_iterations = o->iterations;
    options.tolerance = o->tolerance;
    options.emission.variance_floor = o->variance_floor;
    options.reporter = context.reporter;
    auto result = train::BaumWelch<models::GaussianDiagEmission>(start, sequences, options);
    // The seed is recorded only where randomness was involved (k-means++).
    const std::optional<uint64_t> seed =
        topology.ergodic ? std::optional<uint64_t>(o->seed) : std::nullopt;
    models::WriteHmmModel(o->output, models::ToParameters(result.model),
                          CurrentProvenance(context.command_line, seed, omp_get_max_threads()));

    const double final_ll = result.log_likelihoods.empty() ? 0.0 : result.log_likelihoods.back();
    const int64_t frames = TotalFrames(sequences);
    if (!context.quiet && o->json != "-") {
      fmt::print(
          "wrote {}: {} states, {} dimensions, {} updates, {}; log-likelihood {:.6g} ({:.6g} per "
          "frame)\n",
          o->output, n, result.model.emission().num_dimensions(), result.updates,
          result.converged ? "converged" : "not converged", final_ll,
          frames > 0 ? final_ll / static_cast<double>(frames) : 0.0);
      if (!result.states_without_data.empty()) {
        std::string list;
        for (auto s : result.states_without_data)
          list += fmt::format("{}{}", list.empty() ? "" : ", ", s);
        fmt::print("states without data in the last iteration (emissions kept): {}\n", list);
      }
    }
    if (!o->json.empty()) {
      io::Json j;
      j["format"] = "apprentice-hmm-fit";
      j["version"] = 1;
      j["log_likelihoods"] = result.log_likelihoods;
      j["updates"] = result.updates;
      j["converged"] = result.converged;
      std::vector<int64_t> empty(result.states_without_data.begin(),
                                 result.states_without_data.end());
      j["states_without_data"] = empty;
      WriteJsonOutput(o->json, j);
    }
  });
}

void AddScore(CLI::App& hmm, Context& context) {
  struct Options {
    std::string dataset, model, stream, json;
  };
  auto o = std::make_shared<Options>();
  CLI::App* score =
      hmm.add_subcommand("score", "Log-likelihood of each demonstration under an HMM");
  score->footer(
      R"(Prints, per demonstration, the forward log-likelihood log p(x | model) of its stream and
the value per frame, then the total over all demonstrations. The model's dimensions must
equal the stream's channels (exit code 3 otherwise).

Examples:
  apprentice hmm score examples/workbench --model model.json
  apprentice hmm score data/ --model model.json --stream glove --json scores.json
  apprentice hmm score data/ --model model.json --json - | jq .total_log_likelihood)");
  score->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  score->add_option("--model", o->model, "HMM model file (from 'hmm fit')")->required();
  score->add_option("--stream", o->stream, "Stream to score (default: the primary stream)");
  score->add_option("--json", o->json, "Also write the scores as JSON to FILE ('-' = stdout only)");
  score->callback([&context, o] {
    Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::string stream = FindStream(d, o->stream).name;
    const LoadedModel m = LoadModel(o->model, FindStream(d, stream));
    const std::vector<ConstFramesView> sequences = Sequences(d, stream);
    std::vector<double> ll(sequences.size());
    for (size_t k = 0; k < sequences.size(); ++k) {
      ll[k] = AsModelInput(o->model, [&] { return m.hmm.LogLikelihood(sequences[k]); });
    }
    double total = 0.0;
    for (double v : ll) total += v;
    const auto per_frame = [](double v, int64_t frames) {
      return fmt::format("{:.4f}", frames > 0 ? v / static_cast<double>(frames) : 0.0);
    };
    if (o->json != "-") {
      std::vector<std::vector<std::string>> rows;
      for (size_t k = 0; k < sequences.size(); ++k) {
        rows.push_back({d[k].id, fmt::format("{}", sequences[k].rows()),
                        fmt::format("{:.4f}", ll[k]), per_frame(ll[k], sequences[k].rows())});
      }
      const int64_t frames = TotalFrames(sequences);
      rows.push_back({"total", fmt::format("{}", frames), fmt::format("{:.4f}", total),
                      per_frame(total, frames)});
      fmt::print("{}",
                 FormatTable({"demonstration", "frames", "log-likelihood", "per frame"}, rows));
    }
    if (!o->json.empty()) {
      io::Json j;
      j["format"] = "apprentice-hmm-score";
      j["version"] = 1;
      io::Json demos = io::Json::array();
      for (size_t k = 0; k < sequences.size(); ++k) {
        demos.push_back(
            {{"id", d[k].id}, {"frames", sequences[k].rows()}, {"log_likelihood", ll[k]}});
      }
      j["demonstrations"] = std::move(demos);
      j["total_log_likelihood"] = total;
      WriteJsonOutput(o->json, j);
    }
  });
}

void AddDecode(CLI::App& hmm, Context& context) {
  struct Options {
    std::string dataset, model, out, stream;
  };
  auto o = std::make_shared<Options>();
  CLI::App* decode =
      hmm.add_subcommand("decode", "Most probable state path of each demonstration (Viterbi)");
  decode->footer(
      R"(Writes one segment label file per demonstration, OUT/<id>.states.labels.csv, in frames
(header start,end,label; end exclusive). Labels are the model's state names, or s0, s1, ...
OUT must not be the dataset folder or lie inside it.

Examples:
  apprentice hmm decode examples/workbench --model model.json --out decoded/
  apprentice hmm decode data/ --model model.json --stream glove --out runs/states)");
  decode->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  decode->add_option("--model", o->model, "HMM model file (from 'hmm fit')")->required();
  decode->add_option("--out", o->out, "Folder for the label files (created if needed)")->required();
  decode->add_option("--stream", o->stream, "Stream to decode (default: the primary stream)");
  decode->callback([&context, o] {
    if (IsInside(o->out, o->dataset)) {
      throw InvalidArgument(
          fmt::format("--out {}: inside the dataset folder {}, expected a folder outside it "
                      "(decoding never writes into "
                      "its input)",
                      o->out, o->dataset));
    }
    Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::string stream = FindStream(d, o->stream).name;
    const LoadedModel m = LoadModel(o->model, FindStream(d, stream));
    std::vector<std::string> names = m.file.hmm.state_names;
    if (names.empty()) {
      for (Eigen::Index i = 0; i < m.hmm.num_states(); ++i) names.push_back(fmt::format("s{}", i));
    }
    const LabelVocabulary vocabulary(names);
    const std::vector<ConstFramesView> sequences = Sequences(d, stream);
    const std::filesystem::path out(o->out);
    for (size_t k = 0; k < sequences.size(); ++k) {
      models::ViterbiPath path = AsModelInput(o->model, [&] { return m.hmm.Decode(sequences[k]); });
      if (static_cast<Eigen::Index>(path.states.size()) != sequences[k].rows()) {
        ThrowInputError(
            Location{.file = o->model},
            fmt::format("demonstration {} has no possible state path under the model", d[k].id));
      }
      const Segments segments = Segments::FromTrack(LabelTrack(std::move(path.states)));
      const std::filesystem::path file = out / (d[k].id + ".states.labels.csv");
      std::error_code ec;
      std::filesystem::create_directories(file.parent_path(), ec);
      if (ec)
        throw IoError(
            fmt::format("cannot create folder {}: {}", file.parent_path().string(), ec.message()));
      io::WriteFileAtomically(file.string(), io::FormatLabelCsv(segments, vocabulary));
    }
    if (!context.quiet) {
      fmt::print("wrote {} state label files to {}\n", sequences.size(), o->out);
    }
  });
}

}  // namespace

void AddHmmCommands(CLI::App& app, Context& context) {
  CLI::App* hmm =
      app.add_subcommand("hmm", "Train hidden Markov models, score and decode demonstrations");
  AddFit(*hmm, context);
  AddScore(*hmm, context);
  AddDecode(*hmm, context);
}

}  // namespace apprentice::cli
