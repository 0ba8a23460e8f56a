// SPDX-License-Identifier: Apache-2.0
// Two-level recognition with the HHMM of seed 000: structure from labels,
// estimation, EM, decoding to both levels. Design notes: docs/hhmm.md.
#include "apprentice/recognition/hhmm_recognizer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/chunk_exchange.h"
#include "apprentice/core/error.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm_description.h"
#include "apprentice/train/distributed_start.h"
#include "apprentice/train/hhmm_training.h"
#include "apprentice/train/initialize.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/sharding.h"

#include "action_grammar.h"

namespace apprentice::recognition {

namespace {

// Start chain of a primitive of N > 1 production states (as the HMM
// network's submodels, segmentation_methods.h): self-loop kStay, one step
// forward, a small exit from inner states so a run shorter than the chain
// stays possible, and the last state leaves with 1 - kStay.
constexpr double kStay = 0.9;
constexpr double kInnerExit = 0.01;
// Largest symbol the discrete kinds read from a frame (a symbol count beyond
// it would be an emission table of more than 2^24 columns).
constexpr double kMaxSymbol = (1 << 24) - 1;

models::StateChain PrimitiveChain(int states) {
  if (states == 1) return models::SingleStatePrimitiveChain();
  const Eigen::Index n = states;
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  initial(0) = 1.0;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd exit = Eigen::VectorXd::Zero(n);
  for (Eigen::Index q = 0; q < n; ++q) {
    a(q, q) = kStay;
    if (q + 1 < n) {
      a(q, q + 1) = 1.0 - kStay - kInnerExit;
      exit(q) = kInnerExit;
    } else {
      exit(q) = 1.0 - kStay;
    }
  }
  return models::StateChain(std::move(initial), std::move(a), std::move(exit));
}

// --- observations: one trial's frames in the form the emission kind reads ---

// The symbols of `frames` (whole numbers >= 0, NaN = missing): trial `trial`
// is named in errors.
models::SymbolMatrix SymbolsOf(ConstFramesView frames, size_t trial) {
  models::SymbolMatrix out(frames.rows(), frames.cols());
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    for (Eigen::Index c = 0; c < frames.cols(); ++c) {
      const double v = frames(t, c);
      if (std::isnan(v)) {
        out(t, c) = -1;
      } else if (v >= 0 && v <= kMaxSymbol && v == std::floor(v)) {
        out(t, c) = static_cast<int32_t>(v);
      } else {
        throw InvalidArgument(fmt::format(
            "trial {} frame {} column {} is {}, expected a symbol (a whole number in [0, {}]) or "
            "NaN (missing)",
            trial, t, c, v, static_cast<int64_t>(kMaxSymbol)));
      }
    }
  }
  return out;
}

template <class E>
class Observed {
 public:
  using Sequence = typename E::Sequence;
  static constexpr bool kFrames = std::is_same_v<Sequence, ConstFramesView>;
  static constexpr bool kChannels = std::is_same_v<Sequence, models::ConstSymbolsView>;

  Observed(ConstFramesView frames, size_t trial) : frames_(frames) {
    if constexpr (!kFrames) {
      symbols_ = SymbolsOf(frames, trial);
      if (!kChannels && frames.cols() != 1) {
        throw InvalidArgument(
            fmt::format("trial {} has {} columns, expected 1 (one symbol per frame for {})", trial,
                        frames.cols(), models::EmissionKindName(models::EmissionKindIndexOf<E>())));
      }
    }
  }
  Sequence Slice(int64_t start, int64_t length) const {
    if constexpr (kFrames) {
      return ConstFramesView(frames_.data() + start * frames_.cols(), length, frames_.cols());
    } else if constexpr (kChannels) {
      return models::ConstSymbolsView(symbols_.data() + start * symbols_.cols(), length,
                                      symbols_.cols());
    } else {
      return Sequence(symbols_.data() + start, static_cast<size_t>(length));
    }
  }
  Sequence All() const { return Slice(0, frames_.rows()); }
  const models::SymbolMatrix& symbols() const { return symbols_; }
  ConstFramesView frames() const { return frames_; }

 private:
  ConstFramesView frames_;
  models::SymbolMatrix symbols_;
};

// --- the layout ------------------------------------------------------------

void CheckTracks(std::span<const LabelTrack> primitives, std::span<const LabelTrack> activities,
                 const LabelVocabulary& primitive_vocabulary,
                 const LabelVocabulary& activity_vocabulary) {
  if (primitives.size() != activities.size()) {
    throw InvalidArgument(
        fmt::format("{} primitive tracks and {} activity tracks, expected one "
                    "of each per trial",
                    primitives.size(), activities.size()));
  }
  for (size_t i = 0; i < primitives.size(); ++i) {
    if (primitives[i].num_frames() != activities[i].num_frames()) {
      throw InvalidArgument(
          fmt::format("trial {}: {} primitive labels and {} activity labels, "
                      "expected one of each per frame",
                      i, primitives[i].num_frames(), activities[i].num_frames()));
    }
    primitives[i].CheckIds(primitive_vocabulary.size());
    activities[i].CheckIds(activity_vocabulary.size());
  }
}

}  // namespace

HhmmEmissionSpec ParseHhmmEmission(const std::string& text) {
  const size_t colon = text.find(':');
  const std::string name = text.substr(0, colon);
  const auto kind = models::EmissionKindIndex(name);
  const bool mixture = name == "gmm-diag" || name == "gmm-full";
  if (kind && !mixture && colon == std::string::npos) return {*kind, 0};
  if (kind && mixture && colon != std::string::npos) {
    int64_t k = 0;
    const char* begin = text.data() + colon + 1;
    const char* end = text.data() + text.size();
    auto [at, ec] = std::from_chars(begin, end, k);
    if (ec == std::errc() && at == end && k >= 1 && k <= 1000) {
      return {*kind, static_cast<Eigen::Index>(k)};
    }
  }
  throw InvalidArgument(fmt::format(
      "emission \"{}\", expected gaussian-diag, gaussian-full, gmm-diag:K or gmm-full:K (K "
      "Gaussians per state, 1 to 1000), categorical, product-categorical, classifier-posterior "
      "or scaled-posterior",
      text));
}

namespace {
// A whole number in [1, 1000] spelled exactly (no sign, no spaces).
std::optional<int> StateCount(std::string_view text) {
  int n = 0;
  const auto [at, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || at != text.data() + text.size() || n < 1 || n > 1000) {
    return std::nullopt;
  }
  return n;
}
}  // namespace

void ParsePrimitiveStates(const std::string& text, HhmmLayoutOptions& layout) {
  const std::string_view t(text);
  std::optional<int> n;
  bool fitted = false;
  if (t == "fitted") {
    fitted = true;
    n = 30;
  } else if (t.starts_with("fitted:")) {
    fitted = true;
    n = StateCount(t.substr(7));
  } else {
    n = StateCount(t);
  }
  if (!n) {
    throw InvalidArgument(fmt::format(
        "primitive states {}, expected N (1 to 1000 production states per primitive), fitted "
        "(chain lengths from the training runs, at most 30) or fitted:N (at most N)",
        QuoteFound(text)));
  }
  layout.primitive_states = *n;
  layout.fitted_states = fitted;
}

std::string PrimitiveStatesName(const HhmmLayoutOptions& layout) {
  return layout.fitted_states ? fmt::format("fitted:{}", layout.primitive_states)
                              : std::to_string(layout.primitive_states);
}

std::string HhmmEmissionName(const HhmmEmissionSpec& spec) {
  const std::string name(models::kEmissionKindNames.at(spec.kind));
  return spec.components > 0 ? fmt::format("{}:{}", name, spec.components) : name;
}

HhmmLayoutOptions ParseSharedPrimitives(const std::string& text) {
  HhmmLayoutOptions layout;
  if (text == "auto") return layout;
  layout.auto_shared = false;
  if (text == "none") return layout;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t stop = std::min(text.find(',', at), text.size());
    std::string name = text.substr(at, stop - at);
    if (name.empty()) {
      throw InvalidArgument(fmt::format(
          "shared primitives {}: an empty name, expected auto, none or labels separated by ','",
          QuoteFound(text)));
    }
    layout.shared.push_back(std::move(name));
    at = stop + 1;
  }
  return layout;
}

namespace {

// seen[a][l]: the frames labelled (l, a) of trials [begin, end), after
// checking every trial's tracks.
using SeenCounts = std::vector<std::vector<int64_t>>;
SeenCounts SeenOf(std::span<const LabelTrack> primitives, std::span<const LabelTrack> activities,
                  const LabelVocabulary& primitive_vocabulary,
                  const LabelVocabulary& activity_vocabulary, size_t begin = 0,
                  size_t end = std::numeric_limits<size_t>::max()) {
  CheckTracks(primitives, activities, primitive_vocabulary, activity_vocabulary);
  const auto num_l = static_cast<size_t>(primitive_vocabulary.size());
  const auto num_t = static_cast<size_t>(activity_vocabulary.size());
  SeenCounts seen(num_t, std::vector<int64_t>(num_l, 0));
  for (size_t i = begin; i < std::min(end, primitives.size()); ++i) {
    for (int64_t t = 0; t < primitives[i].num_frames(); ++t) {
      const int32_t l = primitives[i][t];
      const int32_t a = activities[i][t];
      if (l != kUnlabelled && a != kUnlabelled)
        ++seen[static_cast<size_t>(a)][static_cast<size_t>(l)];
    }
  }
  return seen;
}

// The layout of the frame counts `seen` (SeenOf, of every trial).
HhmmLayout LayoutOfSeen(const SeenCounts& seen, const LabelVocabulary& primitive_vocabulary,
                        const LabelVocabulary& activity_vocabulary,
                        const HhmmLayoutOptions& options) {
  if (options.primitive_states < 1 || options.primitive_states > 1000) {
    throw InvalidArgument(
        fmt::format("{} primitive states, expected 1 to 1000", options.primitive_states));
  }
  const auto num_l = static_cast<size_t>(primitive_vocabulary.size());
  const auto num_t = static_cast<size_t>(activity_vocabulary.size());
  HhmmLayout out;
  std::vector<int32_t> activity_of(num_t, -1);  // T label -> activity
  std::vector<std::optional<int32_t>> free_label(num_t);
  for (size_t a = 0; a < num_t; ++a) {
    bool any = false;
    for (size_t l = 0; l < num_l; ++l) any = any || seen[a][l] > 0;
    if (!any) continue;
    activity_of[a] = static_cast<int32_t>(out.activity_names.size());
    const std::string& name = activity_vocabulary.Name(static_cast<int32_t>(a));
    out.activity_names.push_back(name);
    free_label[a] = primitive_vocabulary.Find(name);
    if (free_label[a]) {
      for (size_t l = 0; l < num_l; ++l) {
        if (seen[a][l] > 0 && static_cast<int32_t>(l) != *free_label[a]) {
          throw InvalidArgument(fmt::format(
              "activity \"{}\" is named like a primitive, so it is a free primitive (seed 000 "
              "section 5), but {} of its frames carry primitive \"{}\", expected only \"{}\"",
              name, seen[a][l], primitive_vocabulary.Name(static_cast<int32_t>(l)), name));
        }
      }
    }
    out.free.push_back(free_label[a].has_value());
  }
  if (out.activity_names.empty()) {
    throw InvalidArgument("no frame is labelled at both levels, expected at least one");
  }
  // Parents of each L label, and which labels are shared.
  std::vector<int64_t> parents(num_l, 0);
  for (size_t a = 0; a < num_t; ++a) {
    for (size_t l = 0; l < num_l; ++l) parents[l] += seen[a][l] > 0 ? 1 : 0;
  }
  std::vector<bool> shared(num_l, false);
  if (options.auto_shared) {
    for (size_t l = 0; l < num_l; ++l) shared[l] = parents[l] >= 2;
  } else {
    for (const std::string& name : options.shared) {
      const auto l = primitive_vocabulary.Find(name);
      if (!l) {
        throw InvalidArgument(
            fmt::format("shared primitive \"{}\" is no label of the primitive "
                        "level, expected one of its labels",
                        name));
      }
      shared[static_cast<size_t>(*l)] = true;
    }
  }
  // Primitives in L order; a label not shared gets one primitive per parent
  // ("G3@Suturing" when it has several; a free primitive keeps its own name).
  out.slots.resize(out.activity_names.size());
  for (size_t l = 0; l < num_l; ++l) {
    if (parents[l] == 0) continue;
    const std::string& label = primitive_vocabulary.Name(static_cast<int32_t>(l));
    std::optional<int32_t> one;
    for (size_t a = 0; a < num_t; ++a) {
      if (seen[a][l] == 0) continue;
      const bool is_free = free_label[a].has_value();
      if (!one || !shared[l]) {
        one = static_cast<int32_t>(out.primitive_names.size());
        out.primitive_names.push_back(
            shared[l] || parents[l] == 1 || is_free
                ? label
                : fmt::format("{}@{}", label,
                              out.activity_names[static_cast<size_t>(activity_of[a])]));
        out.primitive_labels.push_back(label);
      }
      out.slots[static_cast<size_t>(activity_of[a])].push_back(*one);
    }
  }
  std::vector<int> parent_count(out.primitive_names.size(), 0);
  for (const auto& s : out.slots) {
    std::set<int32_t> distinct(s.begin(), s.end());
    for (int32_t p : distinct) ++parent_count[static_cast<size_t>(p)];
  }
  for (int c : parent_count) out.shared.push_back(c >= 2);
  return out;
}

}  // namespace

HhmmLayout HhmmLayoutFromLabels(std::span<const LabelTrack> primitives,
                                std::span<const LabelTrack> activities,
                                const LabelVocabulary& primitive_vocabulary,
                                const LabelVocabulary& activity_vocabulary,
                                const HhmmLayoutOptions& options) {
  return LayoutOfSeen(SeenOf(primitives, activities, primitive_vocabulary, activity_vocabulary),
                      primitive_vocabulary, activity_vocabulary, options);
}

// ---------------------------------------------------------------------------
// HhmmRecognizer

struct HhmmRecognizer::State {
  models::HhmmParameters parameters;
  models::AnyHhmm model;
  LabelVocabulary primitive_labels;
  LabelVocabulary activity_labels;
  std::vector<int32_t> label_of_primitive;  // primitive -> id in primitive_labels
  io::Json report = io::Json::object();
};

HhmmRecognizer::HhmmRecognizer(std::shared_ptr<const State> state) : state_(std::move(state)) {}

namespace {

std::shared_ptr<HhmmRecognizer::State> StateOf(models::HhmmParameters parameters) {
  models::Validate(parameters);
  models::AnyHhmm model = models::MakeHhmm(parameters);
  LabelVocabulary primitive_labels, activity_labels;
  std::vector<int32_t> label_of_primitive;
  for (const auto& p : parameters.primitives) {
    label_of_primitive.push_back(primitive_labels.Add(p.label));
  }
  for (const auto& a : parameters.activities) activity_labels.Add(a.name);
  return std::make_shared<HhmmRecognizer::State>(HhmmRecognizer::State{
      std::move(parameters), std::move(model), std::move(primitive_labels),
      std::move(activity_labels), std::move(label_of_primitive), io::Json::object()});
}

// The model's ids of every frame of the training trials.
struct ModelLabels {
  std::vector<std::vector<int32_t>> activities, primitives;
};

ModelLabels ModelIdsOf(const HhmmLayout& layout, std::span<const LabelTrack> primitives,
                       std::span<const LabelTrack> activities,
                       const LabelVocabulary& primitive_vocabulary,
                       const LabelVocabulary& activity_vocabulary) {
  std::map<std::string, int32_t> activity_id;
  for (size_t k = 0; k < layout.activity_names.size(); ++k) {
    activity_id[layout.activity_names[k]] = static_cast<int32_t>(k);
  }
  // (activity, L label) -> primitive, and the primitive of an L label that has one only.
  std::map<std::pair<int32_t, std::string>, int32_t> primitive_of;
  std::map<std::string, std::set<int32_t>> primitives_of_label;
  for (size_t k = 0; k < layout.slots.size(); ++k) {
    for (int32_t p : layout.slots[k]) {
      primitive_of[{static_cast<int32_t>(k), layout.primitive_labels[static_cast<size_t>(p)]}] = p;
      primitives_of_label[layout.primitive_labels[static_cast<size_t>(p)]].insert(p);
    }
  }
  ModelLabels out;
  for (size_t i = 0; i < primitives.size(); ++i) {
    const int64_t n = primitives[i].num_frames();
    std::vector<int32_t> k(static_cast<size_t>(n), kUnlabelled),
        p(static_cast<size_t>(n), kUnlabelled);
    for (int64_t t = 0; t < n; ++t) {
      const int32_t a = activities[i][t];
      const int32_t l = primitives[i][t];
      if (a != kUnlabelled) {
        const auto it = activity_id.find(activity_vocabulary.Name(a));
        if (it != activity_id.end()) k[static_cast<size_t>(t)] = it->second;
      }
      if (l == kUnlabelled) continue;
      const std::string& label = primitive_vocabulary.Name(l);
      if (k[static_cast<size_t>(t)] != kUnlabelled) {
        const auto it = primitive_of.find({k[static_cast<size_t>(t)], label});
        if (it != primitive_of.end()) p[static_cast<size_t>(t)] = it->second;
      } else if (const auto it = primitives_of_label.find(label);
                 it != primitives_of_label.end() && it->second.size() == 1) {
        // Without the activity, a label of one primitive still names it.
        p[static_cast<size_t>(t)] = *it->second.begin();
      }
    }
    out.activities.push_back(std::move(k));
    out.primitives.push_back(std::move(p));
  }
  return out;
}

// The structure of `layout` with uniform parameters (the estimate replaces them).
models::HhmmStructure UniformStructure(const HhmmLayout& layout,
                                       std::span<const int> primitive_states,
                                       bool complete_trials) {
  std::vector<models::HhmmPrimitive> primitives;
  for (size_t q = 0; q < layout.primitive_names.size(); ++q) {
    primitives.push_back({layout.primitive_names[q], PrimitiveChain(primitive_states[q])});
  }
  std::vector<models::HhmmActivity> activities;
  for (size_t k = 0; k < layout.activity_names.size(); ++k) {
    const auto n = static_cast<Eigen::Index>(layout.slots[k].size());
    const double share = 1.0 / static_cast<double>(n + 1);
    activities.push_back({layout.activity_names[k], layout.slots[k],
                          Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n)),
                          Eigen::MatrixXd::Constant(n, n, share),
                          Eigen::VectorXd::Constant(n, share)});
  }
  const auto k = static_cast<Eigen::Index>(activities.size());
  const double next = 1.0 / static_cast<double>(complete_trials ? k + 1 : k);
  models::NetworkGrammar top{Eigen::VectorXd::Constant(k, 1.0 / static_cast<double>(k)),
                             Eigen::MatrixXd::Constant(k, k, next), std::nullopt};
  if (complete_trials) top.end = Eigen::VectorXd::Constant(k, next);
  return models::HhmmStructure(std::move(primitives), std::move(activities), std::move(top));
}

// Runs of frames labelled at both levels (the estimate needs every frame labelled).
struct Run {
  size_t trial;
  int64_t start, length;
};
std::vector<Run> LabelledRuns(const ModelLabels& ids) {
  std::vector<Run> runs;
  for (size_t i = 0; i < ids.primitives.size(); ++i) {
    const auto n = static_cast<int64_t>(ids.primitives[i].size());
    int64_t t = 0;
    while (t < n) {
      auto labelled = [&](int64_t u) {
        return ids.primitives[i][static_cast<size_t>(u)] != kUnlabelled &&
               ids.activities[i][static_cast<size_t>(u)] != kUnlabelled;
      };
      if (!labelled(t)) {
        ++t;
        continue;
      }
      int64_t end = t;
      while (end < n && labelled(end)) ++end;
      runs.push_back({i, t, end - t});
      t = end;
    }
  }
  return runs;
}

// The production states of every primitive: primitive_states each, or with
// fitted_states the chain matched to the primitive's labelled runs (pooled
// over its parents; a primitive without runs gets the pooled moments, as
// svm-hmm's actions, docs/recognition.md section 4).
std::vector<int> PrimitiveStates(const HhmmLayoutOptions& layout,
                                 const std::vector<std::vector<int64_t>>& run_lengths,
                                 double scale) {
  if (!layout.fitted_states) {
    return std::vector<int>(run_lengths.size(), layout.primitive_states);
  }
  std::vector<int64_t> pooled;
  for (const auto& r : run_lengths) pooled.insert(pooled.end(), r.begin(), r.end());
  // In decoded frames: a run of L training frames lasts about scale * L.
  auto scaled = [scale](internal::DurationMoments m) {
    m.mean *= scale;
    m.variance *= scale * scale;
    return m;
  };
  const internal::DurationMoments pooled_moments = scaled(internal::Moments(pooled));
  const DurationOptions fitted{.model = DurationModel::kFitted,
                               .max_states = layout.primitive_states};
  std::vector<int> states;
  for (const auto& r : run_lengths) {
    const internal::DurationMoments m = r.empty() ? pooled_moments : scaled(internal::Moments(r));
    states.push_back(internal::MatchDuration(m, fitted).states);
  }
  return states;
}

// Row i's self-transition a stretched to dwell `scale` times as long in
// expectation, a' = max(0, 1 - (1 - a) / scale) (a geometric dwell of mean
// 1 / (1 - a) becomes scale / (1 - a)), the row's other entries and its
// exit scaled by (1 - a') / (1 - a) so the row stays stochastic. A row that
// never leaves (a = 1) stays.
void StretchRow(Eigen::MatrixXd& transitions, Eigen::VectorXd& exit, Eigen::Index i, double scale) {
  const double a = transitions(i, i);
  if (!(a < 1.0)) return;
  const double stretched = std::max(0.0, 1.0 - (1.0 - a) / scale);
  const double factor = (1.0 - stretched) / (1.0 - a);
  transitions.row(i) *= factor;
  exit(i) *= factor;
  transitions(i, i) = stretched;
}

// The model with every dwell stretched by `scale` (HhmmRecognizerOptions::
// duration_scale): the self-loops of primitive chains of 2+ states, and the
// slot self-transitions A^1_k(s, s) of one-state primitives (their duration,
// seed 000 eq. 5). A slot self-transition of a chain primitive is a new
// instance, not a dwell, and stays.
models::HhmmStructure StretchDurations(const models::HhmmStructure& structure, double scale) {
  std::vector<models::HhmmPrimitive> primitives = structure.primitives();
  for (auto& p : primitives) {
    const Eigen::Index n = p.chain.num_states();
    if (n < 2) continue;
    Eigen::MatrixXd a = p.chain.transitions();
    Eigen::VectorXd exit = *p.chain.exit();
    for (Eigen::Index i = 0; i < n; ++i) StretchRow(a, exit, i, scale);
    p.chain = models::StateChain(p.chain.initial(), std::move(a), std::move(exit));
  }
  std::vector<models::HhmmActivity> activities = structure.activities();
  for (auto& k : activities) {
    for (size_t slot = 0; slot < k.slots.size(); ++slot) {
      const auto& chain = primitives[static_cast<size_t>(k.slots[slot])].chain;
      if (chain.num_states() == 1) {
        StretchRow(k.transitions, k.end, static_cast<Eigen::Index>(slot), scale);
      }
    }
  }
  return models::HhmmStructure(std::move(primitives), std::move(activities), structure.top());
}

// What the scaled-posterior kind needs beyond the frames: per primitive the
// classifier's column of its L label, and the class priors.
struct ClassColumns {
  std::vector<int32_t> of_primitive;
  Eigen::VectorXd priors;
};

// The trials this process holds in a distributed fit (docs/distributed.md):
// rank r of P holds the trials of its chunks [shard.begin, shard.end)
// (train/sharding.h ShardOf; the others may be placeholders of 0 frames and
// empty tracks); alone (a null communicator) every trial, in the same chunks.
struct TrialShard {
  Communicator* communicator = nullptr;
  train::Shard shard;
};

TrialShard ShardOfTrials(size_t trials, Communicator* communicator) {
  if (communicator == nullptr || communicator->size() == 1) {
    return {nullptr, train::ShardOf(trials, 0, 1)};
  }
  return {communicator, train::ShardOf(trials, communicator->rank(), communicator->size())};
}

// Runs `body` (returning whole numbers) on every rank and returns every
// rank's numbers in rank order; a rank's error becomes, on every rank, the
// lowest failing rank's (its lowest trial's, as one process reports it).
template <class Body>
std::vector<std::vector<int64_t>> GatherInts(Communicator* communicator, Body&& body) {
  if (communicator == nullptr) return {body()};
  std::vector<std::vector<int64_t>> out;
  for (const std::string& part : GatherOrThrow(*communicator, [&] {
         std::string bytes;
         for (int64_t v : body()) PutInt(bytes, v);
         return bytes;
       })) {
    ChunkReader in(part);
    std::vector<int64_t>& v = out.emplace_back();
    while (!in.AtEnd()) v.push_back(in.Int());
  }
  return out;
}

// The element-wise sum of every rank's numbers (whole numbers: exact in any order).
std::vector<int64_t> SumOfRanks(const std::vector<std::vector<int64_t>>& parts) {
  std::vector<int64_t> sum(parts.front().size(), 0);
  for (const auto& part : parts) {
    if (part.size() != sum.size()) ChunkReader::Mismatch();
    for (size_t k = 0; k < sum.size(); ++k) sum[k] += part[k];
  }
  return sum;
}

// A stretch of one trial's frames, [start, start + length).
struct Piece {
  size_t trial;
  int64_t start, length;
};

// Frames of several pieces joined in order into one sequence of the kind E reads.
template <class E>
class Joined {
 public:
  Joined(std::span<const Observed<E>> observed, std::span<const Piece> pieces, Eigen::Index width) {
    int64_t rows = 0;
    for (const Piece& p : pieces) rows += p.length;
    if constexpr (Observed<E>::kFrames) {
      frames_.resize(rows, width);
    } else {
      symbols_.resize(rows, Observed<E>::kChannels ? width : 1);
    }
    Eigen::Index at = 0;
    for (const Piece& p : pieces) {
      if constexpr (Observed<E>::kFrames) {
        frames_.middleRows(at, p.length) = observed[p.trial].frames().middleRows(p.start, p.length);
      } else {
        symbols_.middleRows(at, p.length) =
            observed[p.trial].symbols().middleRows(p.start, p.length);
      }
      at += p.length;
    }
  }
  typename E::Sequence View() const {
    if constexpr (Observed<E>::kFrames) {
      return ConstFramesView(frames_.data(), frames_.rows(), frames_.cols());
    } else if constexpr (Observed<E>::kChannels) {
      return models::ConstSymbolsView(symbols_.data(), symbols_.rows(), symbols_.cols());
    } else {
      return typename E::Sequence(symbols_.data(), static_cast<size_t>(symbols_.rows()));
    }
  }
  // A chunk another rank holds: no frames, the columns of the others.
  static typename E::Sequence Placeholder(Eigen::Index width) {
    if constexpr (Observed<E>::kFrames) {
      return ConstFramesView(nullptr, 0, width);
    } else if constexpr (Observed<E>::kChannels) {
      return models::ConstSymbolsView(nullptr, 0, width);
    } else {
      return typename E::Sequence();
    }
  }

 private:
  FrameMatrix frames_;
  models::SymbolMatrix symbols_;
};

// The emission start of every production state. Per primitive q of n
// states, state s starts from the frames of q's labelled runs that the
// uniform segmentation of each run gives it (frame t of a run of L frames:
// state floor(t n / L), as train::StartModel's left-to-right restart 0),
// taken per fixed chunk of trials: train::StartModel of one state over C
// sequences, sequence c = those frames of chunk c's trials joined in order,
// so its sums are per-chunk sums merged in chunk order and spread over the
// ranks (train/distributed_start.h: rank r holds sequences [r C / P,
// (r + 1) C / P), its chunks). A mixture's state s draws from seed + s, as
// StartModel's state s. `pieces[q][j]`: q's runs in this rank's chunk j.
template <class E>
E EmissionStart(std::span<const Observed<E>> observed,
                const std::vector<std::vector<std::vector<Piece>>>& pieces,
                std::span<const int> states, std::span<const int64_t> longest, Eigen::Index width,
                const train::StartOptions& start, const TrialShard& trials,
                const HhmmLayout& layout, const ClassColumns& classes,
                const HhmmRecognizerOptions& o) {
  if constexpr (std::is_same_v<E, models::ScaledPosteriorEmission>) {
    // The classifier is fixed (seed 000 section 8): every production state of a
    // primitive stands for its label's class.
    std::vector<int32_t> state_classes;
    for (size_t q = 0; q < pieces.size(); ++q) {
      state_classes.insert(state_classes.end(), static_cast<size_t>(states[q]),
                           classes.of_primitive[q]);
    }
    return E(std::move(state_classes), classes.priors, o.emission_weight, o.probability_floor);
  } else {
    std::vector<E> parts;
    for (size_t q = 0; q < pieces.size(); ++q) {
      const Eigen::Index n = states[q];
      // Every run of a primitive may be shorter than its chain (seed 000
      // section 9.1: training downsampled to 0.5 Hz keeps one frame of a run):
      // then the uniform segmentation leaves a state without frames, and each
      // state starts from the primitive's pooled frames instead. The estimate
      // from labels below gives each state its own part of the runs long
      // enough to reach it; a state no run reaches keeps the pooled start.
      const Eigen::Index cut = longest[q] >= n ? n : 1;
      std::vector<E> state_parts;
      for (Eigen::Index s = 0; s < cut; ++s) {
        std::vector<Joined<E>> joined;
        for (const auto& chunk : pieces[q]) {
          std::vector<Piece> of_state;
          for (const Piece& p : chunk) {
            // The frames [ceil(s L / n), ceil((s + 1) L / n)) of a run of L.
            const int64_t b = (s * p.length + cut - 1) / cut;
            const int64_t e = ((s + 1) * p.length + cut - 1) / cut;
            if (e > b) of_state.push_back({p.trial, p.start + b, e - b});
          }
          joined.emplace_back(observed, of_state, width);
        }
        std::vector<typename E::Sequence> chunks;
        for (size_t c = 0; c < trials.shard.chunks; ++c) {
          const bool held = c >= trials.shard.first_chunk && c < trials.shard.last_chunk;
          chunks.push_back(held ? joined[c - trials.shard.first_chunk].View()
                                : Joined<E>::Placeholder(width));
        }
        train::StartOptions one = start;
        one.init.seed = start.init.seed + static_cast<uint64_t>(s);
        try {
          state_parts.push_back(train::StartModel<E>(std::span<const typename E::Sequence>(chunks),
                                                     1, one, 0, trials.communicator)
                                    .emission());
        } catch (const InvalidArgument& e) {
          throw InvalidArgument(fmt::format("primitive \"{}\"{}: {}", layout.primitive_names[q],
                                            cut > 1 ? fmt::format(", state {}", s) : "", e.what()));
        }
      }
      if (cut < n) state_parts.assign(static_cast<size_t>(n), state_parts.front());
      parts.push_back(Concatenate(std::span<const E>(state_parts)));
    }
    return Concatenate(std::span<const E>(parts));
  }
}

template <class E>
std::shared_ptr<HhmmRecognizer::State> FitTyped(std::span<const FrameMatrix> features,
                                                const HhmmLayout& layout, const ModelLabels& ids,
                                                const ClassColumns& classes,
                                                const HhmmRecognizerOptions& o) {
  const TrialShard trials = ShardOfTrials(features.size(), o.communicator);
  const Eigen::Index width = features.empty() ? 0 : features[0].cols();
  std::vector<Observed<E>> observed;
  // This rank's trials (the others read as no frames); a frame that is no
  // symbol is its trial's error, on every rank.
  GatherInts(trials.communicator, [&] {
    for (size_t i = 0; i < features.size(); ++i) {
      const bool own = i >= trials.shard.begin && i < trials.shard.end;
      observed.emplace_back(
          ConstFramesView(features[i].data(), own ? features[i].rows() : 0, features[i].cols()), i);
    }
    return std::vector<int64_t>();
  });
  // Symbol counts from all training frames, so every primitive's start has the same alphabet.
  train::StartOptions start;
  start.topology = train::Topology::kLeftToRight;
  start.init.seed = o.seed;
  start.init.variance_floor = o.variance_floor;
  start.components = std::max<Eigen::Index>(o.emission.components, 1);
  if constexpr (!Observed<E>::kFrames) {
    const Eigen::Index channels = width;
    std::vector<int64_t> symbols(static_cast<size_t>(channels), 1);
    for (const auto& parts = GatherInts(
             trials.communicator,
             [&] {
               for (const auto& x : observed) {
                 for (Eigen::Index c = 0; c < x.symbols().cols() && c < channels; ++c) {
                   if (x.symbols().rows() > 0) {
                     symbols[static_cast<size_t>(c)] = std::max<int64_t>(
                         symbols[static_cast<size_t>(c)], x.symbols().col(c).maxCoeff() + 1);
                   }
                 }
               }
               return symbols;
             });
         const auto& part : parts) {
      for (size_t c = 0; c < symbols.size(); ++c) symbols[c] = std::max(symbols[c], part.at(c));
    }
    start.symbols = *std::max_element(symbols.begin(), symbols.end());
    if constexpr (Observed<E>::kChannels) {
      start.channel_symbols.assign(symbols.begin(), symbols.end());
    }
  }
  const std::vector<Run> runs = LabelledRuns(ids);
  const size_t num_primitives = layout.primitive_names.size();
  // This rank's chunks: the labelled runs of each (the estimate's sequences,
  // in trial order) and per primitive its runs (maximal runs of one
  // primitive inside a labelled run).
  train::HhmmLabelChunks label_chunks{.chunks = std::max<size_t>(trials.shard.chunks, 1),
                                      .first_chunk = trials.shard.first_chunk};
  std::vector<std::vector<std::vector<Piece>>> pieces(
      num_primitives,
      std::vector<std::vector<Piece>>(trials.shard.last_chunk - trials.shard.first_chunk));
  std::vector<train::HhmmSequence<E>> estimate;
  std::vector<std::vector<int64_t>> local_lengths(num_primitives);
  size_t next = 0;
  while (next < runs.size() && runs[next].trial < trials.shard.begin) ++next;
  for (size_t c = trials.shard.first_chunk; c < trials.shard.last_chunk; ++c) {
    const size_t end = train::ChunkBegin(c + 1, features.size(), trials.shard.chunks);
    for (; next < runs.size() && runs[next].trial < end; ++next) {
      const Run& r = runs[next];
      const auto& p = ids.primitives[r.trial];
      const auto& k = ids.activities[r.trial];
      estimate.push_back(
          {observed[r.trial].Slice(r.start, r.length),
           std::vector<int32_t>(k.begin() + r.start, k.begin() + r.start + r.length),
           std::vector<int32_t>(p.begin() + r.start, p.begin() + r.start + r.length)});
      int64_t t = r.start;
      while (t < r.start + r.length) {
        int64_t stop = t;
        while (stop < r.start + r.length &&
               p[static_cast<size_t>(stop)] == p[static_cast<size_t>(t)])
          ++stop;
        const auto q = static_cast<size_t>(p[static_cast<size_t>(t)]);
        pieces[q][c - trials.shard.first_chunk].push_back({r.trial, t, stop - t});
        local_lengths[q].push_back(stop - t);
        t = stop;
      }
    }
    label_chunks.ends.push_back(estimate.size());
  }
  if (trials.shard.chunks == 0) label_chunks.ends.push_back(0);  // No trial: one empty chunk.
  // Every rank's run lengths per primitive, in trial order (rank order), and
  // the runs before this rank's (the estimate's errors name a run of all).
  std::vector<std::vector<int64_t>> run_lengths(num_primitives);
  size_t labelled_runs = 0;
  {
    const auto parts = GatherInts(trials.communicator, [&] {
      std::vector<int64_t> v{static_cast<int64_t>(estimate.size())};
      for (const auto& lengths : local_lengths) {
        v.push_back(static_cast<int64_t>(lengths.size()));
        v.insert(v.end(), lengths.begin(), lengths.end());
      }
      return v;
    });
    for (size_t rank = 0; rank < parts.size(); ++rank) {
      size_t at = 0;
      const std::vector<int64_t>& v = parts[rank];
      if (trials.communicator != nullptr && static_cast<int>(rank) < trials.communicator->rank()) {
        label_chunks.first_sequence += static_cast<size_t>(v.at(0));
      }
      labelled_runs += static_cast<size_t>(v.at(at++));
      for (size_t q = 0; q < num_primitives; ++q) {
        const auto count = static_cast<size_t>(v.at(at++));
        if (at + count > v.size()) ChunkReader::Mismatch();
        run_lengths[q].insert(run_lengths[q].end(), v.begin() + static_cast<std::ptrdiff_t>(at),
                              v.begin() + static_cast<std::ptrdiff_t>(at + count));
        at += count;
      }
    }
  }
  std::vector<int64_t> longest(num_primitives, 0);
  for (size_t q = 0; q < num_primitives; ++q) {
    for (int64_t length : run_lengths[q]) longest[q] = std::max(longest[q], length);
  }
  const std::vector<int> states = PrimitiveStates(o.layout, run_lengths, o.duration_scale);
  const E emission_start =
      EmissionStart<E>(observed, pieces, states, longest, width, start, trials, layout, classes, o);
  models::EmissionTrainingOptions emission;
  emission.variance_floor = o.variance_floor;
  emission.pseudo_count = o.symbol_pseudo_count;
  const models::HhmmStructure structure = UniformStructure(layout, states, o.complete_trials);
  models::Hhmm<E> model =
      train::EstimateHhmmFromLabels<E>(structure, estimate, label_chunks, emission_start,
                                       {.emission = emission,
                                        .transition_pseudo_count = o.transition_pseudo_count,
                                        .top_pseudo_count = o.top_pseudo_count,
                                        .communicator = trials.communicator});
  io::Json report;
  report["trials"] = features.size();
  report["labelled_runs"] = labelled_runs;
  if (o.layout.fitted_states) {
    io::Json fitted = io::Json::object();
    for (size_t q = 0; q < num_primitives; ++q) fitted[layout.primitive_names[q]] = states[q];
    report["primitive_states"] = std::move(fitted);
  }
  if (o.iterations > 0) {
    // Alone, a trial without frames is left out; spread, every trial keeps
    // its number (the E-step's chunks are the trials' chunks, so a rank
    // visits its own trials only).
    std::vector<train::HhmmSequence<E>> sequences;
    for (size_t i = 0; i < observed.size(); ++i) {
      if (trials.communicator == nullptr && features[i].rows() == 0) continue;
      sequences.push_back({observed[i].All(), ids.activities[i],
                           o.semi_supervised ? std::vector<int32_t>() : ids.primitives[i]});
    }
    train::HhmmEmOptions em;
    em.max_iterations = o.iterations;
    em.tolerance = o.tolerance;
    em.use_labels = true;
    em.transition_pseudo_count = o.transition_pseudo_count;
    em.top_pseudo_count = o.top_pseudo_count;
    em.emission = emission;
    em.reporter = o.reporter;
    em.communicator = o.communicator;
    train::HhmmEmResult<E> r = train::HhmmEm<E>(model, sequences, em);
    io::Json trace = io::Json::array();
    for (double ll : r.log_likelihoods) trace.push_back(io::FiniteNumber(ll, "log-likelihood"));
    // What EM never lowers (log-likelihood + log-prior of the pseudo-counts,
    // train::HhmmLogPrior); null for -inf (a start's zero symbol probability).
    io::Json objectives = io::Json::array();
    for (double v : r.objectives) objectives.push_back(std::isfinite(v) ? io::Json(v) : io::Json());
    report["em"] = {{"updates", r.updates},
                    {"converged", r.converged},
                    {"semi_supervised", o.semi_supervised},
                    {"log_likelihoods", std::move(trace)},
                    {"objectives", std::move(objectives)}};
    model = std::move(r.model);
  }
  if (o.duration_scale != 1.0) {
    model =
        models::Hhmm<E>(StretchDurations(model.structure(), o.duration_scale), model.emission());
    report["duration_scale"] = o.duration_scale;
  }
  models::HhmmNames names{o.primitive_level, o.activity_level, layout.primitive_labels};
  auto state = StateOf(models::ToHhmmParameters(models::AnyHhmm(std::move(model)), names));
  state->report = std::move(report);
  return state;
}

// The classifier's columns are the labels of L in vocabulary order; the
// priors are the labelled training frames' class frequencies (Bourlard &
// Morgan 1994), plus the symbol pseudo-count.
ClassColumns ScaledPosteriorColumns(std::span<const FrameMatrix> features,
                                    std::span<const LabelTrack> primitives,
                                    const LabelVocabulary& vocabulary, const HhmmLayout& layout,
                                    const HhmmRecognizerOptions& o, const TrialShard& trials) {
  const Eigen::Index c = vocabulary.size();
  for (size_t i = 0; i < features.size(); ++i) {
    if (features[i].cols() != c) {
      throw InvalidArgument(fmt::format(
          "trial {} has {} columns, expected {} (one class posterior per label of level {} for "
          "scaled-posterior)",
          i, features[i].cols(), c, QuoteFound(o.primitive_level)));
    }
  }
  if (!(o.emission_weight > 0.0) || !std::isfinite(o.emission_weight)) {
    throw InvalidArgument(
        fmt::format("emission weight {}, expected a finite number > 0", o.emission_weight));
  }
  if (!(o.probability_floor >= 0.0 && o.probability_floor < 1.0)) {
    throw InvalidArgument(
        fmt::format("probability floor {}, expected a number in [0, 1)", o.probability_floor));
  }
  ClassColumns out;
  for (const std::string& label : layout.primitive_labels) {
    out.of_primitive.push_back(vocabulary.Id(label));
  }
  // The class counts of every rank's own trials, summed over the ranks.
  const std::vector<int64_t> counts = SumOfRanks(GatherInts(trials.communicator, [&] {
    std::vector<int64_t> local(static_cast<size_t>(c), 0);
    for (size_t i = trials.shard.begin; i < trials.shard.end; ++i) {
      const LabelTrack& track = primitives[i];
      for (int64_t t = 0; t < track.num_frames(); ++t) {
        if (track[t] != kUnlabelled) ++local[static_cast<size_t>(track[t])];
      }
    }
    return local;
  }));
  out.priors = Eigen::VectorXd::Constant(c, o.symbol_pseudo_count);
  for (Eigen::Index k = 0; k < c; ++k)
    out.priors(k) += static_cast<double>(counts[static_cast<size_t>(k)]);
  const std::set<int32_t> used(out.of_primitive.begin(), out.of_primitive.end());
  for (Eigen::Index k = 0; k < c; ++k) {
    if (!(out.priors(k) > 0.0) && !used.contains(static_cast<int32_t>(k))) {
      // No production state reads this class's prior; a positive placeholder
      // keeps the priors a distribution (a common factor of the others, which
      // cancels per frame).
      out.priors(k) = 1.0;
    } else if (!(out.priors(k) > 0.0)) {
      throw InvalidArgument(fmt::format(
          "label {} of level {} labels no training frame, expected some for its class prior (or "
          "a symbol pseudo-count > 0)",
          QuoteFound(vocabulary.Name(static_cast<int32_t>(k))), QuoteFound(o.primitive_level)));
    }
  }
  out.priors /= out.priors.sum();
  return out;
}

}  // namespace

HhmmRecognizer HhmmRecognizer::Fit(std::span<const FrameMatrix> features,
                                   std::span<const LabelTrack> primitives,
                                   std::span<const LabelTrack> activities,
                                   const LabelVocabulary& primitive_vocabulary,
                                   const LabelVocabulary& activity_vocabulary,
                                   const HhmmRecognizerOptions& options) {
  if (features.size() != primitives.size()) {
    throw InvalidArgument(fmt::format("{} feature trials and {} label tracks, expected one each",
                                      features.size(), primitives.size()));
  }
  if (options.iterations < 0) {
    throw InvalidArgument(fmt::format("{} EM iterations, expected 0 or more", options.iterations));
  }
  if (!(options.duration_scale > 0) || !std::isfinite(options.duration_scale)) {
    throw InvalidArgument(
        fmt::format("duration scale {}, expected a finite number > 0", options.duration_scale));
  }
  if (!(options.variance_floor > 0) || !std::isfinite(options.variance_floor)) {
    throw InvalidArgument(
        fmt::format("variance floor {}, expected a finite number > 0", options.variance_floor));
  }
  if (options.emission.kind >= std::variant_size_v<models::AnyHhmm>) {
    throw InvalidArgument(
        fmt::format("emission kind {}, expected one of models::AnyHhmm", options.emission.kind));
  }
  // Spread (docs/distributed.md): each rank checks the trials (the others'
  // may be placeholders of no frames and no labels, which pass) and counts
  // the labelled frames of its own; the counts are summed over the ranks.
  const TrialShard trials = ShardOfTrials(features.size(), options.communicator);
  const size_t num_l = static_cast<size_t>(primitive_vocabulary.size());
  const std::vector<int64_t> seen_sum = SumOfRanks(GatherInts(trials.communicator, [&] {
    for (size_t i = 0; i < features.size(); ++i) {
      if (features[i].rows() != primitives[i].num_frames()) {
        throw InvalidArgument(
            fmt::format("trial {}: {} frames and {} labels, expected one per frame", i,
                        features[i].rows(), primitives[i].num_frames()));
      }
      if (features[i].cols() != features[0].cols()) {
        throw InvalidArgument(fmt::format("trial {}: {} columns, expected {} (as trial 0)", i,
                                          features[i].cols(), features[0].cols()));
      }
    }
    std::vector<int64_t> flat;
    for (const auto& row : SeenOf(primitives, activities, primitive_vocabulary, activity_vocabulary,
                                  trials.shard.begin, trials.shard.end)) {
      flat.insert(flat.end(), row.begin(), row.end());
    }
    return flat;
  }));
  SeenCounts seen(static_cast<size_t>(activity_vocabulary.size()));
  for (size_t a = 0; a < seen.size(); ++a) {
    seen[a].assign(seen_sum.begin() + static_cast<std::ptrdiff_t>(a * num_l),
                   seen_sum.begin() + static_cast<std::ptrdiff_t>((a + 1) * num_l));
  }
  const HhmmLayout layout =
      LayoutOfSeen(seen, primitive_vocabulary, activity_vocabulary, options.layout);
  const ModelLabels ids =
      ModelIdsOf(layout, primitives, activities, primitive_vocabulary, activity_vocabulary);
  ClassColumns classes;
  if (options.emission.kind == models::EmissionKindIndexOf<models::ScaledPosteriorEmission>()) {
    classes =
        ScaledPosteriorColumns(features, primitives, primitive_vocabulary, layout, options, trials);
  }
  return HhmmRecognizer(
      models::WithEmissionType(options.emission.kind, [&]<class E>(std::type_identity<E>) {
        return std::shared_ptr<const State>(FitTyped<E>(features, layout, ids, classes, options));
      }));
}

HhmmRecognizer::HhmmRecognizer(models::HhmmParameters parameters)
    : state_(StateOf(std::move(parameters))) {}

const models::HhmmParameters& HhmmRecognizer::parameters() const { return state_->parameters; }
const models::AnyHhmm& HhmmRecognizer::model() const { return state_->model; }
const LabelVocabulary& HhmmRecognizer::primitive_labels() const { return state_->primitive_labels; }
const LabelVocabulary& HhmmRecognizer::activity_labels() const { return state_->activity_labels; }
const io::Json& HhmmRecognizer::fit_report() const { return state_->report; }

models::FrameWidth HhmmRecognizer::frame_width() const {
  return models::FrameWidthOf(models::MakeEmission(state_->parameters.emission));
}

namespace {

// The production log-likelihoods of a trial under `h`, after checking its width.
template <class E>
models::LogLikelihoodMatrix Production(const models::Hhmm<E>& h, ConstFramesView frames,
                                       const models::FrameWidth& width) {
  const bool symbols = !Observed<E>::kFrames;
  const Eigen::Index expected = Observed<E>::kFrames || Observed<E>::kChannels ? width.count : 1;
  if (frames.cols() != expected) {
    throw InvalidArgument(fmt::format("the trial has {} columns, expected {} ({})", frames.cols(),
                                      expected,
                                      symbols ? "symbols of the model's alphabet" : width.unit));
  }
  const Observed<E> x(frames, 0);
  return h.ProductionLogLikelihoods(x.All());
}

}  // namespace

HhmmDecoding HhmmRecognizer::Decode(ConstFramesView frames) const {
  const State& s = *state_;
  const models::FrameWidth width = frame_width();
  HhmmDecoding out;
  if (frames.rows() == 0) return out;
  std::visit(
      [&](const auto& h) {
        const models::LogLikelihoodMatrix production = Production(h, frames, width);
        const models::HhmmStructure& structure = h.structure();
        const models::HhmmPath path = models::HhmmViterbi(structure, production);
        if (path.product_states.empty()) {
          throw InvalidArgument("the trial has probability 0 under the model (no path)");
        }
        const models::HhmmPosteriors post = models::HhmmForwardBackward(structure, production);
        out.log_likelihood = post.log_likelihood;
        out.path_log_probability = path.log_probability;
        std::vector<int32_t> primitive(path.product_states.size());
        std::vector<int32_t> activity(path.product_states.size());
        for (size_t t = 0; t < primitive.size(); ++t) {
          const models::HhmmProductState& ps =
              structure.product_states()[static_cast<size_t>(path.product_states[t])];
          primitive[t] = s.label_of_primitive[static_cast<size_t>(ps.primitive)];
          activity[t] = ps.activity;
        }
        out.primitives = LabelTrack(std::move(primitive));
        out.activities = LabelTrack(std::move(activity));
        out.activity_posteriors = post.activities;
        out.primitive_posteriors = FrameMatrix::Zero(frames.rows(), s.primitive_labels.size());
        for (size_t p = 0; p < s.label_of_primitive.size(); ++p) {
          out.primitive_posteriors.col(s.label_of_primitive[p]) +=
              post.primitives.col(static_cast<Eigen::Index>(p));
        }
      },
      s.model);
  return out;
}

double HhmmRecognizer::LogLikelihood(ConstFramesView frames) const {
  const models::FrameWidth width = frame_width();
  if (frames.rows() == 0) return 0.0;
  return std::visit(
      [&](const auto& h) {
        return models::HhmmLogLikelihood(h.structure(), Production(h, frames, width));
      },
      state_->model);
}

// ---------------------------------------------------------------------------
// Datasets

std::vector<FrameMatrix> HhmmFramesOf(const Dataset& dataset, std::span<const size_t> indices,
                                      const std::string& stream) {
  std::vector<FrameMatrix> out;
  for (size_t i : indices) {
    const Demonstration& d = dataset[i];
    const TimeSeries& series = stream.empty() ? d.primary_stream() : d.stream(stream);
    out.emplace_back(series.frames());
  }
  return out;
}

HhmmDatasetTrials HhmmTrialsOf(const Dataset& dataset, std::span<const size_t> indices,
                               const std::string& stream, const std::string& primitive_level,
                               const std::string& activity_level) {
  dataset.vocabulary(primitive_level);
  dataset.vocabulary(activity_level);
  HhmmDatasetTrials out;
  out.frames = HhmmFramesOf(dataset, indices, stream);
  for (size_t i : indices) {
    const Demonstration& d = dataset[i];
    const LabelTrack* l = d.FindLabels(primitive_level);
    const LabelTrack* t = d.FindLabels(activity_level);
    if (l == nullptr || t == nullptr) {
      throw InvalidArgument(
          fmt::format("demonstration {} has no labels of level \"{}\", expected "
                      "labels at both levels",
                      d.id, l == nullptr ? primitive_level : activity_level));
    }
    out.primitives.push_back(*l);
    out.activities.push_back(*t);
    out.ids.push_back(d.id);
  }
  return out;
}

}  // namespace apprentice::recognition
