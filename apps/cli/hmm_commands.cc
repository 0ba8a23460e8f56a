// SPDX-License-Identifier: Apache-2.0
// `apprentice hmm fit|select|score|decode|sample`.
//
// The commands are templates over the emission type, reached through
// models::AnyHmm (a read model, std::visit) or models::WithEmissionType (a kind
// named by --emission); they never name a kind otherwise.

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/hmm_file.h"
#include "apprentice/io/hmm_results.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/io/sequence_input.h"
#include "apprentice/io/sharded_input.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/models/online.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/distributed_start.h"
#include "apprentice/train/initialize.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/selection.h"
#include "apprentice/train/sharding.h"
#include "context.h"
#include "hmm_options.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;

// --- options shared by several commands ----------------------------------------

// A positive integer, or nullopt.
std::optional<int64_t> ParsePositive(std::string_view text) {
  int64_t value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < 1) return std::nullopt;
  return value;
}

}  // namespace

TopologyOption ParseTopology(const std::string& text) {
  if (text == "ergodic") return {};
  const std::string prefix = "left-right";
  if (text == prefix) return {.ergodic = false, .max_jump = 1};
  if (text.starts_with(prefix + ":")) {
    const auto jump = ParsePositive(std::string_view(text).substr(prefix.size() + 1));
    if (jump && *jump <= 1000000) return {.ergodic = false, .max_jump = static_cast<int>(*jump)};
  }
  throw InvalidArgument(
      fmt::format("--topology {}: expected ergodic, left-right or left-right:MAXJUMP (MAXJUMP an "
                  "integer in [1, 1000000])",
                  text));
}

namespace {

// --mask "1,1,0;0,1,1;1,0,1": rows separated by ';', entries by ','; each 0 or 1.
Eigen::MatrixXd ParseMask(const std::string& text) {
  if (text.empty()) return {};
  std::vector<std::vector<double>> rows;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(';', begin), text.size());
    std::vector<double> row;
    size_t at = begin;
    while (at <= end) {
      const size_t stop = std::min(text.find(',', at), end);
      const std::string_view entry = std::string_view(text).substr(at, stop - at);
      if (entry != "0" && entry != "1") {
        throw InvalidArgument(fmt::format(
            "--mask row {} entry {} is '{}', expected 0 or 1 (rows separated by ';', entries by "
            "',')",
            rows.size(), row.size(), entry));
      }
      row.push_back(entry == "1" ? 1.0 : 0.0);
      at = stop + 1;
    }
    rows.push_back(std::move(row));
    begin = end + 1;
  }
  Eigen::MatrixXd mask(static_cast<Eigen::Index>(rows.size()),
                       static_cast<Eigen::Index>(rows.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    if (rows[r].size() != rows.size()) {
      throw InvalidArgument(fmt::format("--mask row {} has {} entries, expected {} (a square mask)",
                                        r, rows[r].size(), rows.size()));
    }
    for (size_t c = 0; c < rows.size(); ++c) {
      mask(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
    }
  }
  return mask;
}

// --initial-states "0,2": states allowed to start.
std::vector<Eigen::Index> ParseInitialStates(const std::string& text) {
  std::vector<Eigen::Index> out;
  if (text.empty()) return out;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t stop = std::min(text.find(',', at), text.size());
    const std::string_view entry = std::string_view(text).substr(at, stop - at);
    int64_t value = -1;
    auto [end, ec] = std::from_chars(entry.data(), entry.data() + entry.size(), value);
    if (ec != std::errc() || end != entry.data() + entry.size() || value < 0) {
      throw InvalidArgument(fmt::format(
          "--initial-states entry '{}', expected a state number >= 0 (comma-separated)", entry));
    }
    out.push_back(static_cast<Eigen::Index>(value));
    at = stop + 1;
  }
  return out;
}

}  // namespace

// --states for select: "MIN..MAX" or "N".
std::pair<int64_t, int64_t> ParseStateRange(const std::string& text) {
  const size_t dots = text.find("..");
  std::optional<int64_t> lo, hi;
  if (dots == std::string::npos) {
    lo = hi = ParsePositive(text);
  } else {
    lo = ParsePositive(std::string_view(text).substr(0, dots));
    hi = ParsePositive(std::string_view(text).substr(dots + 2));
  }
  if (!lo || !hi || *lo > *hi || *hi > 100000) {
    throw InvalidArgument(fmt::format(
        "--states {}: expected MIN..MAX with integers 1 <= MIN <= MAX <= 100000 (or one count N)",
        text));
  }
  return {*lo, *hi};
}

namespace {

// --- input data -------------------------------------------------------------------

using Input = io::SequenceInput;

Input LoadInput(const std::string& path, const std::string& stream, Context& context) {
  return io::LoadSequenceInput(path, stream, context.reporter);
}

// The sequences of `in` as emission E reads them, and their storage.
template <class E>
struct Sequences {
  std::vector<std::vector<int32_t>> symbols;
  std::vector<models::SymbolMatrix> symbol_matrices;
  std::vector<typename E::Sequence> views;
  std::span<const typename E::Sequence> span() const { return views; }
};

// `communicator`: the processes of a sharded read (io::ReadRange), which
// check the overflow and the symbols together.
template <class E>
Sequences<E> ToSequences(const Input& in, Communicator* communicator = nullptr) {
  using Seq = typename E::Sequence;
  Sequences<E> out;
  if constexpr (std::is_same_v<Seq, ConstFramesView>) {
    // Maps are copy-constructible but not assignable (assignment copies data).
    out.views.reserve(in.views.size());
    for (const auto& v : in.views) out.views.push_back(v);
    // Values whose squares overflow are bad input at their file (issue 15).
    if (const auto o = train::FindOverflow(in.views, communicator)) {
      ThrowInputError(
          Location{.file = in.files[o->sequence], .line = o->frame + 2},
          fmt::format("sequence {}, frame {}, channel {} of {}: the sum of squares of the channel "
                      "overflows at {} (expected values a Gaussian can be fitted to, |x| well "
                      "below 1e153)",
                      in.ids[o->sequence], o->frame, o->channel + 1, in.described, o->value));
    }
  } else {
    // A value that is no symbol is bad input at its file, found by the rank
    // that read it: every rank throws the lowest rank's error (its lowest file).
    auto convert = [&] {
      if constexpr (std::is_same_v<Seq, std::span<const int32_t>>) {
        out.symbols = io::SymbolSequences(in);
        for (const auto& s : out.symbols) out.views.emplace_back(s);
      } else {
        static_assert(std::is_same_v<Seq, models::ConstSymbolsView>);
        out.symbol_matrices = io::SymbolMatrices(in);
        for (const auto& m : out.symbol_matrices)
          out.views.emplace_back(m.data(), m.rows(), m.cols());
      }
    };
    if (communicator != nullptr) {
      AgreeOnOutcome(*communicator, convert);
    } else {
      convert();
    }
  }
  return out;
}

// "17 dimensions", "4 symbols", "17 dimensions, 3 components".
template <class E>
std::string Describe(const E& e) {
  std::string s;
  if constexpr (requires { e.num_dimensions(); })
    s = fmt::format("{} dimensions", e.num_dimensions());
  if constexpr (requires { e.num_symbols(); }) s = fmt::format("{} symbols", e.num_symbols());
  if constexpr (requires { e.num_channels(); }) s = fmt::format("{} channels", e.num_channels());
  if constexpr (requires { e.num_classes(); }) s = fmt::format("{} classes", e.num_classes());
  if constexpr (requires { e.num_components(); })
    s += fmt::format(", {} components", e.num_components());
  return s;
}

// --- per-command settings -------------------------------------------------------------

struct TrainSettings {
  std::string data, stream, topology = "ergodic", emission = "gaussian-diag", output, json;
  std::string mask, initial_states;
  int iterations = 100;
  double tolerance = 1e-6;
  double variance_floor = 1e-3;
  uint64_t seed = 0;
  int restarts = 1;
};

struct FitSettings : TrainSettings {
  int states = 0;
};

struct SelectSettings : TrainSettings {
  std::string states, criterion = "bic";
};

struct ApplySettings {
  std::string data, model, stream, json, out;
};

struct SampleSettings {
  std::string model, out, stream = "signal", level = "state";
  int64_t sequences = 10, length = 0;
  uint64_t seed = 0;
  double rate = 100.0;
};

train::RestartOptions RestartOptionsFor(const TrainSettings& s, Eigen::Index components,
                                        Context& context) {
  const TopologyOption topology = ParseTopology(s.topology);
  train::RestartOptions o;
  o.restarts = s.restarts;
  o.start.topology = topology.ergodic ? train::Topology::kErgodic : train::Topology::kLeftToRight;
  o.start.max_jump = topology.max_jump;
  o.start.transition_mask = ParseMask(s.mask);
  o.start.initial_states = ParseInitialStates(s.initial_states);
  o.start.init = {.seed = s.seed, .variance_floor = s.variance_floor};
  o.start.components = components;
  o.training.max_iterations = s.iterations;
  o.training.tolerance = s.tolerance;
  o.training.emission.variance_floor = s.variance_floor;
  o.training.reporter = context.reporter;
  return o;
}

// Checks that a model of emission `e` reads the input's columns.
template <class E>
void CheckModelFits(const E& e, const Input& in, const std::string& model_path) {
  Eigen::Index expected = 0;
  std::string what;
  if constexpr (requires { e.num_dimensions(); }) {
    expected = e.num_dimensions(), what = "dimensions";
  } else if constexpr (requires { e.num_channels(); }) {
    expected = e.num_channels(), what = "channels";
  } else if constexpr (std::is_same_v<typename E::Sequence, ConstFramesView>) {
    // Frames of class posteriors (scaled-posterior): one column per class.
    expected = e.num_classes(), what = "class columns";
  } else {
    expected = 1, what = "symbol columns";
  }
  if (expected != in.columns) {
    ThrowInputError(
        Location{.file = model_path},
        fmt::format("model has {} {}, expected {} ({})", expected, what, in.columns, in.described));
  }
}

// --- the commands, generic over the emission ------------------------------------------------

// Distributed (mpirun -np N, docs/distributed.md): rank r reads only the
// files of its chunks (train/sharding.h), every kind's start is spread
// (train/distributed_start.h), and so are the E-steps' chunks
// (train::Expectation); rank 0 alone writes.
template <class E>
void RunFit(const FitSettings& s, Eigen::Index components, Context& context) {
  train::RestartOptions options = RestartOptionsFor(s, components, context);
  options.training.communicator = context.communicator;
  const io::ReadRange range = RankReadRange(context);
  Input in;
  int64_t frames = 0;  // Of every rank.
  if (range) {
    // A bad file is one rank's: every rank throws the lowest rank's error
    // (the lowest file, as one process reports it) before any other exchange.
    for (const std::string& part : GatherOrThrow(*context.communicator, [&] {
           in = io::LoadSequenceInput(s.data, s.stream, context.reporter, range);
           return fmt::format("{}", in.frames);
         })) {
      frames += std::stoll(part);
    }
  } else {
    in = LoadInput(s.data, s.stream, context);
    frames = in.frames;
  }
  const Sequences<E> seqs = ToSequences<E>(in, context.communicator);
  const train::RestartResult<E> r = train::FitWithRestarts<E>(seqs.span(), s.states, options);
  if (!context.writes()) return;
  io::WriteHmmModel(s.output, r.best.model, {},
                    CurrentProvenance(context.command_line, train::RecordedSeed<E>(options),
                                      omp_get_max_threads(), context.processes()));
  if (!context.quiet && s.json != "-") {
    fmt::print(
        "wrote {}: {} states, {}, {} updates, {}; log-likelihood {:.6g} ({:.6g} per frame)\n",
        s.output, s.states, Describe(r.best.model.emission()), r.best.updates,
        r.best.converged ? "converged" : "not converged", r.log_likelihood,
        frames > 0 ? r.log_likelihood / static_cast<double>(frames) : 0.0);
    if (s.restarts > 1) {
      std::string list;
      for (const auto& t : r.restarts)
        list += fmt::format("{}{:.6g}", list.empty() ? "" : ", ", t.final_log_likelihood);
      fmt::print("best of {} restarts: restart {} (final log-likelihoods: {})\n", s.restarts,
                 r.best_restart, list);
    }
    if (!r.best.states_without_data.empty()) {
      std::string list;
      for (auto st : r.best.states_without_data)
        list += fmt::format("{}{}", list.empty() ? "" : ", ", st);
      fmt::print("states without data in the last iteration (emissions kept): {}\n", list);
    }
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, io::HmmFitToJson(io::HmmFitRecordOf(r)));
}

template <class E>
void RunSelect(const SelectSettings& s, Eigen::Index components, Context& context) {
  const auto [lo, hi] = ParseStateRange(s.states);
  train::SelectionOptions options;
  options.fit = RestartOptionsFor(s, components, context);
  if (s.criterion == "bic") {
    options.criterion = train::Criterion::kBic;
  } else if (s.criterion == "aic") {
    options.criterion = train::Criterion::kAic;
  } else {
    throw InvalidArgument(fmt::format("--criterion {}: expected bic or aic", s.criterion));
  }
  const Input in = LoadInput(s.data, s.stream, context);
  const Sequences<E> seqs = ToSequences<E>(in);
  const train::SelectionResult<E> r = train::SelectStates<E>(seqs.span(), lo, hi, options);
  if (!s.output.empty()) {
    io::WriteHmmModel(s.output, r.models[r.best], {},
                      CurrentProvenance(context.command_line, train::RecordedSeed<E>(options.fit),
                                        omp_get_max_threads()));
  }
  if (s.json != "-") {
    std::vector<std::vector<std::string>> rows;
    for (size_t k = 0; k < r.rows.size(); ++k) {
      const auto& row = r.rows[k];
      rows.push_back({fmt::format("{}", row.states), fmt::format("{:.4f}", row.log_likelihood),
                      fmt::format("{}", row.parameters), fmt::format("{:.4f}", row.bic),
                      fmt::format("{:.4f}", row.aic), fmt::format("{}", row.updates),
                      row.converged ? "yes" : "no", k == r.best ? "*" : ""});
    }
    fmt::print("{}", FormatTable({"states", "log-likelihood", "parameters", "BIC", "AIC", "updates",
                                  "converged", "best"},
                                 rows));
    if (!context.quiet) {
      fmt::print("best: {} states (lowest {} over {} frames){}\n", r.rows[r.best].states,
                 s.criterion == "bic" ? "BIC" : "AIC", in.frames,
                 s.output.empty() ? "" : fmt::format("; wrote {}", s.output));
    }
  }
  if (!s.json.empty()) {
    WriteJsonOutput(
        s.json, io::HmmSelectionToJson(models::EmissionKindName(models::EmissionKindIndexOf<E>()),
                                       s.criterion, in.frames, r.rows, r.best));
  }
}

template <class E>
void RunScore(const ApplySettings& s, const Input& in, const models::Hmm<E>& hmm) {
  CheckModelFits(hmm.emission(), in, s.model);
  const Sequences<E> seqs = ToSequences<E>(in);
  std::vector<double> ll(seqs.views.size());
  for (size_t k = 0; k < ll.size(); ++k) {
    ll[k] = AsModelInput(s.model, [&] { return hmm.LogLikelihood(seqs.views[k]); });
  }
  double total = 0.0;
  for (double v : ll) total += v;
  const auto per_frame = [](double v, int64_t frames) {
    return fmt::format("{:.4f}", frames > 0 ? v / static_cast<double>(frames) : 0.0);
  };
  if (s.json != "-") {
    std::vector<std::vector<std::string>> rows;
    for (size_t k = 0; k < ll.size(); ++k) {
      const int64_t frames = in.views[k].rows();
      rows.push_back({in.ids[k], fmt::format("{}", frames), fmt::format("{:.4f}", ll[k]),
                      per_frame(ll[k], frames)});
    }
    rows.push_back({"total", fmt::format("{}", in.frames), fmt::format("{:.4f}", total),
                    per_frame(total, in.frames)});
    fmt::print("{}", FormatTable({"demonstration", "frames", "log-likelihood", "per frame"}, rows));
  }
  if (!s.json.empty()) {
    std::vector<Eigen::Index> frames;
    for (const auto& v : in.views) frames.push_back(v.rows());
    WriteJsonOutput(s.json, io::HmmScoresToJson(in.ids, frames, ll, total));
  }
}

template <class E>
void RunDecode(const ApplySettings& s, const Input& in, const models::Hmm<E>& hmm,
               std::vector<std::string> names, Context& context) {
  CheckModelFits(hmm.emission(), in, s.model);
  const Sequences<E> seqs = ToSequences<E>(in);
  if (names.empty()) {
    for (Eigen::Index i = 0; i < hmm.num_states(); ++i) names.push_back(fmt::format("s{}", i));
  }
  const LabelVocabulary vocabulary(names);
  // --out may already hold files: the new ones are moved in at the end.
  io::FolderTransaction folder = io::FolderTransaction::Begin(
      s.out, {.existing = io::ExistingFolder::kMerge, .content = "label files"});
  const fs::path out(folder.path());
  for (size_t k = 0; k < seqs.views.size(); ++k) {
    models::ViterbiPath path = AsModelInput(s.model, [&] { return hmm.Decode(seqs.views[k]); });
    if (static_cast<Eigen::Index>(path.states.size()) != in.views[k].rows()) {
      ThrowInputError(
          Location{.file = s.model},
          fmt::format("demonstration {} has no possible state path under the model", in.ids[k]));
    }
    const Segments segments = Segments::FromTrack(LabelTrack(std::move(path.states)));
    const fs::path target = out / (in.ids[k] + ".states.labels.csv");
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw IoError(
          fmt::format("cannot create folder {}: {}", target.parent_path().string(), ec.message()));
    }
    io::WriteFileAtomically(target.string(), io::FormatLabelCsv(segments, vocabulary));
  }
  folder.Commit();
  if (!context.quiet) fmt::print("wrote {} state label files to {}\n", seqs.views.size(), s.out);
}

// Whether models::Sample draws from Hmm<E> (hmm sample accepts exactly these kinds).
template <class E>
constexpr bool kSampleable = requires(const models::Hmm<E>& h) {
  models::Sample(h, 1, 0);
};

template <class E>
void RunSample(const SampleSettings& s, const models::Hmm<E>& model, std::vector<std::string> names,
               Context& context) {
  if (names.empty()) {
    for (Eigen::Index i = 0; i < model.num_states(); ++i) names.push_back(fmt::format("s{}", i));
  }
  // The written columns: one per dimension, or the symbol of each channel (one
  // for categorical), as `hmm fit|score` read them back.
  Eigen::Index columns = 1;
  if constexpr (requires { model.emission().num_dimensions(); }) {
    columns = model.emission().num_dimensions();
  } else if constexpr (requires { model.emission().num_channels(); }) {
    columns = model.emission().num_channels();
  }
  std::vector<Channel> channels;
  for (Eigen::Index d = 0; d < columns; ++d)
    channels.push_back({.name = fmt::format("x{}", d), .unit = ""});
  const int width = static_cast<int>(fmt::format("{}", s.sequences - 1).size());
  std::vector<Demonstration> demos;
  int64_t frames = 0;
  for (int64_t k = 0; k < s.sequences; ++k) {
    models::SampledSequence q =
        models::Sample(model, s.length, train::RestartSeed(s.seed, static_cast<int>(k)));
    frames += static_cast<int64_t>(q.states.size());
    Demonstration d;
    d.id = fmt::format("seq{:0{}}", k, width);
    d.streams.emplace_back(s.stream, TimeSeries::WithRate(std::move(q.frames), channels, s.rate));
    d.labels.emplace(s.level, LabelTrack(std::move(q.states)));
    demos.push_back(std::move(d));
  }
  const Dataset dataset(
      "sampled", {StreamDefinition{.name = s.stream, .channels = channels, .rate_hz = s.rate}},
      {{s.level, LabelVocabulary(names)}}, std::move(demos));
  io::FolderTransaction folder = io::FolderTransaction::Begin(s.out);
  io::SaveDataset(dataset, folder.path());
  folder.Commit();
  if (!context.quiet) {
    fmt::print("wrote {} sequences ({} frames) with their true states to {}\n", s.sequences, frames,
               s.out);
  }
}

// --- the emission kinds ---------------------------------------------------------------------

// The kinds --emission names, in the order messages list them; a mixture
// (an emission with components) is written NAME:K.
constexpr std::string_view kEmissionKinds[] = {
    "gaussian-diag",       "gmm-diag", "categorical",
    "gaussian-full",       "gmm-full", "product-categorical",
    "classifier-posterior"};

template <class E>
constexpr bool kTakesComponents = requires(const E& e) {
  e.num_components();
};

// Calls f(std::type_identity<E>{}) for the kind named `name` (one of kEmissionKinds).
template <class F>
decltype(auto) WithKind(std::string_view name, F&& f) {
  return models::WithEmissionType(*models::EmissionKindIndex(name), std::forward<F>(f));
}

// The same for the kinds 'hmm fit' and 'hmm select' train from unlabelled
// frames: a scaled-posterior emission is built from labelled frames only
// (hhmm fit, eval --method hhmm-svm), so kEmissionKinds does not name it and
// its training templates are not instantiated.
template <class F>
void WithTrainableKind(std::string_view name, F&& f) {
  WithKind(name, [&]<class E>(std::type_identity<E> kind) {
    if constexpr (std::is_same_v<E, models::ScaledPosteriorEmission>) {
      throw InvalidArgument(
          fmt::format("--emission {}: not trainable from unlabelled frames", name));
    } else {
      f(kind);
    }
  });
}

bool TakesComponents(std::string_view name) {
  return WithKind(name, []<class E>(std::type_identity<E>) { return kTakesComponents<E>; });
}

std::string TrainableNames() {
  std::string names;
  for (const auto name : kEmissionKinds) {
    names +=
        fmt::format("{}{}{}", names.empty() ? "" : ", ", name, TakesComponents(name) ? ":K" : "");
  }
  return names;
}

// The kinds `hmm sample` draws from, as model files name them.
std::string SampleableNames() {
  std::string names;
  for (const auto name : kEmissionKinds) {
    const bool sampleable =
        WithKind(name, []<class E>(std::type_identity<E>) { return kSampleable<E>; });
    if (sampleable) names += fmt::format("{}{}", names.empty() ? "" : ", ", name);
  }
  return names;
}

// --emission NAME or NAME:K -> the kind and K (0 when the kind takes none).
std::pair<std::string_view, Eigen::Index> ParseEmission(const std::string& text) {
  const size_t colon = text.find(':');
  const std::string name = text.substr(0, colon);
  for (const auto kind : kEmissionKinds) {
    if (kind != name) continue;
    if (!TakesComponents(kind)) {
      if (colon == std::string::npos) return {kind, 0};
      throw InvalidArgument(
          fmt::format("--emission {}: {} takes no component count, expected {}", text, name, name));
    }
    const auto components = colon == std::string::npos
                                ? std::nullopt
                                : ParsePositive(std::string_view(text).substr(colon + 1));
    if (!components || *components > 10000) {
      throw InvalidArgument(fmt::format(
          "--emission {}: expected {}:K with K the Gaussians per state (an integer in [1, 10000])",
          text, name));
    }
    return {kind, *components};
  }
  throw InvalidArgument(
      fmt::format("--emission {}: unknown emission, expected one of: {}", text, TrainableNames()));
}

// A read model file's engine model, after the input it is applied to (so an
// input error is reported first, as the commands always have).
struct AppliedModel {
  io::HmmModelFile file;
  Input in;
  models::AnyHmm hmm;
};

AppliedModel LoadApplied(const ApplySettings& s, Context& context) {
  io::HmmModelFile file = io::ReadHmmModel(s.model);
  Input in = LoadInput(s.data, s.stream, context);
  models::AnyHmm hmm = io::EngineHmm(file, s.model);
  return {std::move(file), std::move(in), std::move(hmm)};
}

// --- option registration ------------------------------------------------------------------

constexpr std::string_view kInputHelp =
    "Dataset folder (with dataset.json), folder of CSV files, or one CSV file";

constexpr std::string_view kInputFooter =
    R"(Input: a dataset folder (one sequence per demonstration: its primary stream, or --stream
NAME), a folder of CSV files without dataset.json (one sequence per *.csv / *.csv.gz file in
sorted name order, not *.labels.csv; every file with the same columns) or one CSV file. A
first column named time is not a value. Categorical and classifier-posterior data: one
column of whole numbers (symbols or classes 0, 1, ...; empty or nan = missing);
product-categorical data: one such column per channel.)";

void AddTrainingOptions(CLI::App* app, TrainSettings& o) {
  app->add_option("DATA", o.data, std::string(kInputHelp))->required();
  app->add_option("--topology", o.topology, "ergodic, left-right or left-right:MAXJUMP")
      ->capture_default_str();
  app->add_option("--mask", o.mask,
                  "Allowed transitions on top of the topology, N x N of 0/1: rows separated by "
                  "';', entries by ',' (e.g. '1,1,0;0,1,1;1,0,1'); zeros stay zero in training");
  app->add_option("--initial-states", o.initial_states,
                  "States allowed to start, comma-separated (e.g. '0,2'); default: the "
                  "topology's");
  app->add_option("--emission", o.emission,
                  "gaussian-diag, gaussian-full, gmm-diag:K / gmm-full:K (K diagonal or "
                  "full-covariance Gaussians per state), categorical, product-categorical (one "
                  "symbol channel per column) or classifier-posterior (one column of classifier "
                  "output classes; the confusion is trained)")
      ->capture_default_str();
  app->add_option("--restarts", o.restarts,
                  "Starts to train from (per state count); the best final log-likelihood wins")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app->add_option("--stream", o.stream, "Stream to train on (dataset folders; default: primary)");
  app->add_option("--iterations", o.iterations, "Parameter updates at most")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app->add_option("--tolerance", o.tolerance,
                  "Relative log-likelihood gain to stop at (< 0: never stop early)")
      ->capture_default_str();
  app->add_option("--variance-floor", o.variance_floor,
                  "Smallest variance of any state and dimension")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--seed", o.seed, "Seed of k-means++ and of restarts >= 1")
      ->capture_default_str();
}

void AddFit(CLI::App& hmm, Context& context) {
  auto o = std::make_shared<FitSettings>();
  CLI::App* fit = hmm.add_subcommand("fit", "Train an HMM on sequences (Baum-Welch, restarts)");
  fit->footer(std::string(kInputFooter) + R"(

Start models: ergodic = uniform start, stay 0.5, emissions from k-means (k-means++
seeded with --seed); left-right[:MAXJUMP] = start in state 0, stay 0.9, jumps of up to
MAXJUMP (default 1) states forward, emissions from cutting every sequence into N equal
parts. Mixtures (gmm-diag:K) split every state's frames by k-means++ into K Gaussians;
full covariances (gaussian-full, gmm-full:K) start from the diagonal start's variances.
Categorical emissions start from the segment's symbol counts plus one; product-categorical
ones the same per channel (symbols per channel: its largest + 1); classifier-posterior
ones from the class counts, as a trainable confusion matrix (states x classes; a fixed one
would never learn). With --restarts R, restart 0 is that start and restarts 1..R-1 use
seeds derived from --seed (jittered segmentations for left-right; for ergodic symbol
emissions also seeded factors on the counts); the model with the best final
log-likelihood is written (ties: the lowest restart). Training stops after --iterations
updates or when an update gains less than --tolerance relative log-likelihood. The model
file is identical for any --threads.

Examples:
  apprentice hmm fit examples/workbench --states 3 --topology left-right -o model.json
  apprentice hmm fit examples/workbench --states 5 --seed 7 --restarts 4 -o m.json --json trace.json
  apprentice hmm fit data/ --states 8 --topology left-right:2 --stream glove -o m.json -q
  apprentice hmm fit walk.csv --states 4 --emission gmm-diag:2 -o walk.json
  apprentice hmm fit symbols/ --states 3 --emission categorical -o sym.json
  apprentice hmm fit fingers/ --states 3 --emission product-categorical -o fingers.json
  apprentice hmm fit svm-output/ --states 3 --topology left-right --emission classifier-posterior -o c.json)");
  AddTrainingOptions(fit, *o);
  fit->add_option("--states", o->states, "Number of hidden states")
      ->required()
      ->check(CLI::Range(1, 100000));
  fit->add_option("-o,--output", o->output, "Model file to write")->required();
  fit->add_option("--json", o->json,
                  "Also write the training trace as JSON to FILE ('-' = stdout only)");
  fit->callback([&context, o] {
    RefuseInputsAsOutputs({{"-o", o->output}, {"--json", o->json}}, InputFiles(o->data));
    const auto [kind, components] = ParseEmission(o->emission);
    RunOnEveryRank(context, [&, kind = kind, components = components] {
      WithTrainableKind(
          kind, [&]<class E>(std::type_identity<E>) { RunFit<E>(*o, components, context); });
    });
  });
}

void AddSelect(CLI::App& hmm, Context& context) {
  auto o = std::make_shared<SelectSettings>();
  CLI::App* select = hmm.add_subcommand(
      "select", "Choose the number of states by BIC or AIC (fits every count in a range)");
  select->footer(std::string(kInputFooter) + R"(

Fits one model per state count in --states MIN..MAX (seed 002 §3.2: 1..20), each as
'hmm fit' does (same start models, --restarts per count), the counts in parallel; every
model is identical for any --threads. Prints per count the final log-likelihood L, the free
parameters k, BIC = -2 log L + k log(frames), AIC = -2 log L + 2k, the updates and whether
training converged, and marks the lowest --criterion (ties: fewer states). -o writes that
model.

Examples:
  apprentice hmm select examples/workbench --states 1..8 --topology left-right -o best.json
  apprentice hmm select data/ --states 1..20 --restarts 3 --criterion aic --json sel.json
  apprentice hmm select symbols/ --states 2..6 --emission categorical --json - | jq .best_states
  apprentice hmm select fingers/ --states 1..6 --emission product-categorical --restarts 3)");
  AddTrainingOptions(select, *o);
  select->add_option("--states", o->states, "State counts to try: MIN..MAX, or N")->required();
  select->add_option("--criterion", o->criterion, "bic or aic: which score picks the best")
      ->capture_default_str();
  select->add_option("-o,--output", o->output, "Write the best model to FILE");
  select->add_option("--json", o->json, "Also write the table as JSON to FILE ('-' = stdout only)");
  select->callback([&context, o] {
    RefuseInputsAsOutputs({{"-o", o->output}, {"--json", o->json}}, InputFiles(o->data));
    const auto [kind, components] = ParseEmission(o->emission);
    WithTrainableKind(kind, [&, components = components]<class E>(std::type_identity<E>) {
      RunSelect<E>(*o, components, context);
    });
  });
}

void AddScore(CLI::App& hmm, Context& context) {
  auto o = std::make_shared<ApplySettings>();
  CLI::App* score = hmm.add_subcommand("score", "Log-likelihood of each sequence under an HMM");
  score->footer(std::string(kInputFooter) + R"(

Prints, per sequence, the forward log-likelihood log p(x | model) and the value per
frame, then the total. The model's dimensions (or symbol columns, or the classes of a
scaled-posterior model, one posterior column each) must equal the input's columns (exit
code 3 otherwise). Any emission kind a model file holds can be scored.

Examples:
  apprentice hmm score examples/workbench --model model.json
  apprentice hmm score data/ --model model.json --stream glove --json scores.json
  apprentice hmm score recording.csv --model model.json --json - | jq .total_log_likelihood)");
  score->add_option("DATA", o->data, std::string(kInputHelp))->required();
  score->add_option("--model", o->model, "HMM model file (from 'hmm fit')")->required();
  score->add_option("--stream", o->stream, "Stream to score (dataset folders; default: primary)");
  score->add_option("--json", o->json, "Also write the scores as JSON to FILE ('-' = stdout only)");
  score->callback([&context, o] {
    std::vector<std::string> inputs = InputFiles(o->data);
    inputs.push_back(o->model);
    RefuseInputsAsOutputs({{"--json", o->json}}, inputs);
    const AppliedModel m = LoadApplied(*o, context);
    std::visit([&](const auto& model) { RunScore(*o, m.in, model); }, m.hmm);
  });
}

void AddDecode(CLI::App& hmm, Context& context) {
  auto o = std::make_shared<ApplySettings>();
  CLI::App* decode =
      hmm.add_subcommand("decode", "Most probable state path of each sequence (Viterbi)");
  decode->footer(std::string(kInputFooter) + R"(

Writes one segment label file per sequence, OUT/<id>.states.labels.csv, in frames (header
start,end,label; end exclusive); <id> is the demonstration id or the CSV file's name
without .csv. Labels are the model's state names, or s0, s1, ... OUT must not be the input
folder or lie inside it.

Examples:
  apprentice hmm decode examples/workbench --model model.json --out decoded/
  apprentice hmm decode data/ --model model.json --stream glove --out runs/states
  apprentice hmm decode recording.csv --model model.json --out decoded/)");
  decode->add_option("DATA", o->data, std::string(kInputHelp))->required();
  decode->add_option("--model", o->model, "HMM model file (from 'hmm fit')")->required();
  decode->add_option("--out", o->out, "Folder for the label files (created if needed)")->required();
  decode->add_option("--stream", o->stream, "Stream to decode (dataset folders; default: primary)");
  decode->callback([&context, o] {
    std::error_code ec;
    if (fs::is_directory(o->data, ec) && IsInside(o->out, o->data)) {
      throw InvalidArgument(fmt::format(
          "--out {}: inside the input folder {}, expected a folder outside it (decoding never "
          "writes into its input)",
          o->out, o->data));
    }
    std::vector<std::string> inputs = InputFiles(o->data);
    inputs.push_back(o->model);
    RefuseInputsAsOutputs({{"--out", o->out}}, inputs);
    const AppliedModel m = LoadApplied(*o, context);
    std::visit(
        [&](const auto& model) { RunDecode(*o, m.in, model, m.file.hmm.state_names, context); },
        m.hmm);
  });
}

void AddSample(CLI::App& hmm, Context& context) {
  auto o = std::make_shared<SampleSettings>();
  CLI::App* sample = hmm.add_subcommand(
      "sample", "Draw a dataset of sequences (and their true states) from an HMM");
  sample->footer(
      R"(Writes a dataset folder OUT (which must be new or empty): one CSV per sequence,
<id>.<stream>.csv with channels x0, x1, ... at --rate Hz, the true state path as a label
file <id>.<level>.labels.csv (labels: the model's state names, or s0, s1, ...), and
dataset.json. 'hmm fit', 'hmm score' and 'dataset check' read it back. Sequence k
(id seqK, zero-padded) is drawn with seed RestartSeed(--seed, k) (SplitMix64 mixing; k = 0
uses --seed itself), so the files are byte-identical for a seed. With exit probabilities in
the model a sequence ends when the chain exits: --length is then a maximum.

Emissions: gaussian-diag, gaussian-full, gmm-diag and gmm-full write one channel per
dimension; categorical writes one channel x0 holding the drawn symbol (0, 1, ...),
product-categorical one symbol channel per emission channel, as 'hmm fit' (--emission
categorical or product-categorical) and 'hmm score' read them. classifier-posterior and
scaled-posterior models cannot be sampled (exit code 3).

Examples:
  apprentice hmm sample model.json --sequences 20 --length 200 --seed 1 --out sampled/
  apprentice hmm sample model.json --length 500 --rate 30 --out sim/ && apprentice dataset check sim/
  apprentice hmm sample categorical.json --sequences 5 --length 300 --seed 2 --out symbols/)");
  sample
      ->add_option("MODEL", o->model,
                   "HMM model file with one of these emissions: " + SampleableNames())
      ->required();
  sample->add_option("--sequences", o->sequences, "Sequences to draw")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000}))
      ->capture_default_str();
  sample->add_option("--length", o->length, "Frames per sequence (a maximum with exits)")
      ->required()
      ->check(CLI::Range(int64_t{1}, int64_t{100000000}));
  sample->add_option("--seed", o->seed, "Seed of the draws")->capture_default_str();
  sample->add_option("--out", o->out, "Dataset folder to write (new or empty)")->required();
  sample->add_option("--rate", o->rate, "Sample rate of the written stream, Hz")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sample->add_option("--stream", o->stream, "Name of the written stream")->capture_default_str();
  sample->add_option("--level", o->level, "Label level of the true states")->capture_default_str();
  sample->callback([&context, o] {
    RefuseInputsAsOutputs({{"--out", o->out}}, {o->model});
    std::error_code ec;
    if (fs::exists(o->out, ec) && !(fs::is_directory(o->out, ec) && fs::is_empty(o->out, ec))) {
      throw InvalidArgument(fmt::format(
          "--out {}: exists and is not an empty folder, expected a new or empty folder", o->out));
    }
    const io::HmmModelFile file = io::ReadHmmModel(o->model);
    std::visit(
        [&]<class E>(const models::Hmm<E>& model) {
          if constexpr (kSampleable<E>) {
            RunSample(*o, model, file.hmm.state_names, context);
          } else {
            ThrowInputError(
                Location{.file = o->model},
                fmt::format("emission {}, expected one of: {} (the emissions hmm "
                            "sample draws from)",
                            models::EmissionTypeName(file.hmm.emission), SampleableNames()));
          }
        },
        io::EngineHmm(file, o->model));
  });
}

}  // namespace

void AddHmmCommands(CLI::App& app, Context& context) {
  CLI::App* hmm = app.add_subcommand(
      "hmm", "Train hidden Markov models, select state counts, score, decode and sample");
  hmm->footer(R"(Examples:
  apprentice hmm fit examples/workbench --states 3 --topology left-right -o model.json
  apprentice hmm select examples/workbench --states 1..8 --topology left-right -o best.json
  apprentice hmm score examples/workbench --model model.json
  apprentice hmm decode examples/workbench --model model.json --out decoded/
  apprentice hmm sample model.json --sequences 20 --length 200 --out sampled/
Run 'apprentice hmm COMMAND --help' for a command's options and examples.)");
  AddFit(*hmm, context);
  AddSelect(*hmm, context);
  AddScore(*hmm, context);
  AddDecode(*hmm, context);
  AddSample(*hmm, context);
}

}  // namespace apprentice::cli
