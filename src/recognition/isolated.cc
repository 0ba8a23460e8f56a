// SPDX-License-Identifier: Apache-2.0
#include "apprentice/recognition/isolated.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/core/provenance.h"
#include "apprentice/core/quantile.h"
#include "apprentice/core/shuffle.h"
#include "apprentice/eval/protocol.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/signal/resample.h"
#include "apprentice/signal/scaling.h"
#include "apprentice/train/selection.h"

namespace apprentice::recognition {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

enum class Method { kSvmSummary, kHmmClass, kImitation };

Method ParseMethod(const std::string& name) {
  if (name == "svm-summary") return Method::kSvmSummary;
  if (name == "hmm-class") return Method::kHmmClass;
  if (name == "imitation") return Method::kImitation;
  const std::vector<std::string> names = ClassificationMethodNames();
  throw InvalidArgument(fmt::format("isolated classification method: expected one of {}, found {}",
                                    fmt::join(names, ", "), QuoteFound(name)));
}

std::string_view ToString(train::Topology t) {
  return t == train::Topology::kErgodic ? "ergodic" : "left-to-right";
}

const TimeSeries& SeriesOf(const Demonstration& demo, const std::string& stream) {
  return stream.empty() ? demo.primary_stream() : demo.stream(stream);
}

// Folds of the protocol: "split" is the archive's own split (one fold);
// kfold:K is stratified by the class key.
std::vector<Fold> ProtocolFolds(const Dataset& dataset, const ClassificationEvalOptions& options) {
  return eval::ProtocolFolds(dataset, options.protocol, ClassificationProtocolNames(),
                             {.seed = options.seed, .stratify_by = options.label_key});
}

// What one fold produced.
struct FoldOutput {
  std::vector<int32_t> predicted;
  std::vector<eval::OpenSetAnswer> answers;  // Open-set runs only.
  io::Json details = io::Json::object();
  std::map<std::string, double> seconds;
};

// A fold's output between processes (eval under mpirun, docs/distributed.md):
// CBOR, which keeps every double's bits.
std::string EncodeFoldOutput(const FoldOutput& o) {
  io::Json answers = io::Json::array();
  for (const eval::OpenSetAnswer& a : o.answers)
    answers.push_back({a.best_class, a.score, a.accepted});
  const io::Json j = {{"predicted", o.predicted},
                      {"answers", std::move(answers)},
                      {"details", o.details},
                      {"seconds", o.seconds}};
  const std::vector<uint8_t> bytes = io::Json::to_cbor(j);
  return std::string(bytes.begin(), bytes.end());
}

FoldOutput DecodeFoldOutput(std::string_view bytes) {
  FoldOutput o;
  try {
    const io::Json j = io::Json::from_cbor(bytes.begin(), bytes.end());
    o.predicted = j.at("predicted").get<std::vector<int32_t>>();
    for (const io::Json& a : j.at("answers")) {
      o.answers.push_back({.best_class = a.at(0).get<int32_t>(),
                           .score = a.at(1).get<double>(),
                           .accepted = a.at(2).get<bool>()});
    }
    o.details = j.at("details");
    o.seconds = j.at("seconds").get<std::map<std::string, double>>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(
        fmt::format("a fold output received from another process is malformed ({})", e.what()));
  }
  return o;
}

// ---- svm-summary ----------------------------------------------------------

// One candidate feature set of a fold: the scaled training matrix, its
// scaling, and the grid search over it.
struct SvmCandidate {
  signal::Scaling scaling;
  classify::SvmTrainingSet set;
  classify::GridSearchResult search;
  double cv_accuracy = 0.0;
};

FrameMatrix Rows(const std::vector<Eigen::VectorXd>& features, const std::vector<size_t>& rows) {
  FrameMatrix m(static_cast<Eigen::Index>(rows.size()), features.front().size());
  for (size_t r = 0; r < rows.size(); ++r) {
    m.row(static_cast<Eigen::Index>(r)) = features[rows[r]].transpose();
  }
  return m;
}

// Weights the shape block (the resampled series and differences, 2*D*P
// z-scored features) by sqrt(9 / 2P) against the D*9 statistics, so that both
// blocks contribute equally to the RBF kernel's expected squared distance:
// unweighted, P = 10 gives the shape 20 of 29 votes per channel and the
// statistics that separate activities without a fixed timing (BasicMotions)
// drown. Folded into the scaling, so the model stores one affine map.
void BalanceBlocks(Eigen::Index p, signal::Scaling& scaling) {
  if (p <= 0) return;
  const Eigen::Index columns = scaling.num_channels();
  const Eigen::Index shape = columns - columns / (kSummaryStatistics + 2 * p) * kSummaryStatistics;
  const double w =
      std::sqrt(static_cast<double>(kSummaryStatistics) / (2.0 * static_cast<double>(p)));
  scaling.scale.tail(shape) /= w;
}

// `features[k][i]`: series i's features with options.resample_points[k].
FoldOutput RunSvmFold(const std::vector<std::vector<Eigen::VectorXd>>& features,
                      const std::vector<int32_t>& classes, int32_t num_classes, const Fold& fold,
                      const ClassificationEvalOptions& options) {
  FoldOutput out;
  // Inner folds stratified by class: the r-th training series of a class (in
  // dataset order) goes to group r mod K, so that every inner fold holds a
  // near-equal share of every class (the series have no subjects to group by).
  std::vector<int32_t> labels, groups;
  std::vector<int32_t> rank(static_cast<size_t>(num_classes), 0);
  const int32_t k = std::max(1, options.grid.folds);
  for (size_t i : fold.train) {
    const int32_t c = classes[i];
    labels.push_back(c);
    groups.push_back(rank[static_cast<size_t>(c)]++ % k);
  }
  classify::GridOptions grid = options.grid;
  grid.svm.seed = options.seed;
  grid.reporter = nullptr;

  // Every candidate is scored by the same inner folds; the best pooled
  // out-of-fold accuracy wins, ties to the earlier candidate (fewer features
  // first in the default), so the test series never decide.
  std::vector<SvmCandidate> candidates(features.size());
  size_t best = 0;
  double features_seconds = 0.0, grid_seconds = 0.0;
  for (size_t j = 0; j < features.size(); ++j) {
    auto start = Clock::now();
    SvmCandidate& cand = candidates[j];
    // z-score on the training series only: the test series must not decide
    // the scaling, and the RBF kernel's distance needs comparable units.
    const FrameMatrix train = Rows(features[j], fold.train);
    signal::ScalingFitter fitter(signal::ScalingType::kZScore, train.cols());
    fitter.Add(train);
    cand.scaling = fitter.Finish();
    if (options.balance_blocks) BalanceBlocks(options.resample_points[j], cand.scaling);
    cand.set.features = signal::ApplyScaling(cand.scaling, train);
    cand.set.labels = labels;
    cand.set.groups = groups;
    cand.set.num_classes = num_classes;
    features_seconds += Seconds(start);
    start = Clock::now();
    cand.search = classify::GridSearch(cand.set, grid);
    grid_seconds += Seconds(start);
    for (const auto& cell : cand.search.cells) {
      if (cell.parameters == cand.search.best) cand.cv_accuracy = cell.accuracy;
    }
    if (cand.cv_accuracy > candidates[best].cv_accuracy) best = j;
  }
  out.seconds["features"] = features_seconds;
  out.seconds["grid_search"] = grid_seconds;
  const SvmCandidate& chosen = candidates[best];

  auto start = Clock::now();
  const classify::Svm svm = classify::TrainSvm(chosen.set, chosen.search.best, grid.svm);
  out.seconds["svm"] = Seconds(start);

  start = Clock::now();
  const FrameMatrix scaled = signal::ApplyScaling(chosen.scaling, Rows(features[best], fold.test));
  const Eigen::VectorXi predicted = svm.Predict(View(scaled));
  for (Eigen::Index r = 0; r < predicted.size(); ++r) out.predicted.push_back(predicted(r));
  out.seconds["predict"] = Seconds(start);

  io::Json cv = io::Json::array();
  for (const SvmCandidate& cand : candidates) cv.push_back(cand.cv_accuracy);
  out.details["resample_points"] = options.resample_points[best];
  out.details["c"] = chosen.search.best.c;
  out.details["gamma"] = chosen.search.best.gamma;
  out.details["cv_accuracy"] = chosen.cv_accuracy;
  out.details["candidate_cv_accuracy"] = std::move(cv);
  out.details["support_vectors"] = svm.num_support_vectors();
  out.details["features"] = chosen.set.features.cols();
  return out;
}

// ---- hmm-class ------------------------------------------------------------

using GaussianHmm = models::Hmm<models::GaussianDiagEmission>;

// The z-scored channels of a series, with their first differences appended
// when asked (seed 001 section 4.3 appends velocities to positions).
FrameMatrix HmmFrames(const FrameMatrix& frames, const signal::Scaling& scaling,
                      bool append_difference) {
  FrameMatrix z = signal::ApplyScaling(scaling, frames);
  if (!append_difference) return z;
  const Eigen::Index t = z.rows(), d = z.cols();
  FrameMatrix out(t, 2 * d);
  out.leftCols(d) = z;
  if (t >= 2) {
    out.block(1, d, t - 1, d) = z.bottomRows(t - 1) - z.topRows(t - 1);
    out.block(0, d, 1, d) = out.block(1, d, 1, d);
  } else {
    out.rightCols(d).setZero();
  }
  return out;
}

// The open-set score of a series whose every model gives it -infinity: the
// lowest finite value, so it ranks below every other series (ROC needs finite scores).
double FiniteScore(double score) {
  return std::isfinite(score) ? score : std::numeric_limits<double>::lowest();
}

// `trained[c]`: whether class c has a model in this fold (false for the
// classes an open-set run holds out; fold.train holds none of their series).
FoldOutput RunHmmFold(const Dataset& dataset, const std::vector<int32_t>& classes,
                      const LabelVocabulary& vocabulary, const Fold& fold,
                      const std::vector<bool>& trained, const ClassificationEvalOptions& options) {
  FoldOutput out;
  const ClassHmmOptions& h = options.hmm;
  auto start = Clock::now();
  // One z-score for every class's model, fitted on all training series: the
  // models compare likelihoods of the same frames, so they must see the same units.
  const Eigen::Index channels =
      SeriesOf(dataset[fold.train.front()], options.stream).num_channels();
  signal::ScalingFitter fitter(signal::ScalingType::kZScore, channels);
  for (size_t i : fold.train) fitter.Add(SeriesOf(dataset[i], options.stream).frames());
  const signal::Scaling scaling = fitter.Finish();
  auto frames_of = [&](size_t i) {
    return HmmFrames(SeriesOf(dataset[i], options.stream).frames(), scaling, h.append_difference);
  };
  const int32_t num_classes = vocabulary.size();
  std::vector<std::vector<FrameMatrix>> per_class(static_cast<size_t>(num_classes));
  for (size_t i : fold.train) per_class[static_cast<size_t>(classes[i])].push_back(frames_of(i));
  out.seconds["features"] = Seconds(start);

  start = Clock::now();
  std::vector<std::optional<GaussianHmm>> models(static_cast<size_t>(num_classes));
  std::vector<train::SelectionRow> rows(static_cast<size_t>(num_classes));
  ParallelFor(num_classes, options.threads, [&](int64_t c) {
    if (!trained[static_cast<size_t>(c)]) return;
    std::vector<ConstFramesView> views;
    for (const FrameMatrix& m : per_class[static_cast<size_t>(c)]) views.push_back(View(m));
    const train::SelectionOptions selection{
        .fit = {.restarts = h.restarts,
                .start = {.topology = h.topology,
                          // Each class its own start seed, derived from the one seed.
                          .init = {.seed = train::RestartSeed(options.seed, static_cast<int>(c)),
                                   .variance_floor = h.variance_floor}},
                .training = {.max_iterations = h.max_iterations,
                             .tolerance = h.tolerance,
                             .emission = {.variance_floor = h.variance_floor}}}};
    auto result = train::SelectStates<models::GaussianDiagEmission>(views, h.min_states,
                                                                    h.max_states, selection);
    rows[static_cast<size_t>(c)] = result.rows[result.best];
    models[static_cast<size_t>(c)] = std::move(result.models[result.best]);
  });
  out.seconds["train"] = Seconds(start);

  // Open set: each model's rejection threshold, the rejection_quantile of
  // its own training series' per-frame log-likelihoods (dividing by the
  // frame count makes series of different lengths comparable; seed 002
  // section 3.3 also sets a model-dependent threshold from the training data).
  // These are in-sample likelihoods, higher than a new series of the class
  // gets, so known test series are rejected more often than the quantile.
  const bool open_set = options.open_set > 0;
  std::vector<double> threshold(static_cast<size_t>(num_classes), 0.0);
  if (open_set) {
    start = Clock::now();
    for (int32_t c = 0; c < num_classes; ++c) {
      if (!trained[static_cast<size_t>(c)]) continue;
      std::vector<double> per_frame;
      for (const FrameMatrix& m : per_class[static_cast<size_t>(c)]) {
        per_frame.push_back(models[static_cast<size_t>(c)]->LogLikelihood(View(m)) /
                            static_cast<double>(m.rows()));
      }
      std::sort(per_frame.begin(), per_frame.end());
      threshold[static_cast<size_t>(c)] = Quantile(per_frame, options.rejection_quantile);
    }
    out.seconds["thresholds"] = Seconds(start);
  }

  start = Clock::now();
  // Maximum likelihood over the class models; ties (and -inf everywhere) go to
  // the lower class id.
  for (size_t i : fold.test) {
    const FrameMatrix x = frames_of(i);
    int32_t best = -1;
    double best_ll = -std::numeric_limits<double>::infinity();
    for (int32_t c = 0; c < num_classes; ++c) {
      if (!trained[static_cast<size_t>(c)]) continue;
      const double ll = models[static_cast<size_t>(c)]->LogLikelihood(View(x));
      if (best < 0 || ll > best_ll) {
        best_ll = ll;
        best = c;
      }
    }
    if (open_set) {
      // The same frame count for every model, so the best total is the best per frame.
      const double score = FiniteScore(best_ll / static_cast<double>(x.rows()) -
                                       threshold[static_cast<size_t>(best)]);
      out.answers.push_back({.best_class = best, .score = score, .accepted = score >= 0.0});
      out.predicted.push_back(score >= 0.0 ? best : kUnlabelled);
    } else {
      out.predicted.push_back(best);
    }
  }
  out.seconds["predict"] = Seconds(start);

  io::Json states = io::Json::object();
  io::Json log_likelihood = io::Json::object();
  io::Json thresholds = io::Json::object();
  for (int32_t c = 0; c < num_classes; ++c) {
    if (!trained[static_cast<size_t>(c)]) continue;
    states[vocabulary.Name(c)] = rows[static_cast<size_t>(c)].states;
    log_likelihood[vocabulary.Name(c)] = rows[static_cast<size_t>(c)].log_likelihood;
    if (open_set) thresholds[vocabulary.Name(c)] = threshold[static_cast<size_t>(c)];
  }
  out.details["states"] = std::move(states);
  out.details["log_likelihood"] = std::move(log_likelihood);
  if (open_set) out.details["rejection_thresholds"] = std::move(thresholds);
  return out;
}

// ---- imitation ------------------------------------------------------------

// The fit options of every fold: the evaluation's label key and seed; each
// fold fits on its own thread (the folds are the parallel jobs) and silently
// (a Reporter is called from the calling thread only).
imitation::FitOptions ImitationFitOptions(const ClassificationEvalOptions& options) {
  imitation::FitOptions fit = options.imitation.fit;
  fit.label_key = options.label_key;
  fit.seed = options.seed;
  fit.threads = 1;
  fit.reporter = nullptr;
  return fit;
}

// The observed subset, resolved once against the dataset before the folds
// (a fold's model has the same modalities: they depend on the streams only).
imitation::Subset ObservedSubset(const Dataset& dataset, const ClassificationEvalOptions& options) {
  imitation::ImitationModel shape;
  shape.modalities = imitation::ResolveModalities(dataset.streams(), options.imitation.modalities);
  imitation::Validate(ImitationFitOptions(options), shape.modalities);
  return imitation::SubsetOf(shape, options.imitation.from);
}

// Seed 002 section 4 per fold: Fit on the training series (both
// modalities), Recognize the test series from the observed subset. The
// model's gestures are sorted by byte order, the vocabulary naturally, so
// they are matched by name.
FoldOutput RunImitationFold(const Dataset& dataset, const LabelVocabulary& vocabulary,
                            const Fold& fold, imitation::Subset subset,
                            const ClassificationEvalOptions& options) {
  FoldOutput out;
  auto start = Clock::now();
  const imitation::FitResult fit = imitation::Fit(
      dataset.Subset(fold.train), options.imitation.modalities, ImitationFitOptions(options));
  out.seconds["train"] = Seconds(start);
  const imitation::ImitationModel& model = fit.model;
  std::vector<int32_t> class_of;
  for (const imitation::GestureModel& g : model.gestures) class_of.push_back(vocabulary.Id(g.name));

  start = Clock::now();
  const bool open_set = options.open_set > 0;
  for (size_t i : fold.test) {
    const imitation::Recognition r = imitation::Recognize(model, dataset[i], subset);
    const int32_t best = class_of[r.best];
    if (open_set) {
      const double score = FiniteScore(r.score);
      out.answers.push_back({.best_class = best, .score = score, .accepted = r.accepted});
      out.predicted.push_back(r.accepted ? best : kUnlabelled);
    } else {
      out.predicted.push_back(best);
    }
  }
  out.seconds["predict"] = Seconds(start);

  io::Json states = io::Json::object(), components = io::Json::object();
  io::Json log_likelihood = io::Json::object(), thresholds = io::Json::object();
  for (size_t g = 0; g < model.gestures.size(); ++g) {
    const imitation::GestureModel& gm = model.gestures[g];
    states[gm.name] = gm.hmm.num_states();
    io::Json per_modality = io::Json::object();
    for (size_t m = 0; m < gm.pca.size(); ++m) {
      per_modality[model.modalities[m].name] = gm.pca[m].num_components();
    }
    components[gm.name] = std::move(per_modality);
    log_likelihood[gm.name] = fit.gestures[g].rows[fit.gestures[g].best].log_likelihood;
    const imitation::Threshold& t = gm.thresholds[subset - 1];
    thresholds[gm.name] = {{"log_likelihood", t.log_likelihood}, {"margin", t.margin}};
  }
  out.details["states"] = std::move(states);
  out.details["components"] = std::move(components);
  out.details["log_likelihood"] = std::move(log_likelihood);
  if (open_set) out.details["rejection_thresholds"] = std::move(thresholds);
  return out;
}

// Issue 21 item 9: a dead glove sensor is constant in every series, an idle
// one in every series of a class. Neither gives NaN (the z-score keeps a
// constant channel at x - offset, initialisation and Baum-Welch floor every
// variance, posteriors that are not finite are refused), but both shape the
// models, so the user is told once per channel, naming it: constant
// everywhere it cannot separate the classes (and costs BIC parameters);
// constant in a class, that class's states have the floor variance there and
// a series off that value scores far lower under them. From the calling
// thread, before the folds run.
void WarnConstantChannels(const Dataset& dataset, const std::vector<int32_t>& classes,
                          const LabelVocabulary& vocabulary,
                          const ClassificationEvalOptions& options) {
  if (options.reporter == nullptr || dataset.size() == 0) return;
  const TimeSeries& first = SeriesOf(dataset[0], options.stream);
  const auto num_classes = static_cast<size_t>(vocabulary.size());
  for (Eigen::Index d = 0; d < first.num_channels(); ++d) {
    // Per class: the channel's lowest and highest observed value.
    std::vector<double> lo(num_classes, std::numeric_limits<double>::infinity());
    std::vector<double> hi(num_classes, -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < dataset.size(); ++i) {
      const TimeSeries& series = SeriesOf(dataset[i], options.stream);
      if (series.num_channels() != first.num_channels()) return;  // refused by training
      const auto c = static_cast<size_t>(classes[i]);
      for (Eigen::Index t = 0; t < series.num_frames(); ++t) {
        const double x = series.frames()(t, d);
        if (std::isnan(x)) continue;
        lo[c] = std::min(lo[c], x);
        hi[c] = std::max(hi[c], x);
      }
    }
    std::vector<std::string> constant;
    double everywhere_lo = std::numeric_limits<double>::infinity();
    double everywhere_hi = -everywhere_lo;
    for (size_t c = 0; c < num_classes; ++c) {
      everywhere_lo = std::min(everywhere_lo, lo[c]);
      everywhere_hi = std::max(everywhere_hi, hi[c]);
      if (lo[c] == hi[c]) {
        constant.push_back(
            fmt::format("\"{}\" ({:g})", vocabulary.Name(static_cast<int32_t>(c)), lo[c]));
      }
    }
    const std::string& name = first.channels()[static_cast<size_t>(d)].name;
    if (everywhere_lo == everywhere_hi) {
      options.reporter->Log(
          LogLevel::kWarning,
          fmt::format("hmm-class: channel \"{}\" is {:g} in every series: it cannot separate the "
                      "classes; its variances are the floor ({:g}, z-scored units)",
                      name, everywhere_lo, options.hmm.variance_floor));
    } else if (!constant.empty()) {
      options.reporter->Log(
          LogLevel::kWarning,
          fmt::format("hmm-class: channel \"{}\" is constant in every series of class {}: "
                      "there its states have the floor variance ({:g}, z-scored units), so a "
                      "series off that value scores far lower under that class",
                      name, fmt::join(constant, ", "), options.hmm.variance_floor));
    }
  }
}

io::Json Configuration(const ClassificationEvalOptions& options, Method method) {
  io::Json c = io::Json::object();
  c["label_key"] = options.label_key;
  c["stream"] = options.stream;
  c["seed"] = options.seed;
  if (method == Method::kSvmSummary) {
    c["features"] = "summary";
    c["statistics"] = {"mean",   "std", "min",           "max",  "q25",
                       "median", "q75", "mean_abs_diff", "slope"};
    c["resample_points"] = options.resample_points;
    c["balance_blocks"] = options.balance_blocks;
    c["scaling"] = "z_score";
    c["c_values"] = options.grid.c_values;
    c["gamma_factors"] = options.grid.gamma_factors;
    c["inner_folds"] = options.grid.folds;
    c["inner_grouping"] = "class-stratified";
    c["tolerance"] = options.grid.svm.tolerance;
  } else if (method == Method::kImitation) {
    const imitation::FitOptions& f = options.imitation.fit;
    io::Json modalities = io::Json::array();
    for (const imitation::ModalitySpec& m : options.imitation.modalities) {
      modalities.push_back({{"name", m.name}, {"pattern", m.pattern}});
    }
    c.update(io::Json{{"modalities", std::move(modalities)},
                      {"from", options.imitation.from},
                      {"frames", f.frames},
                      {"shift_start", f.shift_start},
                      {"pca_variance", f.pca_variance},
                      {"min_states", f.min_states},
                      {"max_states", f.max_states},
                      {"criterion", "bic"},
                      {"topology", ToString(f.topology)},
                      {"max_jump", f.max_jump},
                      {"restarts", f.restarts},
                      {"relative_variance_floor", f.relative_variance_floor}});
    if (options.open_set > 0) {
      c.update(io::Json{{"open_set", options.open_set},
                        {"rule", std::string(imitation::ToString(f.rule))},
                        {"reject_quantile", f.reject_quantile}});
    }
  } else {
    const ClassHmmOptions& h = options.hmm;
    c["emission"] = "gaussian_diag";
    c["topology"] = ToString(h.topology);
    c["min_states"] = h.min_states;
    c["max_states"] = h.max_states;
    c["criterion"] = "bic";
    c["restarts"] = h.restarts;
    c["max_iterations"] = h.max_iterations;
    c["tolerance"] = h.tolerance;
    c["variance_floor"] = h.variance_floor;
    c["append_difference"] = h.append_difference;
    c["scaling"] = "z_score";
    // Only in open-set runs, so closed-set result files keep their bytes.
    if (options.open_set > 0) {
      c["open_set"] = options.open_set;
      c["rejection_quantile"] = options.rejection_quantile;
    }
  }
  return c;
}

}  // namespace

Eigen::VectorXd SummaryFeatures(const Eigen::Ref<const FrameMatrix>& series,
                                const SummaryFeatureOptions& options) {
  const Eigen::Index t = series.rows(), d = series.cols();
  const Eigen::Index p = options.resample_points;
  if (p < 0 || p == 1) {
    throw InvalidArgument(
        fmt::format("resample points: expected 0 (off) or at least 2, found {}", p));
  }
  const Eigen::Index min_frames = p > 0 ? 3 : 2;
  if (d < 1 || t < min_frames) {
    throw InvalidArgument(
        fmt::format("summary features: expected at least {} frames and one channel, found {} × {}",
                    min_frames, t, d));
  }
  if (!series.allFinite()) {
    throw InvalidArgument("summary features: expected finite values, found NaN or infinity");
  }
  Eigen::VectorXd out(d * (kSummaryStatistics + 2 * p));
  const double n = static_cast<double>(t);
  // Least-squares slope against u = 0 ... T-1: Sigma(u - u_bar)(x - x_bar) / Sigma(u - u_bar)^2.
  const double u_mean = (n - 1.0) / 2.0;
  double u_ss = 0.0;
  for (Eigen::Index u = 0; u < t; ++u) {
    u_ss += (static_cast<double>(u) - u_mean) * (static_cast<double>(u) - u_mean);
  }
  for (Eigen::Index c = 0; c < d; ++c) {
    std::vector<double> v(static_cast<size_t>(t));
    for (Eigen::Index u = 0; u < t; ++u) v[static_cast<size_t>(u)] = series(u, c);
    double mean = 0.0;
    for (double x : v) mean += x;
    mean /= n;
    double ss = 0.0, cross = 0.0, abs_diff = 0.0;
    for (Eigen::Index u = 0; u < t; ++u) {
      const double dx = v[static_cast<size_t>(u)] - mean;
      ss += dx * dx;
      cross += (static_cast<double>(u) - u_mean) * dx;
      if (u > 0) abs_diff += std::abs(v[static_cast<size_t>(u)] - v[static_cast<size_t>(u - 1)]);
    }
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    const Eigen::Index o = c * kSummaryStatistics;
    out(o + 0) = mean;
    out(o + 1) = std::sqrt(ss / n);
    out(o + 2) = sorted.front();
    out(o + 3) = sorted.back();
    out(o + 4) = Quantile(sorted, 0.25);
    out(o + 5) = Quantile(sorted, 0.5);
    out(o + 6) = Quantile(sorted, 0.75);
    out(o + 7) = abs_diff / (n - 1.0);
    out(o + 8) = cross / u_ss;
  }
  if (p > 0) {
    const FrameMatrix resampled = signal::NormalizeLength(series, p);
    const FrameMatrix diff = series.bottomRows(t - 1) - series.topRows(t - 1);
    const FrameMatrix diff_resampled = signal::NormalizeLength(diff, p);
    const Eigen::Index base = d * kSummaryStatistics;
    for (Eigen::Index c = 0; c < d; ++c) {
      for (Eigen::Index j = 0; j < p; ++j) {
        out(base + c * p + j) = resampled(j, c);
        out(base + d * p + c * p + j) = diff_resampled(j, c);
      }
    }
  }
  return out;
}

std::vector<std::string> SummaryFeatureNames(std::span<const Channel> channels,
                                             const SummaryFeatureOptions& options) {
  static constexpr const char* kNames[kSummaryStatistics] = {
      "mean", "std", "min", "max", "q25", "median", "q75", "mean_abs_diff", "slope"};
  std::vector<std::string> out;
  for (const Channel& c : channels) {
    for (const char* name : kNames) out.push_back(fmt::format("{}.{}", c.name, name));
  }
  for (const char* kind : {"resampled", "diff_resampled"}) {
    for (const Channel& c : channels) {
      for (Eigen::Index j = 0; j < options.resample_points; ++j) {
        out.push_back(fmt::format("{}.{}[{}]", c.name, kind, j));
      }
    }
  }
  return out;
}

bool NaturalLess(std::string_view a, std::string_view b) {
  auto digit = [](char ch) { return ch >= '0' && ch <= '9'; };
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      // Compare the runs by value: strip leading zeros, then the longer is
      // larger, then digit by digit.
      size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      const std::string_view ra = a.substr(is, ie - is), rb = b.substr(js, je - js);
      if (ra.size() != rb.size()) return ra.size() < rb.size();
      if (ra != rb) return ra < rb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if (i < a.size() || j < b.size()) return j < b.size();
  return a < b;  // Equal by value ("01" and "1"): byte order keeps the order total.
}

LabelVocabulary ClassVocabulary(const Dataset& dataset, const std::string& key) {
  std::set<std::string> values;
  for (const Demonstration& demo : dataset.demonstrations()) {
    const std::string* value = demo.FindMetadata(key);
    if (value == nullptr || value->empty()) {
      throw InvalidArgument(
          fmt::format("demonstration \"{}\": expected a class in metadata \"{}\", found {}",
                      demo.id, key, value == nullptr ? "none" : "an empty value"));
    }
    values.insert(*value);
  }
  std::vector<std::string> names(values.begin(), values.end());
  std::sort(names.begin(), names.end(),
            [](const std::string& a, const std::string& b) { return NaturalLess(a, b); });
  return LabelVocabulary(std::move(names));
}

std::vector<std::vector<int32_t>> OpenSetHeldOutClasses(int32_t num_classes, size_t num_folds,
                                                        int k, uint64_t seed) {
  // K = C - 1 leaves one known class: recognition reduces to novelty
  // detection (accept or reject), which is what a two-class archive such as
  // GunPoint can measure (docs/recognition.md section 5).
  if (k < 1 || k > num_classes - 1) {
    throw InvalidArgument(fmt::format(
        "--open-set {}: expected 1 <= K <= classes - 1 = {} (the dataset has {} classes; one "
        "must stay known), found {}",
        k, num_classes - 1, num_classes, k));
  }
  std::vector<int32_t> order(static_cast<size_t>(num_classes));
  for (int32_t c = 0; c < num_classes; ++c) order[static_cast<size_t>(c)] = c;
  std::mt19937_64 rng(seed);
  Shuffle(order, rng);
  std::vector<std::vector<int32_t>> out(num_folds);
  for (size_t f = 0; f < num_folds; ++f) {
    for (int j = 0; j < k; ++j) {
      const size_t position =
          (f * static_cast<size_t>(k) + static_cast<size_t>(j)) % static_cast<size_t>(num_classes);
      out[f].push_back(order[position]);
    }
    std::sort(out[f].begin(), out[f].end());
  }
  return out;
}

std::string HmmRejectionRuleName(double quantile) {
  return fmt::format("per-model-quantile:{}", quantile);
}

std::vector<std::string> ClassificationMethodNames() {
  return {"svm-summary", "hmm-class", "imitation"};
}

std::vector<std::string> ClassificationProtocolNames() {
  return {"split", "kfold:K", "louo", "loso"};
}

eval::ClassificationResult EvaluateClassification(const Dataset& dataset,
                                                  const ClassificationEvalOptions& options) {
  const auto total_start = Clock::now();
  const Method method = ParseMethod(options.method);
  if (dataset.size() == 0) {
    throw InvalidArgument("isolated classification: expected series, found an empty dataset");
  }
  eval::ClassificationResult result;
  result.dataset = dataset.name();
  result.method = options.method;
  result.protocol = options.protocol;
  result.label_key = options.label_key;
  result.configuration = Configuration(options, method);
  result.vocabulary = ClassVocabulary(dataset, options.label_key);
  std::vector<int32_t> classes;
  for (const Demonstration& demo : dataset.demonstrations()) {
    classes.push_back(result.vocabulary.Id(*demo.FindMetadata(options.label_key)));
    (void)SeriesOf(demo, options.stream);  // Throws for a missing stream.
  }
  const int32_t num_classes = result.vocabulary.size();
  if (options.open_set != 0) {
    if (method == Method::kSvmSummary) {
      throw InvalidArgument(fmt::format(
          "--open-set: expected --method hmm-class or imitation, found {} (svm-summary has no "
          "rejection threshold learned on the training series alone; docs/recognition.md "
          "section 5)",
          QuoteFound(options.method)));
    }
    if (method == Method::kHmmClass &&
        !(options.rejection_quantile >= 0.0 && options.rejection_quantile < 1.0)) {
      throw InvalidArgument(fmt::format("--rejection-quantile: expected [0, 1), found {}",
                                        options.rejection_quantile));
    }
  }
  std::vector<Fold> folds = ProtocolFolds(dataset, options);
  // Open set: the held-out classes leave each fold's training set; their
  // test series stay, as the unknowns.
  std::vector<std::vector<bool>> trained(folds.size(),
                                         std::vector<bool>(static_cast<size_t>(num_classes), true));
  std::vector<std::vector<int32_t>> held_out(folds.size());
  if (options.open_set != 0) {
    held_out = OpenSetHeldOutClasses(num_classes, folds.size(), options.open_set, options.seed);
    for (size_t f = 0; f < folds.size(); ++f) {
      for (int32_t c : held_out[f]) trained[f][static_cast<size_t>(c)] = false;
      std::erase_if(folds[f].train,
                    [&](size_t i) { return !trained[f][static_cast<size_t>(classes[i])]; });
    }
    result.open_set = eval::OpenSetResult{
        .held_out = options.open_set,
        .rule = method == Method::kImitation
                    ? std::string(imitation::ToString(options.imitation.fit.rule))
                    : HmmRejectionRuleName(options.rejection_quantile)};
  }
  for (size_t f = 0; f < folds.size(); ++f) {
    const Fold& fold = folds[f];
    std::vector<bool> seen(static_cast<size_t>(result.vocabulary.size()), false);
    for (size_t i : fold.train) seen[static_cast<size_t>(classes[i])] = true;
    for (int32_t c = 0; c < result.vocabulary.size(); ++c) {
      if (trained[f][static_cast<size_t>(c)] && !seen[static_cast<size_t>(c)]) {
        throw InvalidArgument(fmt::format(
            "{}: class {} has no training series, expected every class in every training set",
            fold.name, QuoteFound(result.vocabulary.Name(c))));
      }
    }
  }

  std::map<std::string, double> seconds;
  std::vector<std::vector<Eigen::VectorXd>> features;
  if (method == Method::kSvmSummary) {
    if (options.resample_points.empty()) {
      throw InvalidArgument("resample points: expected at least one candidate, found none");
    }
    // Features depend on one series only, so they are computed once for all folds.
    const auto start = Clock::now();
    const auto n = static_cast<int64_t>(dataset.size());
    const auto m = static_cast<int64_t>(options.resample_points.size());
    features.assign(static_cast<size_t>(m), std::vector<Eigen::VectorXd>(dataset.size()));
    ParallelFor(n * m, options.threads, [&](int64_t job) {
      const int64_t j = job / n, i = job % n;
      features[static_cast<size_t>(j)][static_cast<size_t>(i)] =
          SummaryFeatures(SeriesOf(dataset[static_cast<size_t>(i)], options.stream).frames(),
                          {.resample_points = options.resample_points[static_cast<size_t>(j)]});
    });
    for (size_t i = 1; i < dataset.size(); ++i) {
      if (features[0][i].size() != features[0][0].size()) {
        throw InvalidArgument(
            fmt::format("demonstration \"{}\": expected {} channels as the first series, found {}",
                        dataset[i].id, SeriesOf(dataset[0], options.stream).num_channels(),
                        SeriesOf(dataset[i], options.stream).num_channels()));
      }
    }
    seconds["features"] = Seconds(start);
  }

  if (method == Method::kHmmClass) {
    WarnConstantChannels(dataset, classes, result.vocabulary, options);
  }
  // Usage errors of the imitation options before any fold runs.
  const imitation::Subset observed =
      method == Method::kImitation ? ObservedSubset(dataset, options) : 0;

  const auto folds_start = Clock::now();
  std::vector<FoldOutput> outputs = eval::RunFolds(
      folds,
      {.threads = options.threads,
       .reporter = options.reporter,
       .task = "classify",
       .communicator = options.communicator},
      [&](const Fold& fold) {
        const auto f = static_cast<size_t>(&fold - folds.data());
        switch (method) {
          case Method::kSvmSummary:
            return RunSvmFold(features, classes, result.vocabulary.size(), fold, options);
          case Method::kHmmClass:
            return RunHmmFold(dataset, classes, result.vocabulary, fold, trained[f], options);
          case Method::kImitation:
            break;
        }
        return RunImitationFold(dataset, result.vocabulary, fold, observed, options);
      },
      EncodeFoldOutput,
      [](std::string_view bytes, const Fold&) { return DecodeFoldOutput(bytes); });
  seconds["folds"] = Seconds(folds_start);

  std::vector<eval::ClassificationFold> combined;
  for (size_t f = 0; f < folds.size(); ++f) {
    eval::ClassificationFold out;
    out.name = folds[f].name;
    for (size_t i : folds[f].test) {
      out.test_ids.push_back(dataset[i].id);
      out.truth.push_back(classes[i]);
    }
    out.predicted = std::move(outputs[f].predicted);
    if (result.open_set) {
      out.open_set = eval::OpenSetFold{.unknown_classes = held_out[f],
                                       .answers = std::move(outputs[f].answers)};
    }
    out.details = std::move(outputs[f].details);
    out.seconds = std::move(outputs[f].seconds);
    combined.push_back(std::move(out));
  }
  eval::CombineFolds(std::move(combined), result);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  seconds["total"] = Seconds(total_start);
  result.seconds = std::move(seconds);
  result.provenance = CurrentProvenance(options.command_line, options.seed, threads,
                                        options.communicator ? options.communicator->size() : 1);
  return result;
}

}  // namespace apprentice::recognition
