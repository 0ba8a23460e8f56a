// SPDX-License-Identifier: Apache-2.0
// Recognition and evaluation: `apprentice eval`'s two runners
// (recognition::EvaluateSegmentation / EvaluateClassification) over a Dataset,
// the segmentation metrics of eval/segmentation_metrics.h, and the core of the
// seed-001 recogniser that apprentice.recognition.SvmHmmRecognizer (a
// scikit-learn estimator) wraps: the per-frame RBF SVM (classify/svm.h) and
// the ClassifierHmm over its outputs (recognition/segmentation_methods.h),
// trained as evaluation.h's steps 2-4 describe for one fold.

#include <omp.h>

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/classify/svm.h"
#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/json.h"
#include "apprentice/recognition/evaluation.h"
#include "apprentice/recognition/isolated.h"
#include "apprentice/recognition/segmentation_methods.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

struct EvalArguments {
  std::string method, protocol, level, label_key, top_level, features, scaling, output,
      command_line;
  double sigma = 2.0;
  int subsample = 6;
  uint64_t seed = 0;
  int threads = 0, open_set = 0;
  double rejection_quantile = 0.05;
};

py::object Evaluate(const Dataset& d, const EvalArguments& a) {
  const int threads = a.threads > 0 ? a.threads : omp_get_max_threads();
  const std::vector<std::string> isolated = recognition::ClassificationMethodNames();
  std::string json;
  if (std::find(isolated.begin(), isolated.end(), a.method) != isolated.end()) {
    recognition::ClassificationEvalOptions c;
    c.method = a.method;
    if (!a.protocol.empty()) c.protocol = a.protocol;
    c.label_key = a.label_key;
    c.seed = a.seed;
    c.open_set = a.open_set;
    c.rejection_quantile = a.rejection_quantile;
    c.threads = threads;
    c.command_line = a.command_line;
    py::gil_scoped_release release;
    const eval::ClassificationResult r = recognition::EvaluateClassification(d, c);
    if (!a.output.empty()) eval::WriteResultJson(a.output, r);
    json = io::DumpJson(eval::ToJson(r));
  } else {
    recognition::SegmentationEvalOptions s;
    s.method = a.method;
    if (!a.protocol.empty()) s.protocol = a.protocol;
    s.level = a.level;
    s.top_level = a.top_level;
    s.features.set = a.features;
    s.features.scaling = a.scaling;
    s.features.gaussian_sigma = a.sigma;
    s.subsample = a.subsample;
    s.seed = a.seed;
    s.threads = threads;
    s.command_line = a.command_line;
    py::gil_scoped_release release;
    const eval::SegmentationResult r = recognition::EvaluateSegmentation(d, s);
    if (!a.output.empty()) eval::WriteResultJson(a.output, r);
    json = io::DumpJson(eval::ToJson(r));
  }
  return JsonToPython(json);
}

LabelTrack TrackOf(const py::handle& labels) {
  const IntArray a = py::cast<IntArray>(labels);
  return LabelTrack(std::vector<int32_t>(a.data(), a.data() + a.size()));
}

// The seed-001 recogniser of one training set: the final SVM and the HMM.
struct SvmHmm {
  classify::Svm svm;
  std::optional<recognition::ClassifierHmm> hmm;
  int32_t num_classes = 0;
  io::Json details = io::Json::object();
};

struct SvmHmmArguments {
  int32_t num_classes = 0;
  std::optional<double> c, gamma;
  int subsample = 6, folds = 3;
  std::string emission, duration, decode;
  double emission_weight = 0.3, transition_pseudo_count = 1.0;
  uint64_t seed = 0;
};

recognition::FrameClassifierOutput Classify(const classify::Svm& svm, ConstFramesView x) {
  const Eigen::VectorXi d = svm.Predict(x);
  return {std::vector<int32_t>(d.data(), d.data() + d.size()), svm.PredictProbabilities(x)};
}

// The SVM's training set of the frames of `trials` (every subsample-th
// labelled frame, in trial order), the group of each frame its trial's group.
classify::SvmTrainingSet TrainingSet(const std::vector<ConstFramesView>& x,
                                     const std::vector<LabelTrack>& y,
                                     const std::vector<int32_t>& groups,
                                     const std::vector<size_t>& trials, int subsample,
                                     int32_t num_classes) {
  std::vector<std::pair<size_t, Eigen::Index>> rows;
  for (const size_t i : trials) {
    int64_t labelled = 0;
    for (int64_t t = 0; t < y[i].num_frames(); ++t) {
      if (y[i][t] == kUnlabelled) continue;
      if (labelled++ % subsample == 0) rows.emplace_back(i, t);
    }
  }
  classify::SvmTrainingSet set;
  set.num_classes = num_classes;
  set.features.resize(static_cast<Eigen::Index>(rows.size()), x.front().cols());
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto [i, t] = rows[r];
    set.features.row(static_cast<Eigen::Index>(r)) = x[i].row(t);
    set.labels.push_back(y[i][t]);
    set.groups.push_back(groups[i]);
  }
  return set;
}

SvmHmm FitSvmHmm(const std::vector<ConstFramesView>& x, const std::vector<LabelTrack>& y,
                 std::vector<int32_t> groups, const SvmHmmArguments& a) {
  if (x.empty() || x.size() != y.size()) {
    throw InvalidArgument(fmt::format(
        "expected as many label arrays as sequences (at least one), found {} sequences and {} "
        "label arrays",
        x.size(), y.size()));
  }
  if (a.subsample < 1) throw InvalidArgument("subsample: expected >= 1");
  for (size_t i = 0; i < x.size(); ++i) {
    if (y[i].num_frames() != x[i].rows()) {
      throw InvalidArgument(fmt::format("y[{}] has {} labels, expected one per frame of X[{}] ({})",
                                        i, y[i].num_frames(), i, x[i].rows()));
    }
    y[i].CheckIds(a.num_classes);
  }
  if (groups.empty()) {
    for (size_t i = 0; i < x.size(); ++i) groups.push_back(static_cast<int32_t>(i));
  }
  if (groups.size() != x.size()) {
    throw InvalidArgument(fmt::format("groups has {} entries, expected one per sequence ({})",
                                      groups.size(), x.size()));
  }
  // Inner group of a trial = the rank of its group among the sorted distinct
  // groups, modulo the inner folds (evaluation.h step 3).
  const std::set<int32_t> distinct(groups.begin(), groups.end());
  const int folds = std::min<int>(a.folds, static_cast<int>(distinct.size()));
  if (folds < 2) {
    throw InvalidArgument(fmt::format(
        "expected at least 2 groups (sequences, or distinct `groups`) for the grouped inner "
        "cross-validation, found {}",
        distinct.size()));
  }
  std::map<int32_t, int32_t> rank;
  for (const int32_t g : distinct) rank.emplace(g, static_cast<int32_t>(rank.size()));
  std::vector<int32_t> inner(groups.size());
  for (size_t i = 0; i < groups.size(); ++i) inner[i] = rank.at(groups[i]) % folds;

  std::vector<size_t> all(x.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const classify::SvmTrainingSet set = TrainingSet(x, y, inner, all, a.subsample, a.num_classes);
  classify::SvmOptions svm_options{.probability = true, .seed = a.seed};
  SvmHmm out;
  out.num_classes = a.num_classes;
  classify::SvmParameters best;
  std::optional<classify::GridSearchResult> grid;
  if (a.c && a.gamma) {
    best = {*a.c, *a.gamma};
    out.svm = classify::TrainSvm(set, best, svm_options);
  } else {
    if (a.c || a.gamma) throw InvalidArgument("C and gamma: give both, or neither (grid search)");
    classify::GridOptions g;
    g.folds = folds;
    g.svm = svm_options;
    grid = classify::GridSearch(set, g);
    best = grid->best;
    out.svm = classify::TrainSvm(set, best, svm_options, &*grid);
  }
  out.details["c"] = best.c;
  out.details["gamma"] = best.gamma;
  out.details["support_vectors"] = out.svm.num_support_vectors();
  // The HMM learns from outputs of SVMs that did not see the trials.
  std::vector<recognition::FrameClassifierOutput> outputs(x.size());
  for (int k = 0; k < folds; ++k) {
    std::vector<size_t> others;
    for (size_t i = 0; i < x.size(); ++i) {
      if (inner[i] != k) others.push_back(i);
    }
    classify::SvmTrainingSet sub = TrainingSet(x, y, inner, others, a.subsample, a.num_classes);
    classify::SvmOptions o = svm_options;
    const std::set<int32_t> sub_groups(sub.groups.begin(), sub.groups.end());
    if (sub_groups.size() < 2) {
      // One group left: alternate frames become the Platt fit's groups.
      for (size_t r = 0; r < sub.groups.size(); ++r) sub.groups[r] = static_cast<int32_t>(r % 2);
      o.probability_folds = 2;
    } else {
      o.probability_folds = std::min<int>(3, static_cast<int>(sub_groups.size()));
    }
    const classify::Svm svm = classify::TrainSvm(sub, best, o);
    for (size_t i = 0; i < x.size(); ++i) {
      if (inner[i] == k) outputs[i] = Classify(svm, x[i]);
    }
  }
  recognition::ClassifierHmmOptions h = recognition::DefaultClassifierHmmOptions();
  h.emission = recognition::ParseEmissionKind(a.emission);
  h.duration = recognition::ParseDuration(a.duration);
  h.decode = recognition::ParseDecodeRule(a.decode);
  if (!(a.emission_weight > 0)) throw InvalidArgument("emission_weight: expected > 0");
  if (!(a.transition_pseudo_count >= 0)) {
    throw InvalidArgument("transition_pseudo_count: expected >= 0");
  }
  h.emission_weight = a.emission_weight;
  h.transition_pseudo_count = a.transition_pseudo_count;
  out.hmm = recognition::ClassifierHmm::Fit(y, outputs, a.num_classes, h);
  return out;
}

std::vector<ConstFramesView> SequencesOf(const py::list& xs, std::vector<FramesArray>& keep) {
  std::vector<ConstFramesView> out;
  for (const auto& x : xs) {
    keep.push_back(AsFrames(x));
    out.push_back(SplitFrames(keep.back(), std::nullopt).views.front());
  }
  return out;
}

}  // namespace

void BindRecognition(py::module_& m) {
  m.def(
      "evaluate",
      [](const py::object& dataset, const std::string& method, const std::string& protocol,
         const std::string& level, const std::string& label_key, const std::string& top_level,
         const std::string& features, const std::string& scaling, double sigma, int subsample,
         uint64_t seed, int threads, int open_set, double rejection_quantile,
         const std::string& output, const std::string& command_line) {
        return Evaluate(DatasetOf(dataset),
                        EvalArguments{method, protocol, level, label_key, top_level, features,
                                      scaling, output, command_line, sigma, subsample, seed,
                                      threads, open_set, rejection_quantile});
      },
      py::arg("dataset"), py::arg("method") = "svm-hmm", py::arg("protocol") = "", py::kw_only(),
      py::arg("level") = "gesture", py::arg("label_key") = "class", py::arg("top_level") = "",
      py::arg("features") = "seed001", py::arg("scaling") = "min-max", py::arg("sigma") = 2.0,
      py::arg("subsample") = 6, py::arg("seed") = 0, py::arg("threads") = 0,
      py::arg("open_set") = 0, py::arg("rejection_quantile") = 0.05, py::arg("output") = "",
      py::arg("command_line") = "",
      R"(`apprentice eval`: `method` under `protocol` (louo, loso, kfold:K, split; "" =
the method's default) on the dataset, per fold fitted on the training
demonstrations only. Per-frame methods (svm, svm-hmm, hmm-network,
gmm-hmm-network, hhmm, hhmm-svm) recognise `level` (hhmm: also `top_level`);
per-series ones (svm-summary, hmm-class, imitation) the metadata `label_key`.
Returns the result file's content as a dict (written to `output` too when
given). The GIL is released; `threads` folds run in parallel (0 = OpenMP's
default); results do not depend on it.)");
  m.def("evaluation_methods", [] {
    std::vector<std::string> all = recognition::SegmentationMethodNames();
    for (auto& name : recognition::ClassificationMethodNames()) all.push_back(name);
    return all;
  });
  m.def(
      "score_segmentation",
      [](const py::list& truth, const py::list& predicted, const std::vector<std::string>& labels) {
        if (truth.size() != predicted.size()) {
          throw InvalidArgument(
              fmt::format("truth has {} trials, predicted {}", truth.size(), predicted.size()));
        }
        std::vector<eval::TrialPrediction> trials;
        for (size_t i = 0; i < truth.size(); ++i) {
          trials.push_back({fmt::format("trial{}", i), TrackOf(truth[i]), TrackOf(predicted[i])});
        }
        const LabelVocabulary vocabulary(labels);
        return JsonToPython(
            io::DumpJson(eval::ScoresToJson(eval::ScoreSegmentation(trials, vocabulary))));
      },
      py::arg("truth"), py::arg("predicted"), py::arg("labels"),
      R"(The segmentation metrics (eval/segmentation_metrics.h) of trials: per trial an
array of label ids per frame (-1 = unlabelled in `truth`, not scored), ids
naming `labels`. Frame accuracy, edit score, F1@{10,25,50}, per class and the
confusion matrix, as fractions.)");

  py::class_<SvmHmm>(m, "_SvmHmm", "The core of apprentice.recognition.SvmHmmRecognizer.")
      .def_static(
          "fit",
          [](const py::list& xs, const py::list& ys, std::vector<int32_t> groups,
             int32_t num_classes, std::optional<double> c, std::optional<double> gamma,
             int subsample, int folds, const std::string& emission, const std::string& duration,
             const std::string& decode, double emission_weight, double transition_pseudo_count,
             uint64_t seed) {
            std::vector<FramesArray> keep;
            const std::vector<ConstFramesView> x = SequencesOf(xs, keep);
            std::vector<LabelTrack> y;
            for (const auto& labels : ys) y.push_back(TrackOf(labels));
            py::gil_scoped_release release;
            return FitSvmHmm(
                x, y, std::move(groups),
                SvmHmmArguments{num_classes, c, gamma, subsample, folds, emission, duration, decode,
                                emission_weight, transition_pseudo_count, seed});
          },
          py::arg("X"), py::arg("y"), py::arg("groups"), py::arg("num_classes"), py::arg("C"),
          py::arg("gamma"), py::arg("subsample"), py::arg("inner_folds"), py::arg("emission"),
          py::arg("duration"), py::arg("decode"), py::arg("emission_weight"),
          py::arg("transition_pseudo_count"), py::arg("seed"))
      .def(
          "predict",
          [](const SvmHmm& self, const py::object& x) {
            const FramesArray a = AsFrames(x);
            const ConstFramesView v = SplitFrames(a, std::nullopt).views.front();
            py::gil_scoped_release release;
            LabelTrack labels = self.hmm->Decode(Classify(self.svm, v));
            py::gil_scoped_acquire gil;
            return ToNumpy(std::vector<int32_t>(labels.labels()));
          },
          py::arg("X"), "Label ids per frame of one sequence (SVM, then the HMM's decoding).")
      .def(
          "predict_frames",
          [](const SvmHmm& self, const py::object& x) {
            const FramesArray a = AsFrames(x);
            const ConstFramesView v = SplitFrames(a, std::nullopt).views.front();
            py::gil_scoped_release release;
            recognition::FrameClassifierOutput o = Classify(self.svm, v);
            py::gil_scoped_acquire gil;
            return py::make_tuple(ToNumpy(std::move(o.decisions)),
                                  ToNumpy(std::move(o.probabilities)));
          },
          py::arg("X"), "The SVM alone: (class per frame, T x C probabilities).")
      .def_property_readonly("details", [](const SvmHmm& self) {
        io::Json d = self.details;
        d["hmm"] = self.hmm->Describe();
        return JsonToPython(io::DumpJson(d));
      });
}

}  // namespace apprentice::python
