// SPDX-License-Identifier: Apache-2.0
// Recognition and evaluation: `apprentice eval`'s two runners
// (recognition::EvaluateSegmentation / EvaluateClassification) over a Dataset,
// the segmentation metrics of eval/segmentation_metrics.h, and the library's
// seed-001 recogniser (recognition/svm_hmm_recognizer.h: the per-frame RBF SVM
// and the ClassifierHmm over its outputs, fitted by the same steps as an eval
// svm-hmm fold, and its model file) that
// apprentice.recognition.SvmHmmRecognizer (a scikit-learn estimator) wraps.

#include <omp.h>

#include <algorithm>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/classify/svm.h"
#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/json.h"
#include "apprentice/recognition/evaluation.h"
#include "apprentice/recognition/isolated.h"
#include "apprentice/recognition/segmentation_methods.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"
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

// The estimator's constructor parameters as the library's options: eval's
// svm-hmm options with a fixed decoder (the estimator has no per-fold decoder
// selection), on a Dataset also its level and feature pipeline.
struct SvmHmmArguments {
  std::optional<double> c, gamma;
  int subsample = 6, folds = 3;
  std::string emission, duration, decode;
  double emission_weight = 0.3, transition_pseudo_count = 1.0;
  uint64_t seed = 0;

  recognition::SvmHmmOptions Options() const {
    if (c.has_value() != gamma.has_value()) {
      throw InvalidArgument("C and gamma: give both, or neither (grid search)");
    }
    if (!(emission_weight > 0)) throw InvalidArgument("emission_weight: expected > 0");
    if (!(transition_pseudo_count >= 0)) {
      throw InvalidArgument("transition_pseudo_count: expected >= 0");
    }
    recognition::SvmHmmOptions o;
    o.subsample = subsample;
    o.grid.folds = folds;
    if (c) o.svm = classify::SvmParameters{*c, *gamma};
    recognition::ClassifierHmmOptions h = recognition::DefaultClassifierHmmOptions();
    h.emission = recognition::ParseEmissionKind(emission);
    h.duration = recognition::ParseDuration(duration);
    h.decode = recognition::ParseDecodeRule(decode);
    h.emission_weight = emission_weight;
    h.transition_pseudo_count = transition_pseudo_count;
    o.hmm = h;
    o.seed = seed;
    return o;
  }
};

// (labels, SVM decisions, SVM probabilities) of one trial.
py::tuple RecognitionToPython(recognition::SvmHmmRecognition r) {
  return py::make_tuple(ToNumpy(std::vector<int32_t>(r.labels.labels())),
                        ToNumpy(std::move(r.svm.decisions)),
                        ToNumpy(std::move(r.svm.probabilities)));
}

const Demonstration& DemonstrationOf(const py::handle& dataset, size_t i) {
  const Dataset& d = DatasetOf(dataset);
  if (i >= d.size()) {
    throw InvalidArgument(fmt::format("demonstration {}: expected an index below {}", i, d.size()));
  }
  return d[i];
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

  py::class_<SvmHmmArguments>(m, "_SvmHmmOptions",
                              "SvmHmmRecognizer's constructor parameters for the library.")
      .def(py::init([](std::optional<double> c, std::optional<double> gamma, int subsample,
                       int inner_folds, std::string emission, std::string duration,
                       std::string decode, double emission_weight, double transition_pseudo_count,
                       uint64_t seed) {
             return SvmHmmArguments{c,
                                    gamma,
                                    subsample,
                                    inner_folds,
                                    std::move(emission),
                                    std::move(duration),
                                    std::move(decode),
                                    emission_weight,
                                    transition_pseudo_count,
                                    seed};
           }),
           py::kw_only(), py::arg("C"), py::arg("gamma"), py::arg("subsample"),
           py::arg("inner_folds"), py::arg("emission"), py::arg("duration"), py::arg("decode"),
           py::arg("emission_weight"), py::arg("transition_pseudo_count"), py::arg("seed"));
  using recognition::SvmHmmRecognizer;
  py::class_<SvmHmmRecognizer>(m, "_SvmHmm",
                               "The core of apprentice.recognition.SvmHmmRecognizer: the "
                               "library's recognition::SvmHmmRecognizer.")
      .def_static(
          "fit",
          [](const py::list& xs, const py::list& ys, std::vector<std::string> groups,
             const std::vector<std::string>& labels, const SvmHmmArguments& a) {
            recognition::SvmHmmTrainingTrials trials;
            std::vector<FramesArray> keep;
            for (const ConstFramesView& x : SequencesOf(xs, keep)) trials.features.emplace_back(x);
            for (const auto& y : ys) trials.truth.push_back(TrackOf(y));
            trials.groups = std::move(groups);
            const LabelVocabulary vocabulary(labels);
            const recognition::SvmHmmOptions o = a.Options();
            py::gil_scoped_release release;
            return recognition::FitSvmHmmRecognizer(trials, vocabulary, o);
          },
          py::arg("X"), py::arg("y"), py::arg("groups"), py::arg("labels"), py::arg("options"),
          "recognition::FitSvmHmmRecognizer on feature frames: X[i] (T_i x D), y[i] label "
          "ids into `labels`, groups one name per sequence (empty: each its own).")
      .def_static(
          "fit_dataset",
          [](const py::object& dataset, const std::string& level, const std::string& features,
             const std::string& scaling, double sigma, const SvmHmmArguments& a) {
            recognition::SvmHmmOptions o = a.Options();
            o.level = level;
            o.features.set = features;
            o.features.scaling = scaling;
            o.features.gaussian_sigma = sigma;
            const Dataset& d = DatasetOf(dataset);
            py::gil_scoped_release release;
            return recognition::FitSvmHmmRecognizer(d, o);
          },
          py::arg("dataset"), py::arg("level"), py::arg("features"), py::arg("scaling"),
          py::arg("sigma"), py::arg("options"),
          "recognition::FitSvmHmmRecognizer on every demonstration of a Dataset (eval's "
          "feature pipeline fitted on them, groups = subjects), as one eval svm-hmm fold.")
      .def_static(
          "load",
          [](const std::string& path) {
            std::optional<recognition::SvmHmmRecognizerFile> file;
            {
              py::gil_scoped_release release;
              file.emplace(recognition::ReadSvmHmmRecognizer(path));
            }
            return py::make_tuple(file->recognizer, file->header.provenance.seed);
          },
          py::arg("path"),
          "Reads an svm-hmm-recognizer model file: (recogniser, the provenance's seed or None).")
      .def(
          "save",
          [](const SvmHmmRecognizer& self, const std::string& path, const std::string& command_line,
             std::optional<uint64_t> seed, std::optional<int> threads) {
            py::gil_scoped_release release;
            recognition::WriteSvmHmmRecognizer(
                path, self,
                CurrentProvenance(command_line, seed, threads.value_or(omp_get_max_threads())));
          },
          py::arg("path"), py::kw_only(), py::arg("command_line") = "",
          py::arg("seed") = py::none(), py::arg("threads") = py::none(),
          "Writes the svm-hmm-recognizer model file (atomically); the provenance records "
          "command_line, seed (the fit's Platt seed, as `recognize fit --seed` records it) "
          "and threads (default: OpenMP's maximum, as the CLI's).")
      .def(
          "recognize",
          [](const SvmHmmRecognizer& self, const py::object& x) {
            const FramesArray a = AsFrames(x);
            const ConstFramesView v = SplitFrames(a, std::nullopt).views.front();
            std::optional<recognition::SvmHmmRecognition> r;
            {
              py::gil_scoped_release release;
              r.emplace(self.RecognizeFeatures(v));
            }
            return RecognitionToPython(std::move(*r));
          },
          py::arg("X"),
          "One sequence of features: (label ids per frame, the SVM's decisions, its T x C "
          "probabilities).")
      .def(
          "recognize_demonstration",
          [](const SvmHmmRecognizer& self, const py::object& dataset, size_t i) {
            const Demonstration& d = DemonstrationOf(dataset, i);
            std::optional<recognition::SvmHmmRecognition> r;
            {
              py::gil_scoped_release release;
              r.emplace(self.Recognize(d));
            }
            return RecognitionToPython(std::move(*r));
          },
          py::arg("dataset"), py::arg("index"),
          "A demonstration through the fitted feature pipeline, as `recognize`.")
      .def_property_readonly("labels",
                             [](const SvmHmmRecognizer& self) { return self.labels().names(); })
      .def_property_readonly("level", &SvmHmmRecognizer::level)
      .def_property_readonly("dimension", &SvmHmmRecognizer::dimension)
      .def_property_readonly("details", [](const SvmHmmRecognizer& self) {
        return JsonToPython(io::DumpJson(self.details()));
      });
}

}  // namespace apprentice::python
