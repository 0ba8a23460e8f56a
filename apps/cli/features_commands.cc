// SPDX-License-Identifier: Apache-2.0
// `apprentice features fit|apply`: fit a preprocessing pipeline on a dataset
// and write the derived streams into a new dataset.

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/chunk_exchange.h"
#include "apprentice/core/dataset.h"
#include "apprentice/core/distributed.h"
#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/sequence_input.h"
#include "apprentice/train/sharding.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;

// A demonstration as --demos and --subjects see it.
struct Candidate {
  std::string id, subject;
};

std::vector<Candidate> CandidatesOf(const Dataset& d) {
  std::vector<Candidate> out;
  for (size_t i = 0; i < d.size(); ++i) out.push_back({d[i].id, d[i].subject});
  return out;
}

std::vector<Candidate> CandidatesOf(const io::DatasetIndex& index) {
  std::vector<Candidate> out;
  for (const auto& e : index.demonstrations) out.push_back({e.id, e.subject});
  return out;
}

// The demonstrations chosen by --demos and --subjects (all when neither is given).
std::vector<size_t> Chosen(const std::vector<Candidate>& d, const std::vector<std::string>& demos,
                           const std::vector<std::string>& subjects) {
  for (const auto& id : demos) {
    if (std::none_of(d.begin(), d.end(), [&](const Candidate& c) { return c.id == id; })) {
      throw InvalidArgument(fmt::format(
          "--demos: expected demonstration ids of the dataset, found {}", QuoteFound(id)));
    }
  }
  std::vector<std::string> known;  // Sorted distinct non-empty, as Dataset::subjects.
  for (const auto& c : d) {
    if (!c.subject.empty()) known.push_back(c.subject);
  }
  std::sort(known.begin(), known.end());
  known.erase(std::unique(known.begin(), known.end()), known.end());
  for (const auto& s : subjects) {
    if (std::find(known.begin(), known.end(), s) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InvalidArgument(
          fmt::format("--subjects: expected subjects of the dataset ({}), found {}",
                      list.empty() ? "none" : list, QuoteFound(s)));
    }
  }
  std::vector<size_t> out;
  for (size_t i = 0; i < d.size(); ++i) {
    const bool demo_ok =
        demos.empty() || std::find(demos.begin(), demos.end(), d[i].id) != demos.end();
    const bool subject_ok = subjects.empty() || std::find(subjects.begin(), subjects.end(),
                                                          d[i].subject) != subjects.end();
    if (demo_ok && subject_ok) out.push_back(i);
  }
  if (out.empty()) {
    throw InvalidArgument("--demos / --subjects: expected at least one demonstration, found none");
  }
  return out;
}

// Turns a library InvalidArgument about the data into invalid input of `file`.
template <class F>
auto AsInput(const std::string& file, const std::string& what, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    ThrowInputError(Location{.file = file}, fmt::format("{}: {}", what, e.what()));
  }
}

// A label track on the frame axis of `from` carried to the axis of `to` (the
// same recording on a new time axis): each new frame takes the label of the
// last old frame at or before its time (zero-order hold, so labels are never
// blended), the first frame's before the start.
LabelTrack Retimed(const LabelTrack& track, const TimeSeries& from, const TimeSeries& to) {
  std::vector<int32_t> labels(static_cast<size_t>(to.num_frames()));
  const int64_t n = from.num_frames();
  for (int64_t t = 0; t < to.num_frames(); ++t) {
    const double time = to.Time(t);
    int64_t i = from.FrameAtOrAfter(time);
    // Rounding of the new grid (t0 + k / rate) must not skip a frame at that time.
    if (i == n || from.Time(i) > time + 1e-9 * std::max(1.0, std::abs(time))) --i;
    labels[static_cast<size_t>(t)] = track[std::clamp<int64_t>(i, 0, n - 1)];
  }
  return LabelTrack(std::move(labels));
}

// Runs `f`; running out of memory becomes a runtime error (exit 1) that names
// the stage, since the top-level handler (main.cc) knows only the command.
// The failed allocation never happened, so there is memory for the message.
template <class F>
auto OutOfMemoryIn(const std::string& stage, F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    throw Error(fmt::format("out of memory while {}", stage));
  }
}

// The lengths of stream `stream` of the chosen demonstrations, for the
// pipeline's parameter checks (Pipeline::CheckLengths).
std::vector<features::SeriesLength> Lengths(const Dataset& d, const std::vector<size_t>& chosen,
                                            const std::string& stream) {
  std::vector<features::SeriesLength> out;
  for (size_t i : chosen) out.push_back(features::LengthOf(d[i].stream(stream)));
  return out;
}

struct FitOptions {
  std::string dataset, pipeline, output, stream;
  std::vector<std::string> demos, subjects;
};

// What `features fit` reads: the stream, the lengths of every chosen
// demonstration (in the order chosen) and the demonstrations this process
// holds: local[chosen[i - begin]] is chosen demonstration i, for i in [begin,
// end).
struct FitData {
  StreamDefinition def;
  std::vector<features::SeriesLength> lengths;
  Dataset local;
  std::vector<size_t> chosen;
  size_t begin = 0;
};

// Alone, the whole dataset is loaded and checked. Distributed
// (docs/distributed.md), rank r loads only the chosen demonstrations of its
// chunks (train/sharding.h ShardOf); their lengths are gathered in rank
// order (chunk order), and a bad file is reported by every rank as the lowest
// failing rank's error (the first bad file, as one process reports it).
FitData LoadFitData(const FitOptions& o, Context& context) {
  if (context.processes() == 1) {
    Dataset d = io::LoadDataset(o.dataset, {.reporter = context.reporter});
    const StreamDefinition def = FindStream(d, o.stream);
    std::vector<size_t> chosen = Chosen(CandidatesOf(d), o.demos, o.subjects);
    std::vector<features::SeriesLength> lengths = Lengths(d, chosen, def.name);
    return {def, std::move(lengths), std::move(d), std::move(chosen), 0};
  }
  const io::DatasetIndex index = io::ReadDatasetIndex(o.dataset);
  const Dataset definitions(index.name, index.streams, index.levels, {});
  const StreamDefinition def = FindStream(definitions, o.stream);
  const std::vector<size_t> chosen = Chosen(CandidatesOf(index), o.demos, o.subjects);
  const train::Shard shard =
      train::ShardOf(chosen.size(), context.communicator->rank(), context.communicator->size());
  io::DatasetIndex part = index;
  part.demonstrations.clear();
  for (size_t i = shard.begin; i < shard.end; ++i) {
    part.demonstrations.push_back(index.demonstrations[chosen[i]]);
  }
  FitData data{def, {}, definitions, {}, shard.begin};
  for (const std::string& bytes : GatherOrThrow(*context.communicator, [&] {
         std::string out;
         if (part.demonstrations.empty()) return out;
         data.local = io::LoadIndexedDataset(o.dataset, part, {.reporter = context.reporter});
         for (size_t k = 0; k < data.local.size(); ++k) {
           const features::SeriesLength n = features::LengthOf(data.local[k].stream(def.name));
           PutInt(out, n.frames);
           PutArray(out, &n.duration_s, 1);
         }
         return out;
       })) {
    ChunkReader in(bytes);
    while (!in.AtEnd()) {
      features::SeriesLength n;
      n.frames = static_cast<Eigen::Index>(in.Int());
      in.Array(&n.duration_s, 1);
      data.lengths.push_back(n);
    }
  }
  // local[k] is chosen demonstration begin + k.
  for (size_t k = 0; k < shard.end - shard.begin; ++k) data.chosen.push_back(k);
  return data;
}

void AddFit(CLI::App& features, Context& context) {
  auto o = std::make_shared<FitOptions>();
  CLI::App* fit = features.add_subcommand(
      "fit", "Fit a preprocessing pipeline (scaling, PCA, ...) on a dataset's demonstrations");
  fit->footer(
      R"(PIPELINE is a JSON list of steps, for example seed 001's preprocessing:
  [{"median": {"window": 7, "repeat": 2}}, {"gaussian": {"sigma": 2}},
   {"velocity": {"append": true}}, {"scale": {"type": "min-max"}}]
Steps: median, gaussian, moving_average, savgol, velocity, acceleration, scale, select,
pca, quaternion, resample, downsample, normalize_length, and the unit conversions
negate, affine, curve (see docs). Steps that learn
(scale, pca) are fitted on the chosen demonstrations' stream,
one demonstration at a time. The fitted pipeline is written as a model file of kind
"pipeline", for 'features apply' and for recognition.

Examples:
  apprentice features fit examples/workbench --pipeline seed001.json -o fitted.json
  apprentice features fit data/ --pipeline p.json --stream glove --subjects s1,s2 -o f.json)");
  fit->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  fit->add_option("--pipeline", o->pipeline, "Pipeline specification (JSON list of steps)")
      ->required();
  fit->add_option("-o,--output", o->output, "Fitted pipeline file to write")->required();
  fit->add_option("--stream", o->stream, "Stream to fit on (default: the primary stream)");
  fit->add_option("--demos", o->demos, "Fit on these demonstration ids only (comma-separated)")
      ->delimiter(',');
  fit->add_option("--subjects", o->subjects, "Fit on these subjects only (comma-separated)")
      ->delimiter(',');
  fit->callback([&context, o] {
    std::vector<std::string> inputs = InputFiles(o->dataset);
    inputs.push_back(o->pipeline);
    RefuseInputsAsOutputs({{"-o", o->output}}, inputs);
    features::Pipeline pipeline = features::ReadPipelineSpec(o->pipeline);
    size_t fitted_on = 0;
    std::string stream;
    RunOnEveryRank(context, [&] {
      const FitData data = LoadFitData(*o, context);
      pipeline.CheckLengths(data.lengths, "fitted on");
      AsInput(o->dataset, "fitting the pipeline", [&] {
        return OutOfMemoryIn("fitting the pipeline", [&] {
          pipeline.Fit(
              data.def.channels, data.lengths.size(),
              [&](size_t i) {
                const Demonstration& demo = data.local[data.chosen[i - data.begin]];
                try {
                  return demo.stream(data.def.name);
                } catch (const InvalidArgument& e) {
                  throw InvalidArgument(fmt::format("demonstration {}: {}", demo.id, e.what()));
                }
              },
              {.reporter = context.reporter, .communicator = context.communicator});
          return 0;
        });
      });
      fitted_on = data.lengths.size();
      stream = data.def.name;
    });
    if (!context.writes()) return;
    features::WritePipelineFile(
        o->output, pipeline,
        CurrentProvenance(context.command_line, std::nullopt, 1, context.processes()));
    if (!context.quiet) {
      int learning = 0;
      for (size_t i = 0; i < pipeline.size(); ++i) learning += pipeline.step(i).learns() ? 1 : 0;
      fmt::print(
          "wrote {}: {} steps ({} fitted), {} -> {} channels, fitted on {} demonstrations "
          "of stream {}\n",
          o->output, pipeline.size(), learning, pipeline.input_channels().size(),
          pipeline.output_channels().size(), fitted_on, stream);
    }
  });
}

void AddApply(CLI::App& features, Context& context) {
  struct Options {
    std::string dataset, pipeline, out, stream;
  };
  auto o = std::make_shared<Options>();
  CLI::App* apply = features.add_subcommand(
      "apply", "Run a fitted pipeline on every demonstration, writing a new dataset");
  apply->footer(
      R"(Writes a NEW dataset folder OUT: the chosen stream (default the primary) of every
demonstration is replaced by the pipeline's output; the other streams, the metadata and
the labels are carried over (label files in frames; when the pipeline changes the time
axis of the primary stream, each new frame takes the label at its time). The fitted pipeline is copied to
OUT/pipeline.json. OUT must be empty or absent, and neither the dataset folder nor inside it;
the input is never modified. The same input and pipeline give the same bytes.

Examples:
  apprentice features apply examples/workbench --pipeline fitted.json --out features/
  apprentice features apply data/ --pipeline fitted.json --stream glove --out data-features)");
  apply->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  apply->add_option("--pipeline", o->pipeline, "Fitted pipeline file (from 'features fit')")
      ->required();
  apply->add_option("--out", o->out, "New dataset folder to write")->required();
  apply->add_option("--stream", o->stream, "Stream to process (default: the primary stream)");
  apply->callback([&context, o] {
    if (IsInside(o->out, o->dataset)) {
      throw InvalidArgument(fmt::format(
          "--out {}: the dataset folder or inside it, expected a new folder outside {} (apply "
          "never writes into its input)",
          o->out, o->dataset));
    }
    std::vector<std::string> inputs = InputFiles(o->dataset);
    inputs.push_back(o->pipeline);
    RefuseInputsAsOutputs({{"--out", o->out}}, inputs);
    std::error_code ec;
    if (fs::exists(o->out, ec)) {
      if (!fs::is_directory(o->out, ec) || !fs::is_empty(o->out, ec)) {
        throw InvalidArgument(
            fmt::format("--out {}: exists and is not an empty folder, expected a new or empty "
                        "folder (apply never overwrites)",
                        o->out));
      }
    }
    const features::PipelineFile file = features::ReadPipelineFile(o->pipeline);
    const features::Pipeline& pipeline = file.pipeline;
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const StreamDefinition& def = FindStream(d, o->stream);
    if (def.channels != pipeline.input_channels()) {
      std::string expected, found;
      for (const auto& c : pipeline.input_channels())
        expected += (expected.empty() ? "" : ", ") + c.name;
      for (const auto& c : def.channels) found += (found.empty() ? "" : ", ") + c.name;
      ThrowInputError(Location{.file = o->pipeline, .json_pointer = "/input"},
                      fmt::format("the pipeline takes the channels [{}], but stream {} has [{}]",
                                  expected, def.name, found));
    }
    // The same check as at fit time, against the data it is applied to (the
    // pipeline file may have been fitted elsewhere or edited); a demonstration
    // shorter than a window is extended by the step's edge mode, as in `fit`.
    std::vector<size_t> all(d.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    pipeline.CheckLengths(Lengths(d, all, def.name), "applied to");
    std::vector<Demonstration> demos;
    demos.reserve(d.size());
    const auto total = static_cast<int64_t>(d.size());
    for (size_t i = 0; i < d.size(); ++i) {
      ProgressTo(context.reporter, "applying the pipeline", static_cast<int64_t>(i), total);
      Demonstration demo = d[i];
      for (size_t k = 0; k < demo.streams.size(); ++k) {
        // Not a structured binding: clang 14 cannot capture one in a lambda.
        if (demo.streams[k].first != def.name) continue;
        TimeSeries& series = demo.streams[k].second;
        const std::string what = fmt::format("demonstration {}", demo.id);
        TimeSeries derived = AsInput(o->dataset, what, [&] {
          return OutOfMemoryIn(fmt::format("applying features to {}", what),
                               [&] { return pipeline.Apply(series); });
        });
        // Labels are on the primary stream's frames: follow a new time axis.
        if (k == 0 && !pipeline.keeps_time_axis()) {
          for (auto& [level, track] : demo.labels) track = Retimed(track, series, derived);
        }
        series = std::move(derived);
      }
      ProgressTo(context.reporter, "applying the pipeline", static_cast<int64_t>(i + 1), total);
      demos.push_back(std::move(demo));
    }
    std::vector<StreamDefinition> streams = d.streams();
    for (auto& s : streams) {
      if (s.name != def.name) continue;
      s.channels = pipeline.output_channels();
      s.rate_hz = pipeline.OutputRate(s.rate_hz);
    }
    const Dataset out(d.name(), std::move(streams), d.vocabularies(), std::move(demos));
    io::FolderTransaction folder = io::FolderTransaction::Begin(o->out);
    io::SaveDataset(out, folder.path());
    io::WriteFileAtomically(folder.PathOf("pipeline.json"), io::ReadInputFile(o->pipeline));
    folder.Commit();
    if (!context.quiet) {
      fmt::print("wrote {}: {} demonstrations, stream {} now {} channels ({} before)\n", o->out,
                 out.size(), def.name, pipeline.output_channels().size(),
                 pipeline.input_channels().size());
    }
  });
}

}  // namespace

void AddFeaturesCommands(CLI::App& app, Context& context) {
  CLI::App* features = app.add_subcommand(
      "features", "Fit preprocessing pipelines and derive feature streams from datasets");
  features->footer(R"(Examples:
  apprentice features fit examples/workbench --pipeline pipeline.json -o fitted.json
  apprentice features apply examples/workbench --pipeline fitted.json --out features/
Run 'apprentice features COMMAND --help' for a command's options and examples.)");
  AddFit(*features, context);
  AddApply(*features, context);
}

}  // namespace apprentice::cli
