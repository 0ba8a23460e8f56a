// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/evaluation.h"

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/eval/protocol.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/file.h"
#include "apprentice/io/svm_file.h"

#include "svm_hmm_steps.h"

namespace apprentice::recognition {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// FNV-1a, 64 bits: the cache key only has to tell different training sets
// apart, not resist an adversary.
class Hasher {
 public:
  void Add(const void* data, size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ULL;
  }
  void Add(std::string_view text) {
    const uint64_t n = text.size();
    Add(&n, sizeof n);
    Add(text.data(), text.size());
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ULL;
};

bool NeedsClassifier(const std::string& method) {
  return method == "svm" || method == "svm-hmm" || method == "hhmm-svm";
}
// The methods that decode the inner SVMs' outputs on the training trials
// (evaluation.h step 3); plain `svm` reads the final SVM's on the test trials only.
bool ReadsInnerOutputs(const std::string& method) {
  return method == "svm-hmm" || method == "hhmm-svm";
}
bool IsTwoLevel(const std::string& method) { return method == "hhmm" || method == "hhmm-svm"; }

bool HasLabelledFrame(const Demonstration& d, const std::string& level) {
  const LabelTrack* track = d.FindLabels(level);
  if (track == nullptr) return false;
  const auto& l = track->labels();
  return std::any_of(l.begin(), l.end(), [](int32_t v) { return v != kUnlabelled; });
}

// The subject of a demonstration for grouping; a demonstration without one is its own group.
std::string GroupName(const Demonstration& d) {
  return d.subject.empty() ? "id:" + d.id : d.subject;
}

// --- disk cache of fold outputs ---------------------------------------------------
// One CBOR document (nlohmann-json's to_cbor) per fold:
//   {"format": "apprentice-fold-outputs", "version": 2, "details": {...},
//    "seconds": {stage: s}, "trials": [{"id", "decisions": [int],
//    "rows", "cols", "probabilities": [rows x cols doubles, row-major]}]}
// The header members come first (ordered_json keeps insertion order). CBOR
// keeps every double exactly: nlohmann writes a float32 only when it is the
// same number, float64 otherwise. Version 1 was a hand-written binary layout;
// a file of another format or version, or a corrupt one, is ignored and the
// fold recomputed (docs/recognition.md, Cache).
constexpr std::string_view kCacheFormat = "apprentice-fold-outputs";
constexpr int kCacheVersion = 2;
// Nesting of a valid file: root -> trials -> trial -> array, or details' own
// (grid cells in an array); far below what would exhaust the stack.
constexpr int kCacheMaxDepth = 64;

std::string SerializeOutputs(const FoldClassifierOutputs& o) {
  io::Json j;
  j["format"] = kCacheFormat;
  j["version"] = kCacheVersion;
  j["details"] = o.details;
  j["seconds"] = o.seconds;
  io::Json trials = io::Json::array();
  for (const auto& [id, output] : o.by_trial) {
    const FrameMatrix& p = output.probabilities;
    trials.push_back({{"id", id},
                      {"decisions", output.decisions},
                      {"rows", p.rows()},
                      {"cols", p.cols()},
                      {"probabilities", std::vector<double>(p.data(), p.data() + p.size())}});
  }
  j["trials"] = std::move(trials);
  const std::vector<uint8_t> bytes = io::Json::to_cbor(j);
  return std::string(bytes.begin(), bytes.end());
}

// nlohmann-json's DOM builder with a nesting limit: its CBOR reader recurses
// once per level, so a corrupt file must not nest deeper than a valid one.
class BoundedDomParser : public nlohmann::detail::json_sax_dom_parser<io::Json> {
 public:
  explicit BoundedDomParser(io::Json& result)
      : nlohmann::detail::json_sax_dom_parser<io::Json>(result, false) {}
  bool start_object(size_t n) {
    return ++depth_ <= kCacheMaxDepth &&
           nlohmann::detail::json_sax_dom_parser<io::Json>::start_object(n);
  }
  bool start_array(size_t n) {
    return ++depth_ <= kCacheMaxDepth &&
           nlohmann::detail::json_sax_dom_parser<io::Json>::start_array(n);
  }
  bool end_object() {
    --depth_;
    return nlohmann::detail::json_sax_dom_parser<io::Json>::end_object();
  }
  bool end_array() {
    --depth_;
    return nlohmann::detail::json_sax_dom_parser<io::Json>::end_array();
  }

 private:
  int depth_ = 0;
};

// The outputs of one cached trial, or nothing if the entry is malformed.
std::optional<std::pair<std::string, FrameClassifierOutput>> TrialOutputs(const io::Json& t) {
  if (!t.is_object() || !t.contains("id") || !t["id"].is_string() || !t.contains("decisions") ||
      !t["decisions"].is_array() || !t.contains("rows") || !t["rows"].is_number_unsigned() ||
      !t.contains("cols") || !t["cols"].is_number_unsigned() || !t.contains("probabilities") ||
      !t["probabilities"].is_array()) {
    return std::nullopt;
  }
  const io::Json& decisions = t["decisions"];
  const io::Json& probabilities = t["probabilities"];
  const uint64_t rows = t["rows"].get<uint64_t>(), cols = t["cols"].get<uint64_t>();
  // Bounds first, so the product cannot overflow and the sizes fit an Eigen index.
  if (rows > (uint64_t{1} << 40) || cols > (uint64_t{1} << 20) ||
      rows * cols != probabilities.size()) {
    return std::nullopt;
  }
  FrameClassifierOutput out;
  out.decisions.reserve(decisions.size());
  for (const io::Json& d : decisions) {
    if (!d.is_number_integer()) return std::nullopt;
    const int64_t v = d.get<int64_t>();
    if (v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max()) {
      return std::nullopt;
    }
    out.decisions.push_back(static_cast<int32_t>(v));
  }
  out.probabilities.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (size_t k = 0; k < probabilities.size(); ++k) {
    if (!probabilities[k].is_number()) return std::nullopt;
    out.probabilities.data()[k] = probabilities[k].get<double>();
  }
  return std::make_pair(t["id"].get<std::string>(), std::move(out));
}

// Nullptr for a missing, corrupt or foreign file, or one of another format
// version (then the fold is recomputed). Never throws for the file's content.
std::shared_ptr<FoldClassifierOutputs> DeserializeOutputs(const std::string& path) {
  // Bounded like every input (a damaged or planted file must not make the run
  // hold gigabytes); unreadable or too large, the fold is recomputed.
  std::string data;
  try {
    data = io::ReadBinaryFile(path);
  } catch (const InputError&) {
    return nullptr;
  }
  try {
    io::Json j;
    BoundedDomParser sax(j);
    if (!io::Json::sax_parse(data, &sax, io::Json::input_format_t::cbor) || sax.is_errored() ||
        !j.is_object()) {
      return nullptr;
    }
    if (!j.contains("format") || j["format"] != kCacheFormat || !j.contains("version") ||
        j["version"] != kCacheVersion || !j.contains("details") || !j["details"].is_object() ||
        !j.contains("seconds") || !j["seconds"].is_object() || !j.contains("trials") ||
        !j["trials"].is_array()) {
      return nullptr;
    }
    auto o = std::make_shared<FoldClassifierOutputs>();
    o->details = j["details"];
    for (const auto& [stage, value] : j["seconds"].items()) {
      if (!value.is_number()) return nullptr;
      o->seconds[stage] = value.get<double>();
    }
    for (const io::Json& t : j["trials"]) {
      auto trial = TrialOutputs(t);
      if (!trial) return nullptr;
      o->by_trial.insert_or_assign(std::move(trial->first), std::move(trial->second));
    }
    return o;
  } catch (const std::exception&) {
    return nullptr;  // e.g. out of memory on a corrupt size: recompute
  }
}

// --- one fold ---------------------------------------------------------------------

const LabelTrack& Truth(const Demonstration& d, const std::string& level) {
  const LabelTrack* t = d.FindLabels(level);
  APPRENTICE_DEMAND(t != nullptr);
  return *t;
}

// The frames of one fold's trials that the methods see: all of them, or a
// downsampled subset (seed 000 section 9.1), with the labels of those frames.
struct FoldFrames {
  std::map<size_t, FrameMatrix> x;
  std::map<size_t, LabelTrack> truth, top_truth;
};

struct FoldContext {
  const Dataset& data;
  const Fold& fold;
  const SegmentationEvalOptions& options;
  const std::string& level;
  int32_t num_actions;
  OutputCache& cache;
  /// Set by RunFold once the features are computed.
  const FoldFrames* frames = nullptr;

  const LabelTrack& truth(size_t i) const { return frames->truth.at(i); }
  const LabelTrack& top_truth(size_t i) const { return frames->top_truth.at(i); }
};

// Every k-th frame, k = round(rate / target): the regular downsampling of a
// test trial. The first frame is kept.
std::vector<int64_t> RegularFrames(int64_t frames, double rate, double target) {
  const auto k = std::max<int64_t>(1, std::llround(rate / target));
  std::vector<int64_t> keep;
  for (int64_t t = 0; t < frames; t += k) keep.push_back(t);
  return keep;
}

// seed 000 section 9.1: training data "randomly sampled" at about `target`
// Hz, "such that there will be at least one sample which represents an AP in
// any given activity sequence": each frame is kept with probability
// target / rate, then every run of constant labels (the pair of both levels)
// without a kept frame keeps one of its frames, drawn uniformly.
std::vector<int64_t> RandomFrames(const LabelTrack& truth, const LabelTrack* top, double rate,
                                  double target, uint64_t seed) {
  const int64_t n = truth.num_frames();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<char> keep(static_cast<size_t>(n), 0);
  const double p = std::min(1.0, target / rate);
  for (int64_t t = 0; t < n; ++t) keep[static_cast<size_t>(t)] = u(rng) < p ? 1 : 0;
  auto label_pair = [&](int64_t t) {
    return std::pair(truth[t], top != nullptr ? (*top)[t] : kUnlabelled);
  };
  for (int64_t begin = 0; begin < n;) {
    int64_t end = begin + 1;
    while (end < n && label_pair(end) == label_pair(begin)) ++end;
    bool any = false;
    for (int64_t t = begin; t < end && !any; ++t) any = keep[static_cast<size_t>(t)] != 0;
    if (!any && truth[begin] != kUnlabelled) {
      std::uniform_int_distribution<int64_t> pick(begin, end - 1);
      keep[static_cast<size_t>(pick(rng))] = 1;
    }
    begin = end;
  }
  std::vector<int64_t> out;
  for (int64_t t = 0; t < n; ++t) {
    if (keep[static_cast<size_t>(t)] != 0) out.push_back(t);
  }
  return out;
}

LabelTrack KeepFrames(const LabelTrack& track, std::span<const int64_t> keep) {
  std::vector<int32_t> labels;
  labels.reserve(keep.size());
  for (int64_t t : keep) labels.push_back(track[t]);
  return LabelTrack(std::move(labels));
}

FrameMatrix KeepRows(const FrameMatrix& x, std::span<const int64_t> keep) {
  FrameMatrix out(static_cast<Eigen::Index>(keep.size()), x.cols());
  for (size_t r = 0; r < keep.size(); ++r) out.row(static_cast<Eigen::Index>(r)) = x.row(keep[r]);
  return out;
}

// A seed for trial `id`: the evaluation's seed and the trial's id, so a
// trial's sample does not depend on the fold order or the thread count.
uint64_t TrialSeed(uint64_t seed, const std::string& id) {
  Hasher h;
  h.Add("apprentice downsampling v1");
  h.Add(&seed, sizeof seed);
  h.Add(id);
  return h.value();
}

ConstFramesView View(const FrameMatrix& x) { return ConstFramesView(x.data(), x.rows(), x.cols()); }

// Whether cached outputs hold every test trial of the fold (and with `inner`
// every training trial) with one decision per frame and T x C probabilities
// (or none): a file that passed the format check but not this one is treated
// as corrupt, so the decoder never reads past a matrix.
bool CoversFold(const FoldClassifierOutputs& o, const FoldContext& c,
                const std::map<size_t, FrameMatrix>& x, bool inner) {
  auto covers = [&](size_t i) {
    auto it = o.by_trial.find(c.data[i].id);
    if (it == o.by_trial.end()) return false;
    const FrameClassifierOutput& out = it->second;
    const auto frames = static_cast<size_t>(x.at(i).rows());
    if (out.decisions.size() != frames) return false;
    if (out.probabilities.size() != 0 && (static_cast<size_t>(out.probabilities.rows()) != frames ||
                                          out.probabilities.cols() != c.num_actions)) {
      return false;
    }
    return std::ranges::all_of(out.decisions,
                               [&](int32_t d) { return d >= 0 && d < c.num_actions; });
  };
  return std::ranges::all_of(c.fold.test, covers) &&
         (!inner || std::ranges::all_of(c.fold.train, covers));
}

// Whether outputs hold the inner SVMs' outputs on the training trials: a run
// of a method that does not read them (plain `svm`) stores the test trials'
// only (docs/recognition.md, Cache).
bool HasInnerOutputs(const FoldClassifierOutputs& o) {
  return o.details.contains("inner_support_vectors");
}

// The inner cross-validation groups of a fold's training trials (evaluation.h
// step 3, svm_hmm_steps.h: subjects, else trials, else demonstrations),
// addressed by dataset index.
struct FoldInnerGroups {
  internal::InnerGroups inner;
  std::map<size_t, size_t> position;  // Dataset index -> position in fold.train.
  int32_t Fold(size_t i) const { return inner.Fold(position.at(i)); }
};

FoldInnerGroups MakeInnerGroups(const FoldContext& c) {
  FoldInnerGroups g;
  std::vector<std::vector<std::string>> names(3);
  for (size_t i : c.fold.train) {
    const Demonstration& d = c.data[i];
    g.position.emplace(i, g.position.size());
    names[0].push_back(GroupName(d));
    names[1].push_back(d.trial ? fmt::format("trial:{}", *d.trial) : "id:" + d.id);
    names[2].push_back("id:" + d.id);
  }
  g.inner = internal::MakeInnerGroups(names, c.options.grid.folds, "fold " + c.fold.name);
  return g;
}

// The training trials' features and truth, in fold.train order.
std::vector<const FrameMatrix*> TrainFrames(const FoldContext& c,
                                            const std::map<size_t, FrameMatrix>& x) {
  std::vector<const FrameMatrix*> out;
  for (size_t i : c.fold.train) out.push_back(&x.at(i));
  return out;
}

// Inner SVMs: the outputs on the training trials come from an SVM that did
// not train on their subject, so the HMM's confusion matrix (seed 001 section 3.2)
// is not estimated on the SVM's own training frames. `set` is the fold's SVM
// training set (rows in trial order), `best` the grid's (C, gamma).
void FitInnerSvms(const FoldContext& c, const FoldInnerGroups& groups,
                  const classify::SvmTrainingSet& set, const classify::SvmParameters& best,
                  const classify::SvmOptions& svm_options, const std::map<size_t, FrameMatrix>& x,
                  FoldClassifierOutputs& out) {
  const auto start = Clock::now();
  io::Json inner_sv;
  std::vector<FrameClassifierOutput> outputs =
      internal::InnerSvmOutputs(groups.inner, set, best, svm_options, TrainFrames(c, x), inner_sv);
  for (size_t p = 0; p < c.fold.train.size(); ++p) {
    out.by_trial[c.data[c.fold.train[p]].id] = std::move(outputs[p]);
  }
  out.seconds["inner_svms"] = SecondsSince(start);
  out.details["inner_support_vectors"] = std::move(inner_sv);
}

// The SVM part of a fold: the grid, the final SVM, the outputs on the test
// trials and, `with_inner`, the inner SVMs and their outputs on the training
// trials (seed 001 section 3.1; see evaluation.h step 2-3). Only the methods
// that decode the training trials' outputs ask for the inner SVMs: for plain
// `svm` they were most of a fold's time (issue 22).
std::shared_ptr<const FoldClassifierOutputs> ClassifierOutputs(
    const FoldContext& c, const FoldInnerGroups& groups, const std::map<size_t, FrameMatrix>& x,
    bool with_inner, io::Json& details) {
  const auto& o = c.options;
  std::vector<const LabelTrack*> truth;
  for (size_t i : c.fold.train) truth.push_back(&c.truth(i));
  const classify::SvmTrainingSet set = internal::SvmTrainingSetOf(
      TrainFrames(c, x), truth, groups.inner, o.subsample, c.num_actions);
  details["svm_training_frames"] = set.labels.size();
  details["training_subjects"] = groups.inner.names;
  if (groups.inner.by != "subjects") details["inner_groups"] = groups.inner.by;

  const classify::GridOptions grid = internal::FoldGridOptions(o.grid, groups.inner, o.seed);

  Hasher h;
  h.Add("apprentice fold outputs v1");
  h.Add(set.features.data(), static_cast<size_t>(set.features.size()) * sizeof(double));
  h.Add(set.labels.data(), set.labels.size() * sizeof(int32_t));
  h.Add(set.groups.data(), set.groups.size() * sizeof(int32_t));
  h.Add(io::DumpJson({{"c", grid.c_values},
                      {"gamma", grid.gamma_factors},
                      {"folds", grid.folds},
                      {"tolerance", grid.svm.tolerance},
                      {"shrinking", grid.svm.shrinking},
                      {"seed", o.seed}}));
  // The trials whose outputs are stored, and their features (held-out ones too).
  for (const auto& [i, m] : x) {
    h.Add(c.data[i].id);
    h.Add(m.data(), static_cast<size_t>(m.size()) * sizeof(double));
  }
  const std::string key = fmt::format("{:016x}", h.value());
  details["cache_key"] = key;

  const classify::SvmOptions svm_options = internal::FinalSvmOptions(grid);
  const std::string path =
      c.cache.directory().empty() ? "" : c.cache.directory() + "/" + key + ".outputs";
  std::shared_ptr<const FoldClassifierOutputs> hit = c.cache.Find(key);
  std::string where = "memory";
  if (!hit && !path.empty()) {
    hit = DeserializeOutputs(path);
    where = "disk";
    if (hit && !CoversFold(*hit, c, x, HasInnerOutputs(*hit))) hit = nullptr;
    if (hit) c.cache.Store(key, hit);
  }
  if (hit && (!with_inner || HasInnerOutputs(*hit))) {
    details["cache"] = where;
    return hit;
  }
  if (hit && hit->details.contains("c") && hit->details["c"].is_number() &&
      hit->details.contains("gamma") && hit->details["gamma"].is_number()) {
    // Stored by a method that does not read the inner SVMs: the grid and the
    // final SVM are reused, the inner SVMs (which need only the chosen C and
    // gamma) are fitted now and the entry completed.
    details["cache"] = where;
    details["cache_inner"] = "miss";
    auto out = std::make_shared<FoldClassifierOutputs>(*hit);
    const classify::SvmParameters best{.c = hit->details["c"].get<double>(),
                                       .gamma = hit->details["gamma"].get<double>()};
    FitInnerSvms(c, groups, set, best, svm_options, x, *out);
    if (!path.empty()) io::WriteFileAtomically(path, SerializeOutputs(*out));
    c.cache.Store(key, out);
    return out;
  }
  details["cache"] = "miss";

  auto out = std::make_shared<FoldClassifierOutputs>();
  auto start = Clock::now();
  const classify::GridSearchResult g = classify::GridSearch(set, grid);
  out->seconds["grid_search"] = SecondsSince(start);
  out->details["grid"] = internal::GridTable(g);
  out->details["c"] = g.best.c;
  out->details["gamma"] = g.best.gamma;

  // The final SVM, with Platt sigmoids on the grid's out-of-fold decision values.
  start = Clock::now();
  const classify::Svm svm = classify::TrainSvm(set, g.best, svm_options, &g);
  out->seconds["svm"] = SecondsSince(start);
  out->details["support_vectors"] = svm.num_support_vectors();
  if (!path.empty()) {
    io::WriteFileAtomically(c.cache.directory() + "/" + key + ".svm.json",
                            io::DumpJson(io::SvmToJson(svm)));
  }

  start = Clock::now();
  for (size_t i : c.fold.test) out->by_trial[c.data[i].id] = internal::Classify(svm, x.at(i));
  out->seconds["predict"] = SecondsSince(start);

  if (with_inner) FitInnerSvms(c, groups, set, g.best, svm_options, x, *out);

  if (!path.empty()) io::WriteFileAtomically(path, SerializeOutputs(*out));
  c.cache.Store(key, out);
  return out;
}

// A classifier's class probabilities on one trial (T x C, a row of NaN = no
// decision): the observations of the hybrid's HHMM.
FrameMatrix PosteriorFrames(const FoldClassifierOutputs& outputs, const std::string& id) {
  const FrameClassifierOutput& out = outputs.by_trial.at(id);
  FrameMatrix q = out.probabilities;
  for (size_t t = 0; t < out.decisions.size() && t < static_cast<size_t>(q.rows()); ++t) {
    if (out.decisions[t] < 0) q.row(static_cast<Eigen::Index>(t)).setConstant(NAN);
  }
  return q;
}

// A decoded track with the recogniser's label ids turned into the dataset's
// (by name: the recogniser numbers its labels in its own order).
LabelTrack ToDatasetIds(const LabelTrack& track, const LabelVocabulary& from,
                        const LabelVocabulary& to) {
  std::vector<int32_t> map(static_cast<size_t>(from.size()));
  for (int32_t k = 0; k < from.size(); ++k) map[static_cast<size_t>(k)] = to.Id(from.Name(k));
  std::vector<int32_t> labels = track.labels();
  for (int32_t& l : labels) {
    if (l != kUnlabelled) l = map[static_cast<size_t>(l)];
  }
  return LabelTrack(std::move(labels));
}

// Test frames per training frame under the fold's downsampling (1 without):
// a training frame is kept with probability min(1, train rate / stream rate)
// (RandomFrames), a test frame every round(stream rate / test rate)-th
// (RegularFrames); the rate of the fold's first training trial stands for all.
double DurationScale(const FoldContext& c) {
  const DownsamplingOptions& d = c.options.downsampling;
  if (!(d.train_rate_hz > 0) && !(d.test_rate_hz > 0)) return 1.0;
  if (c.fold.train.empty()) return 1.0;
  const std::optional<double> stream = c.data[c.fold.train.front()].primary_stream().rate_hz();
  if (!stream) return 1.0;  // MakeFoldFrames has refused such a trial.
  const double train = d.train_rate_hz > 0 ? std::min(d.train_rate_hz, *stream) : *stream;
  const double test = d.test_rate_hz > 0 ? *stream / static_cast<double>(std::max<int64_t>(
                                                         1, std::llround(*stream / d.test_rate_hz)))
                                         : *stream;
  return test / train;
}

// The recogniser's options of the fold (levels and seed from the evaluation's;
// the dwells stretched from the training frames' rate to the test frames').
HhmmRecognizerOptions HhmmOptionsOf(const FoldContext& c) {
  const auto& o = c.options;
  HhmmRecognizerOptions options = o.hhmm;
  options.primitive_level = c.level;
  options.activity_level = o.top_level;
  options.seed = o.seed;
  options.reporter = nullptr;
  options.duration_scale = DurationScale(c);
  if (o.method == "hhmm-svm") options.emission = ParseHhmmEmission("scaled-posterior");
  return options;
}

// Per frame the label of largest posterior marginal (ties: the lowest id):
// the minimum-expected-frame-error labelling, as ClassifierHmm's kPosterior.
LabelTrack PosteriorLabels(const FrameMatrix& posteriors) {
  std::vector<int32_t> labels(static_cast<size_t>(posteriors.rows()));
  for (Eigen::Index t = 0; t < posteriors.rows(); ++t) {
    Eigen::Index best = 0;
    posteriors.row(t).maxCoeff(&best);
    labels[static_cast<size_t>(t)] = static_cast<int32_t>(best);
  }
  return LabelTrack(std::move(labels));
}

// The HHMM fitted on trials `train` (both levels' labels), decoding trials
// `test` at both levels by each rule of `decodes` into `predicted[r]` /
// `top_predicted[r]` (the posterior rule labels each level by its own
// marginals).
HhmmRecognizer FitDecodeHhmm(const FoldContext& c, const std::map<size_t, FrameMatrix>& frames,
                             std::span<const size_t> train, std::span<const size_t> test,
                             const HhmmRecognizerOptions& options,
                             std::span<const DecodeRule> decodes,
                             std::vector<std::map<size_t, LabelTrack>>& predicted,
                             std::vector<std::map<size_t, LabelTrack>>& top_predicted) {
  const LabelVocabulary& primitives = c.data.vocabulary(c.level);
  const LabelVocabulary& activities = c.data.vocabulary(c.options.top_level);
  std::vector<FrameMatrix> train_x;
  std::vector<LabelTrack> train_primitives, train_activities;
  for (size_t i : train) {
    train_x.push_back(frames.at(i));
    train_primitives.push_back(c.truth(i));
    train_activities.push_back(c.top_truth(i));
  }
  HhmmRecognizer model = HhmmRecognizer::Fit(train_x, train_primitives, train_activities,
                                             primitives, activities, options);
  predicted.resize(decodes.size());
  top_predicted.resize(decodes.size());
  for (size_t i : test) {
    const HhmmDecoding d = model.Decode(View(frames.at(i)));
    for (size_t r = 0; r < decodes.size(); ++r) {
      const bool viterbi = decodes[r] == DecodeRule::kViterbi;
      predicted[r][i] =
          ToDatasetIds(viterbi ? d.primitives : PosteriorLabels(d.primitive_posteriors),
                       model.primitive_labels(), primitives);
      top_predicted[r][i] =
          ToDatasetIds(viterbi ? d.activities : PosteriorLabels(d.activity_posteriors),
                       model.activity_labels(), activities);
    }
  }
  return model;
}

// A candidate of a decoder selection (svm-hmm's, hhmm-svm's): its row of the
// table appended to `candidates`, and its score, frame accuracy + edit score.
double ScoreCandidate(double weight, DecodeRule decode, double pseudo_count,
                      const eval::SegmentationScores& scores, io::Json& candidates) {
  const double score = scores.frame_accuracy + scores.edit_score;
  candidates.push_back({{"emission_weight", weight},
                        {"decode", DecodeRuleName(decode)},
                        {"transition_pseudo_count", pseudo_count},
                        {"frame_accuracy", scores.frame_accuracy},
                        {"edit_score", scores.edit_score},
                        {"score", score}});
  return score;
}

io::Json SelectionTable(size_t groups, io::Json candidates, double weight, DecodeRule decode,
                        double pseudo_count) {
  return {{"criterion", "frame_accuracy + edit_score over the inner groups"},
          {"groups", groups},
          {"candidates", std::move(candidates)},
          {"chosen",
           {{"emission_weight", weight},
            {"decode", DecodeRuleName(decode)},
            {"transition_pseudo_count", pseudo_count}}}};
}

// What hhmm-svm decodes a fold with.
struct HhmmDecoder {
  double emission_weight = 1.0;
  double transition_pseudo_count = 1.0;
  DecodeRule decode = DecodeRule::kViterbi;
};

// hhmm-svm: the emission weight, transition pseudo-count and decode rule
// chosen on the training trials alone, as svm-hmm's decoder
// (SelectClassifierHmm, whose candidate lists it takes): for every candidate
// and inner group g, the HHMM fitted on the other groups' trials (their
// out-of-group classifier posteriors) decodes g's; the candidate of largest
// pooled frame accuracy + edit score at level L wins (ties keep the earlier).
HhmmDecoder SelectHhmmDecoder(const FoldContext& c, const std::map<size_t, FrameMatrix>& frames,
                              const FoldInnerGroups& groups, const HhmmRecognizerOptions& base,
                              io::Json& table) {
  const DecoderSelectionOptions& sel = c.options.selection;
  std::map<int32_t, std::vector<size_t>> by_group;
  for (size_t i : c.fold.train) by_group[groups.Fold(i)].push_back(i);
  if (by_group.size() < 2) {
    throw InvalidArgument(fmt::format(
        "hhmm-svm decoder selection: expected training trials of at least 2 inner groups, found "
        "{} (--emission-weight fixes the decoder instead)",
        by_group.size()));
  }
  if (sel.emission_weights.empty() || sel.decodes.empty() || sel.transition_pseudo_counts.empty()) {
    throw InvalidArgument(
        "hhmm-svm decoder selection: expected at least one emission weight, decode rule and "
        "transition pseudo-count");
  }
  io::Json candidates = io::Json::array();
  double best = -1.0;
  HhmmDecoder chosen;
  for (double w : sel.emission_weights) {
    for (double pc : sel.transition_pseudo_counts) {
      HhmmRecognizerOptions options = base;
      options.emission_weight = w;
      options.transition_pseudo_count = pc;
      options.duration_scale = 1.0;  // The held-out trials are training frames too.
      std::vector<std::map<size_t, LabelTrack>> predicted, top;
      try {
        for (const auto& [g, held_out] : by_group) {
          std::vector<size_t> rest;
          for (size_t i : c.fold.train) {
            if (groups.Fold(i) != g) rest.push_back(i);
          }
          FitDecodeHhmm(c, frames, rest, held_out, options, sel.decodes, predicted, top);
        }
      } catch (const InvalidArgument& e) {
        // E.g. pseudo-count 0 leaves a held-out trial without a path: the
        // candidate is out, the others compete.
        candidates.push_back(
            {{"emission_weight", w}, {"transition_pseudo_count", pc}, {"error", e.what()}});
        continue;
      }
      for (size_t r = 0; r < sel.decodes.size(); ++r) {
        std::vector<eval::TrialPrediction> trials;
        for (const auto& [i, p] : predicted[r]) {
          trials.push_back({.id = c.data[i].id, .truth = c.truth(i), .predicted = p});
        }
        const double score =
            ScoreCandidate(w, sel.decodes[r], pc,
                           eval::ScoreSegmentation(trials, c.data.vocabulary(c.level)), candidates);
        if (score > best) {  // strict: ties keep the earlier candidate
          best = score;
          chosen = {w, pc, sel.decodes[r]};
        }
      }
    }
  }
  if (best < 0) {
    throw InvalidArgument(fmt::format(
        "hhmm-svm decoder selection: every candidate failed on the inner groups, e.g. {}",
        candidates.front()["error"].get<std::string>()));
  }
  table = SelectionTable(by_group.size(), std::move(candidates), chosen.emission_weight,
                         chosen.decode, chosen.transition_pseudo_count);
  return chosen;
}

// seed 000: the two-level HHMM trained on the fold's training trials (both
// levels' labels) and decoding its test trials at both levels.
void RunHhmm(const FoldContext& c, const std::map<size_t, FrameMatrix>& frames,
             const HhmmRecognizerOptions& options, DecodeRule decode,
             eval::SegmentationFoldOutcome& result, std::map<size_t, LabelTrack>& predicted,
             std::map<size_t, LabelTrack>& top_predicted) {
  const auto start = Clock::now();
  std::vector<std::map<size_t, LabelTrack>> p, top;
  const HhmmRecognizer model = FitDecodeHhmm(c, frames, c.fold.train, c.fold.test, options,
                                             std::span<const DecodeRule>(&decode, 1), p, top);
  predicted = std::move(p.front());
  top_predicted = std::move(top.front());
  result.fold.seconds["hhmm"] = SecondsSince(start);
  result.fold.details["hhmm"] = model.fit_report();
}

// The features of the fold's trials (fitted on the training trials only,
// seed 001 section 4.3 scaling) and their labels, downsampled when asked
// (after the features: the filters and differences see the whole recording,
// then frames go missing as in seed 000 section 9.1).
FoldFrames MakeFoldFrames(const FoldContext& c, const FrameFeatures& features) {
  const auto& o = c.options;
  FoldFrames f;
  auto add = [&](size_t i, bool train) {
    const Demonstration& d = c.data[i];
    FrameMatrix x = features.Apply(d);
    LabelTrack truth = Truth(d, c.level);
    const LabelTrack* top = o.top_level.empty() ? nullptr : d.FindLabels(o.top_level);
    std::optional<LabelTrack> top_truth;
    if (top != nullptr) top_truth = *top;
    const double target = train ? o.downsampling.train_rate_hz : o.downsampling.test_rate_hz;
    if (target > 0) {
      const std::optional<double> rate = d.primary_stream().rate_hz();
      if (!rate) {
        throw InvalidArgument(fmt::format(
            "demonstration {}: downsampling needs a uniformly sampled stream, found timestamps",
            QuoteFound(d.id)));
      }
      const std::vector<int64_t> keep =
          train ? RandomFrames(truth, top, *rate, target, TrialSeed(o.seed, d.id))
                : RegularFrames(truth.num_frames(), *rate, target);
      x = KeepRows(x, keep);
      truth = KeepFrames(truth, keep);
      if (top_truth) top_truth = KeepFrames(*top_truth, keep);
    }
    f.x.emplace(i, std::move(x));
    f.truth.emplace(i, std::move(truth));
    if (top_truth) f.top_truth.emplace(i, std::move(*top_truth));
  };
  for (size_t i : c.fold.train) add(i, true);
  for (size_t i : c.fold.test) add(i, false);
  return f;
}

eval::SegmentationFoldOutcome RunFold(const FoldContext& context) {
  FoldContext c = context;
  const auto& o = c.options;
  eval::SegmentationFoldOutcome result;
  result.fold.name = c.fold.name;
  io::Json& details = result.fold.details;
  io::Json train_ids = io::Json::array();
  for (size_t i : c.fold.train) train_ids.push_back(c.data[i].id);
  details["train_ids"] = std::move(train_ids);
  for (size_t i : c.fold.test) result.fold.test_ids.push_back(c.data[i].id);

  auto start = Clock::now();
  const FrameFeatures features = FitFrameFeatures(c.data, c.fold.train, o.features);
  const FoldFrames frames = MakeFoldFrames(c, features);
  c.frames = &frames;
  {
    int64_t kept = 0;
    for (size_t i : c.fold.train) kept += frames.truth.at(i).num_frames();
    details["training_frames"] = kept;
  }
  const std::map<size_t, FrameMatrix>& x = frames.x;
  result.fold.seconds["features"] = SecondsSince(start);
  details["features"] = features.ToJson();

  std::map<size_t, LabelTrack> predicted, top_predicted;
  if (NeedsClassifier(o.method)) {
    const FoldInnerGroups groups = MakeInnerGroups(c);
    const bool with_inner = ReadsInnerOutputs(o.method);
    const auto outputs = ClassifierOutputs(c, groups, x, with_inner, details);
    // A cache entry may hold inner SVMs this method did not ask for: its
    // record stays the same whatever ran before.
    for (const auto& [k, v] : outputs->seconds) {
      if (with_inner || k != "inner_svms") result.fold.seconds[k] = v;
    }
    for (const auto& [k, v] : outputs->details.items()) {
      if (with_inner || k != "inner_support_vectors") details[k] = v;
    }
    if (o.method == "svm") {
      for (size_t i : c.fold.test) {
        predicted[i] = LabelTrack(outputs->by_trial.at(c.data[i].id).decisions);
      }
    } else if (o.method == "hhmm-svm") {
      // seed 000 section 8: the SVM's per-frame decisions are the HHMM's
      // level-1 observations -- on the training trials the inner SVMs' that
      // did not train on them (step 3 above), on the test trials the final SVM's.
      std::map<size_t, FrameMatrix> posteriors;
      for (size_t i : c.fold.train) posteriors.emplace(i, PosteriorFrames(*outputs, c.data[i].id));
      for (size_t i : c.fold.test) posteriors.emplace(i, PosteriorFrames(*outputs, c.data[i].id));
      HhmmRecognizerOptions options = HhmmOptionsOf(c);
      HhmmDecoder decoder{options.emission_weight, options.transition_pseudo_count, o.hhmm_decode};
      if (!o.hhmm_decoder_fixed) {
        start = Clock::now();
        decoder = SelectHhmmDecoder(c, posteriors, groups, options, details["hhmm_selection"]);
        result.fold.seconds["hhmm_selection"] = SecondsSince(start);
      }
      options.emission_weight = decoder.emission_weight;
      options.transition_pseudo_count = decoder.transition_pseudo_count;
      RunHhmm(c, posteriors, options, decoder.decode, result, predicted, top_predicted);
    } else {
      std::vector<LabelTrack> truth;
      std::vector<FrameClassifierOutput> train_outputs;
      for (size_t i : c.fold.train) {
        truth.push_back(c.truth(i));
        train_outputs.push_back(outputs->by_trial.at(c.data[i].id));
      }
      internal::FittedDecoder decoder =
          internal::FitDecoder(truth, train_outputs, groups.inner, c.num_actions,
                               c.data.vocabulary(c.level), o.hmm, o.selection);
      if (decoder.selection) details["hmm_selection"] = std::move(*decoder.selection);
      for (const auto& [stage, seconds] : decoder.seconds) result.fold.seconds[stage] = seconds;
      const ClassifierHmm& hmm = decoder.hmm;
      details["hmm"] = hmm.Describe();
      start = Clock::now();
      for (size_t i : c.fold.test) predicted[i] = hmm.Decode(outputs->by_trial.at(c.data[i].id));
      result.fold.seconds["decode"] = SecondsSince(start);
    }
  } else if (o.method == "hhmm") {
    RunHhmm(c, x, HhmmOptionsOf(c), o.hhmm_decode, result, predicted, top_predicted);
  } else {
    GaussianNetworkOptions network = o.network;
    network.emission = o.method == "gmm-hmm-network" ? GaussianEmissionKind::kMixtureDiagonal
                                                     : GaussianEmissionKind::kDiagonal;
    network.seed = o.seed;
    network.reporter = nullptr;
    std::vector<FrameMatrix> train_x;
    std::vector<LabelTrack> truth;
    for (size_t i : c.fold.train) {
      train_x.push_back(x.at(i));
      truth.push_back(c.truth(i));
    }
    start = Clock::now();
    const GaussianHmmNetwork net = GaussianHmmNetwork::Fit(train_x, truth, c.num_actions, network);
    result.fold.seconds["hmm"] = SecondsSince(start);
    details["network"] = net.Describe();
    start = Clock::now();
    for (size_t i : c.fold.test) predicted[i] = net.Decode(View(x.at(i)));
    result.fold.seconds["decode"] = SecondsSince(start);
  }

  std::vector<eval::TrialPrediction> trials;
  for (size_t i : c.fold.test) {
    eval::TrialPrediction p{.id = c.data[i].id, .truth = c.truth(i), .predicted = predicted.at(i)};
    trials.push_back(p);
    result.predictions.emplace_back(i, std::move(p));
  }
  result.fold.scores = eval::ScoreSegmentation(trials, c.data.vocabulary(c.level));
  if (IsTwoLevel(o.method)) {
    std::vector<eval::TrialPrediction> top;
    for (size_t i : c.fold.test) {
      eval::TrialPrediction p{
          .id = c.data[i].id, .truth = c.top_truth(i), .predicted = top_predicted.at(i)};
      top.push_back(p);
      result.top_predictions.emplace_back(i, std::move(p));
    }
    result.top_scores = eval::ScoreSegmentation(top, c.data.vocabulary(o.top_level));
  }
  return result;
}

// --- a fold's outcome between processes (eval under mpirun, docs/distributed.md) --
// CBOR keeps every double's bits; the scores are not sent but recomputed from
// the predictions by the same ScoreSegmentation, so they are the same bits.

io::Json PredictionsToJson(const std::vector<std::pair<size_t, eval::TrialPrediction>>& ps) {
  io::Json j = io::Json::array();
  for (const auto& [index, p] : ps) {
    j.push_back({index, p.id, p.truth.labels(), p.predicted.labels()});
  }
  return j;
}

std::vector<std::pair<size_t, eval::TrialPrediction>> PredictionsFromJson(const io::Json& j) {
  std::vector<std::pair<size_t, eval::TrialPrediction>> ps;
  for (const io::Json& p : j) {
    ps.emplace_back(
        p.at(0).get<size_t>(),
        eval::TrialPrediction{.id = p.at(1).get<std::string>(),
                              .truth = LabelTrack(p.at(2).get<std::vector<int32_t>>()),
                              .predicted = LabelTrack(p.at(3).get<std::vector<int32_t>>())});
  }
  return ps;
}

std::vector<eval::TrialPrediction> TrialsOf(
    const std::vector<std::pair<size_t, eval::TrialPrediction>>& ps) {
  std::vector<eval::TrialPrediction> trials;
  for (const auto& p : ps) trials.push_back(p.second);
  return trials;
}

std::string EncodeOutcome(const eval::SegmentationFoldOutcome& o) {
  const io::Json j = {{"name", o.fold.name},
                      {"test_ids", o.fold.test_ids},
                      {"details", o.fold.details},
                      {"seconds", o.fold.seconds},
                      {"predictions", PredictionsToJson(o.predictions)},
                      {"top_predictions", PredictionsToJson(o.top_predictions)}};
  const std::vector<uint8_t> bytes = io::Json::to_cbor(j);
  return std::string(bytes.begin(), bytes.end());
}

eval::SegmentationFoldOutcome DecodeOutcome(std::string_view bytes,
                                            const LabelVocabulary& vocabulary,
                                            const LabelVocabulary* top_vocabulary) {
  eval::SegmentationFoldOutcome o;
  try {
    const io::Json j = io::Json::from_cbor(bytes.begin(), bytes.end());
    o.fold.name = j.at("name").get<std::string>();
    o.fold.test_ids = j.at("test_ids").get<std::vector<std::string>>();
    o.fold.details = j.at("details");
    o.fold.seconds = j.at("seconds").get<std::map<std::string, double>>();
    o.predictions = PredictionsFromJson(j.at("predictions"));
    o.top_predictions = PredictionsFromJson(j.at("top_predictions"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(
        fmt::format("a fold outcome received from another process is malformed ({})", e.what()));
  }
  o.fold.scores = eval::ScoreSegmentation(TrialsOf(o.predictions), vocabulary);
  if (top_vocabulary != nullptr) {
    o.top_scores = eval::ScoreSegmentation(TrialsOf(o.top_predictions), *top_vocabulary);
  }
  return o;
}

}  // namespace

// --- public -----------------------------------------------------------------------

std::vector<std::string> SegmentationMethodNames() {
  return {"svm", "svm-hmm", "hmm-network", "gmm-hmm-network", "hhmm", "hhmm-svm"};
}

std::vector<std::string> SegmentationProtocolNames() {
  return {"louo", "loso", "kfold:K", "split"};
}

std::shared_ptr<const FoldClassifierOutputs> OutputCache::Find(const std::string& key) {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(key);
  return it == entries_.end() ? nullptr : it->second;
}

void OutputCache::Store(const std::string& key,
                        std::shared_ptr<const FoldClassifierOutputs> outputs) {
  std::lock_guard lock(mutex_);
  entries_[key] = std::move(outputs);
}

ClassifierHmmOptions DefaultClassifierHmmOptions() {
  // JIGSAWS LOUO ablations (docs/results.md section 1): scaled likelihoods beat the confusion
  // matrix for every duration model; fitted durations with emission weight 0.3 maximised accuracy +
  // edit summed over Knot_Tying and Needle_Passing among the fixed Viterbi decoders.
  return {.emission = ClassifierEmissionKind::kScaledLikelihood,
          .decode = DecodeRule::kViterbi,
          .duration = {.model = DurationModel::kFitted},
          .emission_weight = 0.3};
}

DecoderSelection SelectClassifierHmm(std::span<const LabelTrack> truth,
                                     std::span<const FrameClassifierOutput> outputs,
                                     std::span<const int32_t> groups, int32_t num_actions,
                                     const LabelVocabulary& vocabulary,
                                     const DecoderSelectionOptions& options) {
  if (truth.size() != outputs.size() || truth.size() != groups.size()) {
    throw InvalidArgument(fmt::format(
        "decoder selection: expected as many outputs and groups as trials ({}), found {} and {}",
        truth.size(), outputs.size(), groups.size()));
  }
  const std::set<int32_t> distinct(groups.begin(), groups.end());
  if (distinct.size() < 2) {
    throw InvalidArgument(
        fmt::format("decoder selection: expected trials of at least 2 inner groups, found {}",
                    distinct.size()));
  }
  if (options.emission_weights.empty() || options.decodes.empty() ||
      options.transition_pseudo_counts.empty()) {
    throw InvalidArgument(
        "decoder selection: expected at least one emission weight, decode rule and transition "
        "pseudo-count");
  }
  // Per held-out group, its training complement (fixed once for all candidates).
  struct Split {
    std::vector<LabelTrack> truth;
    std::vector<FrameClassifierOutput> outputs;
    std::vector<size_t> held_out;
  };
  std::vector<Split> splits;
  for (int32_t g : distinct) {
    Split s;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (groups[i] == g) {
        s.held_out.push_back(i);
      } else {
        s.truth.push_back(truth[i]);
        s.outputs.push_back(outputs[i]);
      }
    }
    splits.push_back(std::move(s));
  }
  DecoderSelection result;
  io::Json candidates = io::Json::array();
  double best = -1.0;
  for (double weight : options.emission_weights) {
    for (DecodeRule decode : options.decodes) {
      for (double pseudo_count : options.transition_pseudo_counts) {
        ClassifierHmmOptions h = options.base;
        h.emission_weight = weight;
        h.decode = decode;
        h.transition_pseudo_count = pseudo_count;
        std::vector<eval::TrialPrediction> predictions;
        for (const Split& s : splits) {
          const ClassifierHmm hmm = ClassifierHmm::Fit(s.truth, s.outputs, num_actions, h);
          for (size_t i : s.held_out) {
            predictions.push_back(
                {.id = std::to_string(i), .truth = truth[i], .predicted = hmm.Decode(outputs[i])});
          }
        }
        const double score =
            ScoreCandidate(weight, decode, pseudo_count,
                           eval::ScoreSegmentation(predictions, vocabulary), candidates);
        if (score > best) {  // strict: ties keep the earlier candidate
          best = score;
          result.chosen = h;
        }
      }
    }
  }
  result.table =
      SelectionTable(distinct.size(), std::move(candidates), result.chosen.emission_weight,
                     result.chosen.decode, result.chosen.transition_pseudo_count);
  return result;
}

ClassifierEmissionKind ParseEmissionKind(const std::string& text) {
  if (text == "confusion") return ClassifierEmissionKind::kConfusion;
  if (text == "scaled") return ClassifierEmissionKind::kScaledLikelihood;
  throw InvalidArgument(
      fmt::format("emission: expected confusion or scaled, found {}", QuoteFound(text)));
}

DecodeRule ParseDecodeRule(const std::string& text) {
  if (text == "viterbi") return DecodeRule::kViterbi;
  if (text == "posterior") return DecodeRule::kPosterior;
  throw InvalidArgument(
      fmt::format("decode: expected viterbi or posterior, found {}", QuoteFound(text)));
}

DurationOptions ParseDuration(const std::string& text) {
  DurationOptions d;
  if (text == "geometric") {
    d.model = DurationModel::kGeometric;
    return d;
  }
  if (text == "fitted") {
    d.model = DurationModel::kFitted;
    return d;
  }
  const std::string_view prefix = "left-right";
  if (text == prefix) {
    d.model = DurationModel::kLeftToRight;
    return d;
  }
  if (text.starts_with(std::string(prefix) + ":")) {
    int n = 0;
    const char* begin = text.data() + prefix.size() + 1;
    const char* end = text.data() + text.size();
    auto [p, ec] = std::from_chars(begin, end, n);
    if (ec == std::errc() && p == end && n >= 1 && n <= 1000) {
      d.model = DurationModel::kLeftToRight;
      d.states_per_action = n;
      return d;
    }
  }
  throw InvalidArgument(fmt::format(
      "duration: expected geometric, left-right, left-right:N (N >= 1) or fitted, found {}",
      QuoteFound(text)));
}

io::Json SegmentationOptionsToJson(const SegmentationEvalOptions& o) {
  io::Json j = {{"method", o.method},
                {"protocol", o.protocol},
                {"level", o.level},
                {"features", FeatureOptionsToJson(o.features)},
                {"seed", o.seed}};
  if (NeedsClassifier(o.method)) {
    j["subsample"] = o.subsample;
    j["grid"] = {
        {"c", o.grid.c_values}, {"gamma_factors", o.grid.gamma_factors}, {"folds", o.grid.folds}};
  }
  if (o.method == "svm-hmm") {
    const ClassifierHmmOptions h = o.hmm ? *o.hmm : o.selection.base;
    const char* durations[] = {"geometric", "left-right", "fitted"};
    j["hmm"] = {
        {"emission", h.emission == ClassifierEmissionKind::kConfusion ? "confusion" : "scaled"},
        {"duration", durations[static_cast<int>(h.duration.model)]},
        {"states_per_action", h.duration.states_per_action},
        {"max_states", h.duration.max_states},
        {"emission_pseudo_count", h.emission_pseudo_count},
        {"best_configuration", !o.hmm.has_value()}};
    if (o.hmm) {
      j["hmm"]["transition_pseudo_count"] = h.transition_pseudo_count;
      j["hmm"]["emission_weight"] = h.emission_weight;
      j["hmm"]["decode"] = DecodeRuleName(h.decode);
    } else {
      io::Json decodes = io::Json::array();
      for (DecodeRule r : o.selection.decodes) decodes.push_back(DecodeRuleName(r));
      j["hmm"]["selected_per_fold"] = {
          {"emission_weights", o.selection.emission_weights},
          {"decodes", std::move(decodes)},
          {"transition_pseudo_counts", o.selection.transition_pseudo_counts}};
    }
  }
  if (o.downsampling.train_rate_hz > 0 || o.downsampling.test_rate_hz > 0) {
    j["downsampling"] = {{"train_rate_hz", o.downsampling.train_rate_hz},
                         {"test_rate_hz", o.downsampling.test_rate_hz}};
  }
  if (IsTwoLevel(o.method)) {
    const HhmmRecognizerOptions& h = o.hhmm;
    j["top_level"] = o.top_level;
    j["hhmm"] = {{"emission", o.method == "hhmm-svm" ? std::string("scaled-posterior")
                                                     : HhmmEmissionName(h.emission)},
                 {"shared", h.layout.auto_shared ? io::Json("auto") : io::Json(h.layout.shared)},
                 {"primitive_states", h.layout.primitive_states},
                 {"fitted_states", h.layout.fitted_states},
                 {"iterations", h.iterations},
                 {"semi_supervised", h.semi_supervised},
                 {"variance_floor", h.variance_floor},
                 {"transition_pseudo_count", h.transition_pseudo_count},
                 {"top_pseudo_count", h.top_pseudo_count},
                 {"symbol_pseudo_count", h.symbol_pseudo_count},
                 {"complete_trials", h.complete_trials}};
    j["hhmm"]["decode"] = DecodeRuleName(o.hhmm_decode);
    if (o.method == "hhmm-svm") {
      j["hhmm"]["decoder"] = o.hhmm_decoder_fixed ? "fixed" : "selected per fold";
      j["hhmm"]["emission_weight"] = h.emission_weight;
      j["hhmm"]["probability_floor"] = h.probability_floor;
    }
  }
  if (o.method == "hmm-network" || o.method == "gmm-hmm-network") {
    const auto& n = o.network;
    j["network"] = {{"min_states", n.min_states},
                    {"max_states", n.max_states},
                    {"max_jump", n.max_jump},
                    {"iterations", n.iterations},
                    {"mixture_components", n.mixture_components},
                    {"variance_floor", n.variance_floor}};
  }
  return j;
}

eval::SegmentationResult EvaluateSegmentation(const Dataset& dataset,
                                              const SegmentationEvalOptions& options) {
  const auto total_start = Clock::now();
  const auto methods = SegmentationMethodNames();
  if (std::find(methods.begin(), methods.end(), options.method) == methods.end()) {
    throw InvalidArgument(fmt::format("method: expected one of {}, found {}",
                                      fmt::join(methods, ", "), QuoteFound(options.method)));
  }
  if (options.subsample < 1) {
    throw InvalidArgument(
        fmt::format("subsample: expected an integer >= 1, found {}", options.subsample));
  }
  FeaturePipelineSpec(options.features);  // Validates the feature options up front.
  for (const auto& [name, rate] : {std::pair("train rate", options.downsampling.train_rate_hz),
                                   std::pair("test rate", options.downsampling.test_rate_hz)}) {
    if (!(rate >= 0 && rate <= 1e6)) {
      throw InvalidArgument(
          fmt::format("downsampling {}: expected a rate in [0, 1e6] Hz, found {}", name, rate));
    }
  }
  const LabelVocabulary& vocabulary = dataset.vocabulary(options.level);

  std::vector<size_t> scorable;
  for (size_t i = 0; i < dataset.size(); ++i) {
    if (HasLabelledFrame(dataset[i], options.level)) scorable.push_back(i);
  }
  if (scorable.size() < 2) {
    throw InvalidArgument(fmt::format(
        "dataset {}: expected at least 2 demonstrations with labels at level {}, found {}",
        QuoteFound(dataset.name()), QuoteFound(options.level), scorable.size()));
  }
  if (IsTwoLevel(options.method)) {
    if (options.top_level.empty()) {
      throw InvalidArgument(
          fmt::format("method {}: expected a top level (the activities above level {}), found none",
                      options.method, QuoteFound(options.level)));
    }
    if (options.top_level == options.level) {
      throw InvalidArgument(fmt::format("top level: expected a level other than {}, found {}",
                                        QuoteFound(options.level), QuoteFound(options.top_level)));
    }
    dataset.vocabulary(options.top_level);  // Throws for a level the dataset lacks.
    for (size_t i : scorable) {
      if (dataset[i].FindLabels(options.top_level) == nullptr) {
        throw InvalidArgument(
            fmt::format("demonstration {}: expected labels at the top level {}, found none",
                        QuoteFound(dataset[i].id), QuoteFound(options.top_level)));
      }
    }
  }
  const Dataset data = dataset.Subset(scorable);
  const std::vector<Fold> folds = eval::ProtocolFolds(
      data, options.protocol, SegmentationProtocolNames(), {.seed = options.seed});

  OutputCache local(options.cache_dir);
  OutputCache& cache = options.cache != nullptr ? *options.cache : local;
  if (!options.cache_dir.empty()) std::filesystem::create_directories(options.cache_dir);
  if (options.cache != nullptr && cache.directory() != options.cache_dir) {
    throw InvalidArgument("cache: the shared OutputCache's directory differs from cache_dir");
  }

  const auto num_actions = static_cast<int32_t>(vocabulary.size());
  // One fold per job, each sequential inside; the outcomes are combined in
  // fold order, so the thread count cannot change them. The stages inside a
  // fold overlap with other folds' stages, so the wall clock is taken here on
  // the calling thread around the whole parallel run ("folds"); the folds'
  // own stage times stay in folds[].seconds.
  const auto folds_start = Clock::now();
  std::vector<eval::SegmentationFoldOutcome> outcomes = eval::RunFolds(
      folds,
      {.threads = options.threads,
       .reporter = options.reporter,
       .task = "fold",
       .communicator = options.communicator},
      [&](const Fold& fold) {
        return RunFold({.data = data,
                        .fold = fold,
                        .options = options,
                        .level = options.level,
                        .num_actions = num_actions,
                        .cache = cache});
      },
      EncodeOutcome,
      [&](std::string_view bytes, const Fold&) {
        return DecodeOutcome(
            bytes, data.vocabulary(options.level),
            IsTwoLevel(options.method) ? &data.vocabulary(options.top_level) : nullptr);
      });
  const double folds_seconds = SecondsSince(folds_start);

  eval::SegmentationResult result;
  result.dataset = dataset.name();
  result.method = options.method;
  result.configuration = SegmentationOptionsToJson(options);
  result.protocol = options.protocol;
  result.level = options.level;
  result.vocabulary = vocabulary;
  if (IsTwoLevel(options.method)) {
    result.top_level = eval::SegmentationLevelResult{
        .level = options.top_level, .vocabulary = dataset.vocabulary(options.top_level)};
  }
  eval::CombineFolds(std::move(outcomes), result);
  result.seconds["folds"] = folds_seconds;
  result.seconds["total"] = SecondsSince(total_start);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  result.provenance = CurrentProvenance(options.command_line, options.seed, threads,
                                        options.communicator ? options.communicator->size() : 1);
  return result;
}

}  // namespace apprentice::recognition
