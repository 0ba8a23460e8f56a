// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Frame classifiers for seed 001 section 3.1: an RBF support vector machine (libsvm,
/// one-vs-one, eq. 3-4) with class probabilities fitted by us (Platt sigmoids
/// on seeded, subject-grouped out-of-fold decision values, coupled as libsvm's
/// multiclass method), a fixed (C, gamma) grid chosen by grouped inner
/// cross-validation, and frame subsampling.
///
/// Why libsvm is wrapped and not used as is: its probability fit draws from
/// the global rand() and its model is a C struct with raw pointers. Here a
/// trained Svm is an immutable value with its own copy of the support
/// vectors, thread-safe to evaluate, saved and loaded as JSON (io/svm_file.h), and
/// independent of the thread count and of any global state.
///
/// @code
///   classify::SvmTrainingSet set{features, labels, groups, 6};
///   classify::GridSearchResult g = classify::GridSearch(set, {});     // 3-fold by subject
///   classify::Svm svm = classify::TrainSvm(set, g.best, {.probability = true, .platt = &g});
///   Eigen::VectorXi decisions = svm.Predict(frames);                  // one class per frame
///   FrameMatrix p = svm.PredictProbabilities(frames);                 // T x C, rows sum to 1
/// @endcode

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"

namespace apprentice::classify {

/// Labelled frames to train on. `labels[i]` in [0, num_classes) (classes may
/// be absent: see Svm::trained_classes); `groups[i]` is the group (subject) of
/// frame i for grouped cross-validation -- any integers; frames of one group
/// are never split between inner folds. `groups` may be empty: then frames
/// are dealt to inner folds by a seeded shuffle (SvmOptions::seed).
struct SvmTrainingSet {
  FrameMatrix features;  ///< n x D.
  std::vector<int32_t> labels;
  std::vector<int32_t> groups;
  int32_t num_classes = 0;
};

/// RBF-SVM hyper-parameters: C and the kernel's gamma of exp(-gamma||x - y||^2)
/// (seed 001 eq. 3 with gamma = 1/(2sigma^2)).
struct SvmParameters {
  double c = 1.0;
  double gamma = 1.0;
  friend bool operator==(const SvmParameters&, const SvmParameters&) = default;
};

/// Which solver fits the binary sub-problems. kSmo: ours (src/classify/smo.h:
/// libsvm's algorithm, with the kernel rows of a sub-problem cached across the
/// grid's C values and each C warm-started from the previous one, which
/// libsvm's API cannot do); kLibsvm: libsvm's svm_train, the reference. Both
/// stop at the same tolerance, so their solutions agree to it, not to the bit.
enum class SvmSolver { kSmo, kLibsvm };

/// Options of TrainSvm and of every fit inside GridSearch.
struct SvmOptions {
  SvmSolver solver = SvmSolver::kSmo;
  double tolerance = 1e-3;  ///< libsvm's eps (stopping tolerance).
  double cache_mb = 200.0;  ///< Kernel cache per binary sub-problem (libsvm: per fit).
  bool shrinking = true;
  bool probability = false;  ///< Also fit Platt sigmoids (needs out-of-fold decision values).
  /// Grouped folds for the Platt fit when not taken from a grid search.
  int probability_folds = 3;
  /// Fold assignment (GridSearch's and the Platt fit's) when `groups` is empty.
  uint64_t seed = 0;
  Reporter* reporter = nullptr;
};

/// The number of one-vs-one class pairs of k classes, k(k-1)/2.
int64_t NumPairs(int64_t k);

/// What a model file holds of a trained Svm (io/svm_file.h writes and reads
/// it): libsvm's model in our own arrays. K = trained_classes.size(), l =
/// support_vectors.rows().
struct SvmModel {
  int32_t num_classes = 0;
  Eigen::Index dimension = 0;
  SvmParameters parameters;
  /// Sorted class ids present in training: libsvm's class order (we hand the
  /// frames to libsvm stably sorted by class, so first occurrence = sorted).
  std::vector<int32_t> trained_classes;
  FrameMatrix support_vectors;           ///< l x D, grouped by class as libsvm's model->SV.
  std::vector<int64_t> class_sv_counts;  ///< libsvm's nSV, per trained class.
  Eigen::MatrixXd coefficients;          ///< (K-1) x l, libsvm's sv_coef.
  Eigen::VectorXd rho;                   ///< K(K-1)/2, libsvm's rho.
  Eigen::VectorXd prob_a, prob_b;        ///< Platt sigmoids per pair; empty without probabilities.
  bool probabilities = false;
};

/// A trained multiclass RBF SVM (one-vs-one, majority vote as seed 001 section 3.1,
/// ties to the lower class id as libsvm). Immutable; evaluation is thread-safe.
class Svm {
 public:
  Svm() = default;
  int32_t num_classes() const;
  Eigen::Index dimension() const;
  const SvmParameters& parameters() const;
  int64_t num_support_vectors() const;
  bool has_probabilities() const;
  /// Classes present in the training set (a class absent from it is never predicted).
  const std::vector<int32_t>& trained_classes() const;

  /// One class id per row of `frames` (n x D). Rows with NaN: @throws InvalidArgument.
  Eigen::VectorXi Predict(ConstFramesView frames) const;
  /// n x K*(K-1)/2 pairwise decision values in libsvm's pair order, K =
  /// trained_classes().size(): (c0,c1), (c0,c2), ..., (c1,c2), ... over the
  /// trained classes in increasing id; positive = the pair's first class.
  /// A single trained class (constant classifier) gives n x 0.
  FrameMatrix DecisionValues(ConstFramesView frames) const;
  /// n x num_classes class probabilities (rows sum to 1; classes absent from
  /// training get 0). @throws InvalidArgument unless has_probabilities().
  FrameMatrix PredictProbabilities(ConstFramesView frames) const;
  /// Predict and PredictProbabilities of the same frames from one evaluation
  /// of the decision values (the kernel blocks are most of either's cost).
  /// @throws InvalidArgument unless has_probabilities().
  struct Classified {
    Eigen::VectorXi decisions;
    FrameMatrix probabilities;
  };
  Classified Classify(ConstFramesView frames) const;

  /// The saved members. @throws InvalidArgument on an untrained (empty) Svm.
  const SvmModel& model() const;
  /// The Svm of saved members.
  /// @throws InvalidArgument when they are inconsistent (sizes, class ids,
  ///   counts), naming the member.
  static Svm FromModel(SvmModel model);

  // Implementation detail, public for the free functions below.
  struct State;
  explicit Svm(std::shared_ptr<const State> state);
  const State& state() const { return *state_; }

 private:
  // The state, after checking that there is one and that `frames` fit it.
  const State& Checked(ConstFramesView frames) const;
  std::shared_ptr<const State> state_;
};

/// The grid of seed 001's recipe as the issue fixes it: C  in  {1, 10, 100},
/// gamma  in  {1/4, 1, 4} x 1/(D * var(X)) (scikit-learn's "scale"), var over all training values.
struct GridOptions {
  std::vector<double> c_values = {1.0, 10.0, 100.0};
  std::vector<double> gamma_factors = {0.25, 1.0, 4.0};
  int folds = 3;  ///< Inner folds, grouped (by SvmTrainingSet::groups).
  SvmOptions svm;
  Reporter* reporter = nullptr;
};

/// One grid cell's cross-validated result.
struct GridCell {
  SvmParameters parameters;
  double accuracy = 0.0;  ///< Pooled out-of-fold frame accuracy.
};

/// Result of GridSearch: every cell, the best one, and the best cell's
/// out-of-fold predictions (for the HMM's confusion-matrix emission, seed 001
/// section 3.2, estimated on frames the SVM did not train on) and decision values
/// (for the Platt fit).
struct GridSearchResult {
  std::vector<GridCell> cells;
  SvmParameters best;
  std::vector<int32_t> out_of_fold_predictions;  ///< Per training frame.
  /// Per training frame, pairwise over all num_classes classes (libsvm's pair
  /// order over 0...num_classes-1); NaN for a pair with a class absent from the
  /// training frames of that frame's fold.
  FrameMatrix out_of_fold_decisions;
  std::vector<int32_t> fold_of_frame;  ///< Inner fold of every frame (AssignInnerFolds).
};

/// Chooses (C, gamma) by grouped K-fold cross-validation (fits run in parallel
/// with OpenMP; results identical for any thread count). Ties go to the
/// earlier cell (smaller C, then smaller gamma).
/// @throws InvalidArgument on empty input, mismatched sizes, labels outside
///   [0, num_classes), NaN features, fewer groups than folds.
GridSearchResult GridSearch(const SvmTrainingSet& set, const GridOptions& options = {});

/// Trains on all of `set` with `parameters`. With options.probability, the
/// Platt sigmoids are fitted on out-of-fold decision values: those of
/// `grid` when given (same parameters), else from options.probability_folds
/// grouped folds.
Svm TrainSvm(const SvmTrainingSet& set, const SvmParameters& parameters,
             const SvmOptions& options = {}, const GridSearchResult* grid = nullptr);

/// Every `rate`-th frame (rate >= 1), starting at `offset`: the row indices kept.
std::vector<Eigen::Index> SubsampleIndices(Eigen::Index frames, int rate, int offset = 0);

// Building blocks, public for tests and for callers with their own decision values.

/// A Platt sigmoid: P(pair's first class | f) = 1 / (1 + exp(a*f + b)).
struct PlattSigmoid {
  double a = 0.0;
  double b = 0.0;
};

/// Platt's sigmoid fitted by Lin, Lin & Weng (2007, "A note on Platt's
/// probabilistic outputs for support vector machines", Algorithm 1), as
/// libsvm's sigmoid_train: `labels[i] > 0` marks the pair's first class.
/// No values give a = b = 0 (probability 1/2).
/// @throws InvalidArgument on mismatched sizes or non-finite values.
PlattSigmoid FitPlattSigmoid(std::span<const double> decision_values,
                             std::span<const double> labels);

/// The sigmoid's probability of the first class (libsvm's sigmoid_predict).
double PlattProbability(double decision_value, const PlattSigmoid& sigmoid);

/// Multiclass probabilities from pairwise ones, r(i, j) = P(i | i or j),
/// r(i, j) + r(j, i) = 1: Wu, Lin & Weng (2004) method 2, as libsvm's
/// multiclass_probability. @throws InvalidArgument unless r is square, k >= 2.
Eigen::VectorXd CouplePairwiseProbabilities(const Eigen::MatrixXd& r);

/// The inner fold of every frame, as GridSearch and the Platt fit assign it:
/// with groups, whole groups largest first (ties: smaller id) to the fold with
/// fewest frames so far (ties: lower fold); without groups, a `seed`ed shuffle
/// dealt round-robin. @throws InvalidArgument with fewer groups than folds.
std::vector<int32_t> AssignInnerFolds(const SvmTrainingSet& set, int folds, uint64_t seed = 0);

/// scikit-learn's gamma = "scale": 1 / (D * var(X)), var over all values (1 when var = 0).
double ScaleGamma(ConstFramesView features);

}  // namespace apprentice::classify
