// SPDX-License-Identifier: Apache-2.0
// The seed-001 recogniser as a model (svm_hmm_recognizer.h) and the steps it
// shares with the evaluation runner's svm-hmm folds (svm_hmm_steps.h).
// Design notes: docs/recognition.md, "Saving and running a recogniser".
#include "apprentice/recognition/svm_hmm_recognizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/io/file.h"
#include "apprentice/io/svm_file.h"
#include "apprentice/models/online_viterbi.h"

#include "classifier_hmm_state.h"
#include "svm_hmm_steps.h"

namespace apprentice::recognition {

namespace internal {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ConstFramesView View(const FrameMatrix& x) { return ConstFramesView(x.data(), x.rows(), x.cols()); }

}  // namespace

InnerGroups MakeInnerGroups(const std::vector<std::vector<std::string>>& candidates, int grid_folds,
                            const std::string& what) {
  static const char* const kBy[] = {"subjects", "trials", "demonstrations"};
  InnerGroups g;
  for (size_t c = 0; c < candidates.size(); ++c) {
    g.by = kBy[std::min<size_t>(c, 2)];
    const std::set<std::string> names(candidates[c].begin(), candidates[c].end());
    g.names.assign(names.begin(), names.end());
    g.rank.clear();
    for (const std::string& name : candidates[c]) {
      g.rank.push_back(static_cast<int32_t>(std::lower_bound(g.names.begin(), g.names.end(), name) -
                                            g.names.begin()));
    }
    if (g.names.size() >= 2) break;
  }
  g.folds = std::min<int>(grid_folds, static_cast<int>(g.names.size()));
  if (g.folds < 2) {
    throw InvalidArgument(
        fmt::format("{}: expected at least 2 training demonstrations for the grouped inner "
                    "cross-validation, found {}",
                    what, g.names.size()));
  }
  return g;
}

classify::SvmTrainingSet SvmTrainingSetOf(std::span<const FrameMatrix* const> x,
                                          std::span<const LabelTrack* const> truth,
                                          const InnerGroups& groups, int subsample,
                                          int32_t num_classes) {
  classify::SvmTrainingSet set;
  set.num_classes = num_classes;
  std::vector<std::pair<size_t, Eigen::Index>> rows;
  for (size_t p = 0; p < truth.size(); ++p) {
    const LabelTrack& track = *truth[p];
    for (Eigen::Index t : classify::SubsampleIndices(track.num_frames(), subsample)) {
      if (track[t] != kUnlabelled) rows.emplace_back(p, t);
    }
  }
  set.features.resize(static_cast<Eigen::Index>(rows.size()), x.front()->cols());
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto [p, t] = rows[r];
    set.features.row(static_cast<Eigen::Index>(r)) = x[p]->row(t);
    set.labels.push_back((*truth[p])[t]);
    set.groups.push_back(groups.rank[p]);
  }
  return set;
}

classify::GridOptions FoldGridOptions(const classify::GridOptions& grid, const InnerGroups& groups,
                                      uint64_t seed) {
  classify::GridOptions g = grid;
  g.folds = groups.folds;
  g.svm.seed = seed;
  g.svm.reporter = nullptr;
  g.reporter = nullptr;
  return g;
}

classify::SvmOptions FinalSvmOptions(const classify::GridOptions& fold_grid) {
  classify::SvmOptions o = fold_grid.svm;
  o.probability = true;
  return o;
}

namespace {

// The SVM on rows `keep` of `set`, Platt on grouped folds of its own frames;
// with one group left its rows alternate (by their row in `set`) between two.
classify::Svm TrainOnRows(const classify::SvmTrainingSet& set, std::span<const Eigen::Index> keep,
                          const classify::SvmParameters& parameters,
                          const classify::SvmOptions& svm_options) {
  classify::SvmTrainingSet sub;
  sub.num_classes = set.num_classes;
  sub.features = set.features(keep, Eigen::all);
  std::set<int32_t> sub_groups;
  for (Eigen::Index r : keep) {
    sub.labels.push_back(set.labels[static_cast<size_t>(r)]);
    sub.groups.push_back(set.groups[static_cast<size_t>(r)]);
    sub_groups.insert(set.groups[static_cast<size_t>(r)]);
  }
  classify::SvmOptions options = svm_options;
  if (sub_groups.size() < 2) {
    // One subject left: its trials become the Platt fit's groups.
    sub.groups.clear();
    for (Eigen::Index r : keep) sub.groups.push_back(static_cast<int32_t>(r % 2));
    options.probability_folds = 2;
  } else {
    options.probability_folds = std::min<int>(3, static_cast<int>(sub_groups.size()));
  }
  return classify::TrainSvm(sub, parameters, options);
}

}  // namespace

classify::Svm TrainSvmWithOwnPlatt(classify::SvmTrainingSet set,
                                   const classify::SvmParameters& parameters,
                                   const classify::SvmOptions& svm_options) {
  std::vector<Eigen::Index> all(set.labels.size());
  for (size_t r = 0; r < all.size(); ++r) all[r] = static_cast<Eigen::Index>(r);
  return TrainOnRows(set, all, parameters, svm_options);
}

io::Json GridTable(const classify::GridSearchResult& grid) {
  io::Json cells = io::Json::array();
  for (const auto& cell : grid.cells) {
    cells.push_back(
        {{"c", cell.parameters.c}, {"gamma", cell.parameters.gamma}, {"accuracy", cell.accuracy}});
  }
  return cells;
}

FrameClassifierOutput Classify(const classify::Svm& svm, const FrameMatrix& x) {
  classify::Svm::Classified c = svm.Classify(View(x));
  const Eigen::VectorXi& d = c.decisions;
  return {.decisions = std::vector<int32_t>(d.data(), d.data() + d.size()),
          .probabilities = std::move(c.probabilities)};
}

std::vector<FrameClassifierOutput> InnerSvmOutputs(const InnerGroups& groups,
                                                   const classify::SvmTrainingSet& set,
                                                   const classify::SvmParameters& best,
                                                   const classify::SvmOptions& svm_options,
                                                   std::span<const FrameMatrix* const> x,
                                                   io::Json& support_vectors) {
  const int inner = groups.folds;
  std::vector<FrameClassifierOutput> out(x.size());
  support_vectors = io::Json::array();
  for (int k = 0; k < inner; ++k) {
    std::vector<Eigen::Index> keep;
    for (size_t r = 0; r < set.groups.size(); ++r) {
      if (set.groups[r] % inner != k) keep.push_back(static_cast<Eigen::Index>(r));
    }
    const classify::Svm svm = TrainOnRows(set, keep, best, svm_options);
    support_vectors.push_back(svm.num_support_vectors());
    for (size_t p = 0; p < x.size(); ++p) {
      if (groups.Fold(p) == k) out[p] = Classify(svm, *x[p]);
    }
  }
  return out;
}

FittedDecoder FitDecoder(std::span<const LabelTrack> truth,
                         std::span<const FrameClassifierOutput> outputs, const InnerGroups& groups,
                         int32_t num_actions, const LabelVocabulary& vocabulary,
                         const std::optional<ClassifierHmmOptions>& fixed,
                         const DecoderSelectionOptions& selection) {
  std::map<std::string, double> seconds;
  std::optional<io::Json> table;
  auto start = Clock::now();
  ClassifierHmmOptions options;
  if (fixed) {
    options = *fixed;
  } else {
    // The bare method: the decoder's weight, decode rule and pseudo-count
    // chosen on the training trials' out-of-group outputs only.
    std::vector<int32_t> folds;
    for (size_t p = 0; p < truth.size(); ++p) folds.push_back(groups.Fold(p));
    DecoderSelection chosen =
        SelectClassifierHmm(truth, outputs, folds, num_actions, vocabulary, selection);
    options = chosen.chosen;
    table = std::move(chosen.table);
    seconds["hmm_selection"] = SecondsSince(start);
    start = Clock::now();
  }
  ClassifierHmm hmm = ClassifierHmm::Fit(truth, outputs, num_actions, options);
  seconds["hmm"] = SecondsSince(start);
  return {.hmm = std::move(hmm), .selection = std::move(table), .seconds = std::move(seconds)};
}

}  // namespace internal

using namespace internal;

// --- the recogniser ----------------------------------------------------------------

struct SvmHmmRecognizer::State {
  std::shared_ptr<const FrameFeatures> features;
  classify::Svm svm;
  ClassifierHmm hmm;
  LabelVocabulary labels;
  std::string level;
  io::Json details;
};

SvmHmmRecognizer::SvmHmmRecognizer(std::shared_ptr<const FrameFeatures> features, classify::Svm svm,
                                   ClassifierHmm hmm, LabelVocabulary labels, std::string level,
                                   io::Json details) {
  if (!svm.has_probabilities()) {
    throw InvalidArgument("svm-hmm recogniser: expected an SVM with Platt probabilities");
  }
  if (svm.num_classes() != labels.size() || hmm.num_actions() != labels.size()) {
    throw InvalidArgument(fmt::format(
        "svm-hmm recogniser: expected as many SVM classes and HMM actions as labels ({}), found "
        "{} and {}",
        labels.size(), svm.num_classes(), hmm.num_actions()));
  }
  if (features != nullptr && features->dimension() != svm.dimension()) {
    throw InvalidArgument(fmt::format(
        "svm-hmm recogniser: expected the SVM's dimension to be the features' ({}), found {}",
        features->dimension(), svm.dimension()));
  }
  state_ = std::make_shared<const State>(State{.features = std::move(features),
                                               .svm = std::move(svm),
                                               .hmm = std::move(hmm),
                                               .labels = std::move(labels),
                                               .level = std::move(level),
                                               .details = std::move(details)});
}

SvmHmmRecognition SvmHmmRecognizer::Recognize(const Demonstration& demonstration,
                                              bool posteriors) const {
  if (state_->features == nullptr) {
    throw InvalidArgument(
        "svm-hmm recogniser: fitted on feature frames, so it has no pipeline to apply to a "
        "demonstration; give it feature frames (RecognizeFeatures)");
  }
  const FrameMatrix x = state_->features->Apply(demonstration);
  return RecognizeFeatures(View(x), posteriors);
}

SvmHmmRecognition SvmHmmRecognizer::RecognizeFeatures(ConstFramesView features,
                                                      bool posteriors) const {
  SvmHmmRecognition r;
  classify::Svm::Classified c = state_->svm.Classify(features);
  const Eigen::VectorXi& d = c.decisions;
  r.svm = {.decisions = std::vector<int32_t>(d.data(), d.data() + d.size()),
           .probabilities = std::move(c.probabilities)};
  r.labels = state_->hmm.Decode(r.svm);
  if (posteriors) r.posteriors = state_->hmm.ActionPosteriors(r.svm);
  return r;
}

const std::shared_ptr<const FrameFeatures>& SvmHmmRecognizer::features() const {
  return state_->features;
}
const classify::Svm& SvmHmmRecognizer::svm() const { return state_->svm; }
const ClassifierHmm& SvmHmmRecognizer::hmm() const { return state_->hmm; }
const LabelVocabulary& SvmHmmRecognizer::labels() const { return state_->labels; }
const std::string& SvmHmmRecognizer::level() const { return state_->level; }
const io::Json& SvmHmmRecognizer::details() const { return state_->details; }
Eigen::Index SvmHmmRecognizer::dimension() const { return state_->svm.dimension(); }

// --- fitting -----------------------------------------------------------------------

namespace {

void CheckOptions(const SvmHmmOptions& options) {
  if (options.subsample < 1) {
    throw InvalidArgument(
        fmt::format("subsample: expected an integer >= 1, found {}", options.subsample));
  }
}

// Steps 2-3 of evaluation.h on training trials with features: the final SVM
// (grid or fixed parameters), the inner SVMs' outputs, the decoder.
SvmHmmRecognizer FitOnFeatures(std::span<const FrameMatrix* const> x,
                               std::span<const LabelTrack* const> truth, const InnerGroups& groups,
                               const LabelVocabulary& labels,
                               std::shared_ptr<const FrameFeatures> features,
                               const SvmHmmOptions& options, io::Json details, Reporter* reporter) {
  const int32_t num_actions = labels.size();
  const classify::SvmTrainingSet set =
      SvmTrainingSetOf(x, truth, groups, options.subsample, num_actions);
  details["svm_training_frames"] = set.labels.size();
  details["training_subjects"] = groups.names;
  if (groups.by != "subjects") details["inner_groups"] = groups.by;
  const classify::GridOptions grid = FoldGridOptions(options.grid, groups, options.seed);
  const classify::SvmOptions svm_options = FinalSvmOptions(grid);
  ProgressTo(reporter, "svm-hmm fit", 0, 3);
  classify::SvmParameters best;
  std::optional<classify::Svm> svm;
  if (options.svm) {
    best = *options.svm;
    svm = TrainSvmWithOwnPlatt(set, best, svm_options);
  } else {
    const classify::GridSearchResult g = classify::GridSearch(set, grid);
    details["grid"] = GridTable(g);
    best = g.best;
    // The final SVM, with Platt sigmoids on the grid's out-of-fold decision values.
    svm = classify::TrainSvm(set, g.best, svm_options, &g);
  }
  details["c"] = best.c;
  details["gamma"] = best.gamma;
  details["support_vectors"] = svm->num_support_vectors();
  ProgressTo(reporter, "svm-hmm fit", 1, 3);
  io::Json inner_sv;
  const std::vector<FrameClassifierOutput> outputs =
      InnerSvmOutputs(groups, set, best, svm_options, x, inner_sv);
  details["inner_support_vectors"] = std::move(inner_sv);
  ProgressTo(reporter, "svm-hmm fit", 2, 3);
  std::vector<LabelTrack> tracks;
  for (const LabelTrack* t : truth) tracks.push_back(*t);
  FittedDecoder decoder =
      FitDecoder(tracks, outputs, groups, num_actions, labels, options.hmm, options.selection);
  if (decoder.selection) details["hmm_selection"] = std::move(*decoder.selection);
  details["hmm"] = decoder.hmm.Describe();
  ProgressTo(reporter, "svm-hmm fit", 3, 3);
  return SvmHmmRecognizer(std::move(features), std::move(*svm), std::move(decoder.hmm), labels,
                          options.level, std::move(details));
}

}  // namespace

SvmHmmRecognizer FitSvmHmmRecognizer(const Dataset& dataset, const std::vector<size_t>& train,
                                     const SvmHmmOptions& options, Reporter* reporter) {
  CheckOptions(options);
  const LabelVocabulary& labels = dataset.vocabulary(options.level);
  std::vector<size_t> used;
  for (size_t i : train) {
    if (i >= dataset.size()) {
      throw InvalidArgument(
          fmt::format("training demonstration {}: expected an index below {}", i, dataset.size()));
    }
    const LabelTrack* t = dataset[i].FindLabels(options.level);
    if (t != nullptr &&
        std::ranges::any_of(t->labels(), [](int32_t v) { return v != kUnlabelled; })) {
      used.push_back(i);
    }
  }
  if (used.size() < 2) {
    throw InvalidArgument(fmt::format(
        "dataset {}: expected at least 2 training demonstrations with labels at level {}, found {}",
        QuoteFound(dataset.name()), QuoteFound(options.level), used.size()));
  }
  // The inner groups' namings as the evaluation runner's (evaluation.h step 3).
  std::vector<std::vector<std::string>> names(3);
  for (size_t i : used) {
    const Demonstration& d = dataset[i];
    names[0].push_back(d.subject.empty() ? "id:" + d.id : d.subject);
    names[1].push_back(d.trial ? fmt::format("trial:{}", *d.trial) : "id:" + d.id);
    names[2].push_back("id:" + d.id);
  }
  const InnerGroups groups = MakeInnerGroups(names, options.grid.folds, "svm-hmm fit");
  auto features =
      std::make_shared<const FrameFeatures>(FitFrameFeatures(dataset, used, options.features));
  std::vector<FrameMatrix> x;
  std::vector<const FrameMatrix*> xp;
  std::vector<const LabelTrack*> truth;
  io::Json ids = io::Json::array();
  x.reserve(used.size());
  for (size_t i : used) {
    x.push_back(features->Apply(dataset[i]));
    xp.push_back(&x.back());
    truth.push_back(dataset[i].FindLabels(options.level));
    ids.push_back(dataset[i].id);
  }
  io::Json details = {{"dataset", dataset.name()}, {"train_ids", std::move(ids)}};
  details["features"] = features->ToJson();
  return FitOnFeatures(xp, truth, groups, labels, std::move(features), options, std::move(details),
                       reporter);
}

SvmHmmRecognizer FitSvmHmmRecognizer(const Dataset& dataset, const SvmHmmOptions& options,
                                     Reporter* reporter) {
  std::vector<size_t> all(dataset.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  return FitSvmHmmRecognizer(dataset, all, options, reporter);
}

SvmHmmRecognizer FitSvmHmmRecognizer(const SvmHmmTrainingTrials& trials,
                                     const LabelVocabulary& labels, const SvmHmmOptions& options,
                                     Reporter* reporter) {
  CheckOptions(options);
  const size_t n = trials.features.size();
  if (n < 2 || trials.truth.size() != n || (!trials.groups.empty() && trials.groups.size() != n)) {
    throw InvalidArgument(fmt::format(
        "svm-hmm fit: expected at least 2 trials with one label track (and one group, if any) "
        "each, found {} feature matrices, {} label tracks and {} groups",
        n, trials.truth.size(), trials.groups.size()));
  }
  if (labels.size() < 1) throw InvalidArgument("svm-hmm fit: expected at least one label");
  std::vector<const FrameMatrix*> xp;
  std::vector<const LabelTrack*> truth;
  std::vector<std::vector<std::string>> names(2);
  for (size_t p = 0; p < n; ++p) {
    const FrameMatrix& x = trials.features[p];
    if (x.rows() != trials.truth[p].num_frames() || x.cols() != trials.features[0].cols()) {
      throw InvalidArgument(fmt::format(
          "trial {}: expected {} labels and {} feature columns, found {} frames x {} columns and "
          "{} labels",
          p, x.rows(), trials.features[0].cols(), x.rows(), x.cols(),
          trials.truth[p].num_frames()));
    }
    trials.truth[p].CheckIds(labels.size());
    xp.push_back(&x);
    truth.push_back(&trials.truth[p]);
    names[0].push_back(trials.groups.empty() ? fmt::format("trial:{}", p) : trials.groups[p]);
    names[1].push_back(fmt::format("trial:{}", p));
  }
  const InnerGroups groups = MakeInnerGroups(names, options.grid.folds, "svm-hmm fit");
  return FitOnFeatures(xp, truth, groups, labels, nullptr, options, io::Json::object(), reporter);
}

// --- streaming ---------------------------------------------------------------------

struct SvmHmmStream::Impl {
  Impl(const SvmHmmRecognizer& r, int64_t lag)
      : recognizer(r), viterbi(r.hmm().state().topology->chain(), lag) {}
  SvmHmmRecognizer recognizer;  // A copy: keeps the shared state (and its chain) alive.
  models::FixedLagViterbi viterbi;
  int32_t Action(int32_t state) const {
    return recognizer.hmm().state().state_action[static_cast<size_t>(state)];
  }
};

SvmHmmStream::SvmHmmStream(const SvmHmmRecognizer& recognizer, int64_t lag)
    : impl_(std::make_unique<Impl>(recognizer, lag)) {}
SvmHmmStream::~SvmHmmStream() = default;
SvmHmmStream::SvmHmmStream(SvmHmmStream&&) noexcept = default;
SvmHmmStream& SvmHmmStream::operator=(SvmHmmStream&&) noexcept = default;

std::optional<int32_t> SvmHmmStream::Push(std::span<const double> features) {
  const SvmHmmRecognizer& r = impl_->recognizer;
  if (static_cast<Eigen::Index>(features.size()) != r.dimension()) {
    throw InvalidArgument(fmt::format("svm-hmm stream: expected a frame of {} features, found {}",
                                      r.dimension(), features.size()));
  }
  const ConstFramesView frame(features.data(), 1, r.dimension());
  classify::Svm::Classified c = r.svm().Classify(frame);
  const FrameClassifierOutput out{.decisions = {c.decisions(0)},
                                  .probabilities = std::move(c.probabilities)};
  const models::LogLikelihoodMatrix loglik = StateLogLikelihoods(r.hmm().state(), out);
  const std::optional<int32_t> state = impl_->viterbi.Push(loglik.row(0).transpose());
  if (!state) return std::nullopt;
  return impl_->Action(*state);
}

std::vector<int32_t> SvmHmmStream::Finish() {
  std::vector<int32_t> states = impl_->viterbi.Finish();
  for (int32_t& s : states) s = impl_->Action(s);
  return states;
}

void SvmHmmStream::Reset() { impl_->viterbi.Reset(); }
int64_t SvmHmmStream::lag() const { return impl_->viterbi.lag(); }
int64_t SvmHmmStream::frames() const { return impl_->viterbi.frames(); }

// --- the model file ----------------------------------------------------------------

namespace {

const char* EmissionName(ClassifierEmissionKind k) {
  return k == ClassifierEmissionKind::kConfusion ? "confusion" : "scaled";
}
const char* DurationModelName(DurationModel m) {
  switch (m) {
    case DurationModel::kGeometric:
      return "geometric";
    case DurationModel::kLeftToRight:
      return "left-right";
    case DurationModel::kFitted:
      break;
  }
  return "fitted";
}

io::Json HmmToJson(const ClassifierHmmParameters& p) {
  const ClassifierHmmOptions& o = p.options;
  io::Json j;
  j["emission"] = EmissionName(o.emission);
  j["decode"] = DecodeRuleName(o.decode);
  j["duration"] = {{"model", DurationModelName(o.duration.model)},
                   {"states_per_action", o.duration.states_per_action},
                   {"max_states", o.duration.max_states},
                   {"min_self_loop", io::FiniteNumber(o.duration.min_self_loop, "min self-loop")}};
  j["transition_pseudo_count"] =
      io::FiniteNumber(o.transition_pseudo_count, "transition pseudo-count");
  j["emission_pseudo_count"] = io::FiniteNumber(o.emission_pseudo_count, "emission pseudo-count");
  j["emission_weight"] = io::FiniteNumber(o.emission_weight, "emission weight");
  j["probability_floor"] = io::FiniteNumber(o.probability_floor, "probability floor");
  j["initial"] = io::VectorToJson(p.initial, "initial");
  j["transitions"] = io::MatrixToJson(p.transitions, "transitions");
  io::Json actions = io::Json::array();
  for (const auto& a : p.actions) {
    actions.push_back(
        {{"states", a.states},
         {"self_loop", io::FiniteNumber(a.self_loop, "self-loop")},
         {"runs", a.runs},
         {"mean_duration", io::FiniteNumber(a.mean_duration, "mean duration")},
         {"duration_variance", io::FiniteNumber(a.duration_variance, "duration variance")}});
  }
  j["actions"] = std::move(actions);
  if (o.emission == ClassifierEmissionKind::kConfusion) {
    j["confusion"] = io::MatrixToJson(p.confusion, "confusion");
  } else {
    j["priors"] = io::VectorToJson(p.priors, "priors");
  }
  return j;
}

template <typename T>
T Choice(const io::JsonValue& v, std::initializer_list<std::pair<const char*, T>> choices) {
  const std::string s = v.String();
  std::string names;
  for (const auto& [name, value] : choices) {
    if (s == name) return value;
    names += fmt::format("{}{}", names.empty() ? "" : ", ", name);
  }
  v.Fail(fmt::format("expected one of {}, found {}", names, QuoteFound(s)));
}

ClassifierHmm HmmFromJson(const io::JsonValue& j) {
  j.CheckKeys({"emission", "decode", "duration", "transition_pseudo_count", "emission_pseudo_count",
               "emission_weight", "probability_floor", "initial", "transitions", "actions",
               "confusion", "priors"});
  ClassifierHmmParameters p;
  ClassifierHmmOptions& o = p.options;
  o.emission = Choice<ClassifierEmissionKind>(
      j.At("emission"), {{"confusion", ClassifierEmissionKind::kConfusion},
                         {"scaled", ClassifierEmissionKind::kScaledLikelihood}});
  o.decode = Choice<DecodeRule>(
      j.At("decode"), {{"viterbi", DecodeRule::kViterbi}, {"posterior", DecodeRule::kPosterior}});
  const io::JsonValue d = j.At("duration");
  d.CheckKeys({"model", "states_per_action", "max_states", "min_self_loop"});
  o.duration.model =
      Choice<DurationModel>(d.At("model"), {{"geometric", DurationModel::kGeometric},
                                            {"left-right", DurationModel::kLeftToRight},
                                            {"fitted", DurationModel::kFitted}});
  o.duration.states_per_action = static_cast<int>(d.At("states_per_action").Int(1, 1000000));
  o.duration.max_states = static_cast<int>(d.At("max_states").Int(1, 1000000));
  o.duration.min_self_loop = d.At("min_self_loop").Number();
  o.transition_pseudo_count = j.At("transition_pseudo_count").Number();
  o.emission_pseudo_count = j.At("emission_pseudo_count").Number();
  o.emission_weight = j.At("emission_weight").Number();
  o.probability_floor = j.At("probability_floor").Number();
  const io::JsonValue actions = j.At("actions");
  const size_t k = actions.ArraySize();
  if (k < 1 || k > static_cast<size_t>(kMaxClassifierHmmStates)) {
    actions.Fail(fmt::format("expected 1 to {} actions, found {}", kMaxClassifierHmmStates, k));
  }
  p.num_actions = static_cast<int32_t>(k);
  for (size_t a = 0; a < k; ++a) {
    const io::JsonValue x = actions.At(a);
    x.CheckKeys({"states", "self_loop", "runs", "mean_duration", "duration_variance"});
    p.actions.push_back({.states = static_cast<int>(x.At("states").Int(1, kMaxClassifierHmmStates)),
                         .self_loop = x.At("self_loop").Number(),
                         .runs = x.At("runs").Int(0),
                         .mean_duration = x.At("mean_duration").Number(),
                         .duration_variance = x.At("duration_variance").Number()});
  }
  const auto n = static_cast<Eigen::Index>(k);
  p.initial = j.At("initial").Vector(n);
  p.transitions = j.At("transitions").Matrix(n, n);
  if (o.emission == ClassifierEmissionKind::kConfusion) {
    p.confusion = j.At("confusion").StochasticMatrix(n, n);
    if (j.Find("priors")) j.At("priors").Fail("expected no priors with the confusion emission");
  } else {
    p.priors = j.At("priors").Vector(n);
    if (j.Find("confusion")) {
      j.At("confusion").Fail("expected no confusion matrix with the scaled emission");
    }
  }
  try {
    return ClassifierHmm::FromParameters(p);
  } catch (const InvalidArgument& e) {
    j.Fail(e.what());
  }
}

}  // namespace

io::Json SvmHmmRecognizerToJson(const SvmHmmRecognizer& r, const Provenance& provenance) {
  io::Json j = io::ModelEnvelope(kSvmHmmRecognizerKind, kSvmHmmRecognizerVersion, provenance);
  j["level"] = r.level();
  j["labels"] = r.labels().names();
  j["features"] = r.features() ? r.features()->ToJson() : io::Json(nullptr);
  j["svm"] = io::SvmToJson(r.svm());
  j["hmm"] = HmmToJson(r.hmm().Parameters());
  j["fit"] = r.details();
  return j;
}

SvmHmmRecognizerFile ParseSvmHmmRecognizer(std::string_view text, std::string file) {
  const io::JsonDocument doc = io::ParseJson(text, std::move(file));
  const io::JsonValue root = doc.root();
  io::ModelHeader header =
      io::ReadModelHeader(root, kSvmHmmRecognizerKind, kSvmHmmRecognizerVersion);
  root.CheckKeys({"format", "version", "kind", "provenance", "level", "labels", "features", "svm",
                  "hmm", "fit"});
  const std::string level = root.At("level").Name();
  const io::JsonValue labels_json = root.At("labels");
  LabelVocabulary labels;
  try {
    labels = LabelVocabulary(labels_json.Strings());
  } catch (const InvalidArgument& e) {
    labels_json.Fail(e.what());
  }
  std::shared_ptr<const FrameFeatures> features;
  if (const auto f = root.Find("features")) {
    f->CheckKeys({"options", "pipeline"});
    FeatureOptions options = FeatureOptionsFromJson(f->At("options"));
    features::Pipeline pipeline = features::PipelineFromJson(f->At("pipeline"));
    try {
      features = std::make_shared<const FrameFeatures>(std::move(pipeline), std::move(options));
    } catch (const InvalidArgument& e) {
      f->Fail(e.what());
    }
  }
  classify::Svm svm = io::SvmFromJson(root.At("svm"));
  ClassifierHmm hmm = HmmFromJson(root.At("hmm"));
  const io::JsonValue fit = root.At("fit");
  if (!fit.is_object()) fit.Fail("expected an object (the fit's record)");
  try {
    return {.header = std::move(header),
            .recognizer = SvmHmmRecognizer(std::move(features), std::move(svm), std::move(hmm),
                                           std::move(labels), level, fit.raw())};
  } catch (const InvalidArgument& e) {
    root.Fail(e.what());
  }
}

SvmHmmRecognizerFile ReadSvmHmmRecognizer(const std::string& path) {
  return ParseSvmHmmRecognizer(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

void WriteSvmHmmRecognizer(const std::string& path, const SvmHmmRecognizer& recognizer,
                           const Provenance& provenance) {
  io::WriteJsonFile(path, SvmHmmRecognizerToJson(recognizer, provenance));
}

io::Json SvmHmmRecognizerDescription(const std::string& path, const SvmHmmRecognizerFile& file) {
  const SvmHmmRecognizer& r = file.recognizer;
  const ClassifierHmmParameters p = r.hmm().Parameters();
  int64_t states = 0;
  for (const auto& a : p.actions) states += a.states;
  io::Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["level"] = r.level();
  j["labels"] = r.labels().names();
  j["dimension"] = r.dimension();
  j["input_channels"] = io::Json::array();
  if (r.features()) {
    for (const auto& c : r.features()->pipeline().input_channels()) {
      j["input_channels"].push_back(c.name);
    }
  }
  j["c"] = r.svm().parameters().c;
  j["gamma"] = r.svm().parameters().gamma;
  j["support_vectors"] = r.svm().num_support_vectors();
  j["decoder"] = {{"emission", EmissionName(p.options.emission)},
                  {"decode", DecodeRuleName(p.options.decode)},
                  {"emission_weight", p.options.emission_weight},
                  {"transition_pseudo_count", p.options.transition_pseudo_count},
                  {"duration", DurationModelName(p.options.duration.model)},
                  {"states", states}};
  j["provenance"] = io::ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::recognition
