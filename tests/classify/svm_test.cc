// SPDX-License-Identifier: Apache-2.0
#include "apprentice/classify/svm.h"
#include "test_util.h"

#include <svm.h>  // libsvm itself, as the reference of prediction

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <omp.h>

#include "apprentice/io/json.h"
#include "apprentice/io/svm_file.h"
#include "smo.h"
#include "test_paths.h"

namespace apprentice::classify {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using ::testing::HasSubstr;

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

// A fixture of tests/data/classify/ (written by tests/classify/make_svm_fixtures.py).
FrameMatrix ReadFixture(const std::string& name) {
  const std::string path = apprentice::testing::TestDataDir() + "/classify/" + name;
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot open fixture " << path;
    return FrameMatrix();
  }
  std::string line;
  std::getline(in, line);
  const auto cols = static_cast<Eigen::Index>(std::count(line.begin(), line.end(), ',') + 1);
  std::vector<double> values;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) values.push_back(std::strtod(field.c_str(), nullptr));
  }
  const auto rows = static_cast<Eigen::Index>(values.size()) / cols;
  FrameMatrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = values[static_cast<size_t>(i)];
  return m;
}

// Gaussian blobs with overlap: `per_class` frames of each class around
// centres 2 apart, in `groups` interleaved groups. Box-Muller on mt19937_64
// (whose sequence the standard fixes), not std::normal_distribution.
SvmTrainingSet Blobs(int classes, int per_class, int dims, int groups, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };
  auto normal = [&] {
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(6.283185307179586 * uniform());
  };
  SvmTrainingSet set;
  set.num_classes = classes;
  set.features.resize(classes * per_class, dims);
  for (int i = 0; i < classes * per_class; ++i) {
    const int c = i % classes;
    for (int d = 0; d < dims; ++d)
      set.features(i, d) = (d == c % dims ? 2.0 * (1 + c / dims) : 0.0) + normal();
    set.labels.push_back(c);
    set.groups.push_back((i / classes) % groups);
  }
  return set;
}

// libsvm's own model of the same problem: svm_train on the frames stably
// sorted by class (as the wrapper hands them over).
struct LibsvmReference {
  std::vector<svm_node> nodes;
  std::vector<svm_node*> x;
  std::vector<double> y;
  svm_problem problem{};
  svm_parameter parameter{};
  svm_model* model = nullptr;
  LibsvmReference(const SvmTrainingSet& set, const SvmParameters& p) {
    const auto n = set.features.rows(), d = set.features.cols();
    std::vector<Eigen::Index> order(static_cast<size_t>(n));
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](Eigen::Index a, Eigen::Index b) { return set.labels[a] < set.labels[b]; });
    nodes.resize(static_cast<size_t>(n * (d + 1)));
    for (Eigen::Index i = 0; i < n; ++i) {
      svm_node* row = nodes.data() + i * (d + 1);
      for (Eigen::Index c = 0; c < d; ++c)
        row[c] = {static_cast<int>(c + 1), set.features(order[i], c)};
      row[d] = {-1, 0.0};
      x.push_back(row);
      y.push_back(set.labels[order[i]]);
    }
    problem = {static_cast<int>(n), y.data(), x.data()};
    parameter.svm_type = C_SVC;
    parameter.kernel_type = RBF;
    parameter.gamma = p.gamma;
    parameter.C = p.c;
    parameter.eps = 1e-3;
    parameter.cache_size = 200;
    parameter.shrinking = 1;
    model = svm_train(&problem, &parameter);
  }
  ~LibsvmReference() { svm_free_and_destroy_model(&model); }
  // Decision values and prediction of one frame.
  std::pair<std::vector<double>, int32_t> Predict(const Eigen::VectorXd& frame) const {
    std::vector<svm_node> row;
    for (Eigen::Index c = 0; c < frame.size(); ++c)
      row.push_back({static_cast<int>(c + 1), frame[c]});
    row.push_back({-1, 0.0});
    std::vector<double> dec(static_cast<size_t>(model->nr_class * (model->nr_class - 1) / 2));
    const double label = svm_predict_values(model, row.data(), dec.data());
    return {dec, static_cast<int32_t>(label)};
  }
};

void SilentPrint(const char*) {}

TEST(ClassifySvm, DecisionsMatchLibsvmPredictValues) {
  svm_set_print_string_function(&SilentPrint);
  const SvmTrainingSet set = Blobs(4, 40, 3, 4, 7);
  const SvmParameters p{.c = 10.0, .gamma = 0.5};
  const Svm svm = TrainSvm(set, p, {.solver = SvmSolver::kLibsvm});
  const LibsvmReference ref(set, p);
  ASSERT_EQ(svm.num_support_vectors(), ref.model->l);
  // Frames spread well beyond the blobs, so that three-way vote ties occur.
  const SvmTrainingSet probe = Blobs(4, 200, 3, 1, 8);
  const FrameMatrix frames = probe.features * 1.7;
  const FrameMatrix ours = svm.DecisionValues(View(frames));
  const Eigen::VectorXi predicted = svm.Predict(View(frames));
  int ties = 0;
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    const auto [dec, label] = ref.Predict(frames.row(t).transpose());
    ASSERT_EQ(ours.cols(), static_cast<Eigen::Index>(dec.size()));
    for (size_t q = 0; q < dec.size(); ++q) {
      EXPECT_NEAR(ours(t, static_cast<Eigen::Index>(q)), dec[q],
                  1e-9 * std::max(1.0, std::fabs(dec[q])))
          << "frame " << t << " pair " << q;
    }
    EXPECT_EQ(predicted[t], label) << "frame " << t;
    std::vector<int> votes(4, 0);
    for (int i = 0, q = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j, ++q) ++votes[dec[static_cast<size_t>(q)] > 0 ? i : j];
    }
    ties +=
        std::count(votes.begin(), votes.end(), *std::max_element(votes.begin(), votes.end())) > 1;
  }
  EXPECT_GT(ties, 0) << "the probe frames should exercise libsvm's tie rule";
}

// scikit-learn 1.2.1's SVC (its own copy of libsvm), fixtures written by
// tests/classify/make_svm_fixtures.py.
void ExpectMatchesSklearn(const std::string& name, int32_t num_classes,
                          const std::vector<int32_t>& classes) {
  const FrameMatrix train = ReadFixture("svc_" + name + "_train.csv");
  const FrameMatrix test = ReadFixture("svc_" + name + "_test.csv");
  const FrameMatrix model = ReadFixture("svc_" + name + "_model.csv");
  ASSERT_GT(train.rows(), 0);
  const Eigen::Index d = train.cols() - 1;
  SvmTrainingSet set;
  set.num_classes = num_classes;
  set.features = train.rightCols(d);
  for (Eigen::Index i = 0; i < train.rows(); ++i)
    set.labels.push_back(static_cast<int32_t>(train(i, 0)));
  const Svm svm =
      TrainSvm(set, {.c = model(0, 0), .gamma = model(0, 1)}, {.solver = SvmSolver::kLibsvm});
  EXPECT_EQ(svm.trained_classes(), classes);
  int64_t nsv = 0;
  for (size_t k = 0; k < classes.size(); ++k)
    nsv += static_cast<int64_t>(model(0, 2 + static_cast<Eigen::Index>(k)));
  EXPECT_EQ(svm.num_support_vectors(), nsv);
  const FrameMatrix x = test.leftCols(d);
  const Eigen::VectorXi predicted = svm.Predict(View(x));
  const FrameMatrix dec = svm.DecisionValues(View(x));
  const Eigen::Index pairs = test.cols() - d - 1;
  ASSERT_EQ(dec.cols(), pairs);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    EXPECT_EQ(predicted[t], static_cast<int>(test(t, d))) << name << " frame " << t;
    for (Eigen::Index q = 0; q < pairs; ++q) {
      // Same solver on the same sub-problems; only the kernel's summation
      // order differs (our ||x||^2 + ||s||^2 - 2x*s against sklearn's dense loop).
      EXPECT_NEAR(dec(t, q), test(t, d + 1 + q),
                  1e-9 * std::max(1.0, std::fabs(test(t, d + 1 + q))))
          << name << " frame " << t << " pair " << q;
    }
  }
}

TEST(ClassifySvm, MatchesSklearnSvcMulticlassWithNonContiguousClasses) {
  ExpectMatchesSklearn("multi", 5, {0, 2, 4});
}

TEST(ClassifySvm, MatchesSklearnSvcBinary) { ExpectMatchesSklearn("binary", 4, {1, 3}); }

TEST(ClassifySvm, PlattFitMatchesTranscriptionOfLibsvm) {
  const FrameMatrix c = ReadFixture("platt_case.csv");
  const FrameMatrix expected = ReadFixture("platt_result.csv");
  std::vector<double> dec(c.rows()), labels(c.rows());
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    dec[i] = c(i, 0);
    labels[i] = c(i, 1);
  }
  const PlattSigmoid s = FitPlattSigmoid(dec, labels);
  EXPECT_NEAR(s.a, expected(0, 0), 1e-12);
  EXPECT_NEAR(s.b, expected(0, 1), 1e-12);
  // Optimality (Lin, Lin & Weng 2007 eq. 5): the gradient of the regularised
  // log-likelihood vanishes at (a, b), within the stopping tolerance 1e-5.
  double prior1 = 0;
  for (double l : labels) prior1 += l > 0;
  const double prior0 = static_cast<double>(labels.size()) - prior1;
  double g1 = 0, g2 = 0;
  for (size_t i = 0; i < dec.size(); ++i) {
    const double t = labels[i] > 0 ? (prior1 + 1) / (prior1 + 2) : 1 / (prior0 + 2);
    const double p = PlattProbability(dec[i], s);
    g1 += dec[i] * (t - p);
    g2 += t - p;
  }
  EXPECT_LT(std::fabs(g1), 1e-5);
  EXPECT_LT(std::fabs(g2), 1e-5);
  EXPECT_LT(s.a, 0.0) << "positive decision values mean the first class";
  // No values: the fit's starting point log(1/1) = 0, probability 1/2.
  const PlattSigmoid empty = FitPlattSigmoid({}, {});
  EXPECT_EQ(empty.a, 0.0);
  EXPECT_EQ(empty.b, 0.0);
}

TEST(ClassifySvm, CouplingMatchesTranscriptionOfLibsvm) {
  const FrameMatrix r = ReadFixture("coupling_case.csv");
  const FrameMatrix expected = ReadFixture("coupling_result.csv");
  const Eigen::VectorXd p = CouplePairwiseProbabilities(r);
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_NEAR(p[i], expected(0, i), 1e-12) << i;
  EXPECT_NEAR(p.sum(), 1.0, 1e-12);
  // Consistent pairwise probabilities r(i, j) = p_i / (p_i + p_j) give back p
  // (Wu, Lin & Weng 2004 section 4: the exact solution when one exists).
  const Eigen::Vector3d truth(0.5, 0.3, 0.2);
  Eigen::MatrixXd consistent = Eigen::MatrixXd::Zero(3, 3);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != j) consistent(i, j) = truth[i] / (truth[i] + truth[j]);
    }
  }
  // libsvm stops when max_t |(Qp)_t - p^TQp| < 0.005 / k, so only to ~1e-3.
  const Eigen::VectorXd back = CouplePairwiseProbabilities(consistent);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], truth[i], 2e-3);
  EXPECT_THAT(InvalidArgumentMessage([] { CouplePairwiseProbabilities(Eigen::MatrixXd(2, 3)); }),
              HasSubstr("2 × 3"));
}

TEST(ClassifySvm, ProbabilitiesSumToOneAndAbsentClassesGetZero) {
  SvmTrainingSet set = Blobs(4, 30, 3, 3, 11);
  // Classes 0, 1, 3 of 5: 2 and 4 are absent.
  for (auto& l : set.labels) l = l == 2 ? 3 : l;
  set.num_classes = 5;
  const Svm svm = TrainSvm(set, {.c = 10.0, .gamma = 0.5}, {.probability = true});
  ASSERT_TRUE(svm.has_probabilities());
  EXPECT_EQ(svm.trained_classes(), (std::vector<int32_t>{0, 1, 3}));
  const FrameMatrix frames = Blobs(4, 50, 3, 1, 12).features * 1.5;
  const FrameMatrix p = svm.PredictProbabilities(View(frames));
  const Eigen::VectorXi predicted = svm.Predict(View(frames));
  ASSERT_EQ(p.cols(), 5);
  int agree = 0;
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    EXPECT_NEAR(p.row(t).sum(), 1.0, 1e-12) << t;
    EXPECT_EQ(p(t, 2), 0.0);
    EXPECT_EQ(p(t, 4), 0.0);
    EXPECT_TRUE(predicted[t] != 2 && predicted[t] != 4);
    Eigen::Index best;
    p.row(t).maxCoeff(&best);
    agree += best == predicted[t];
  }
  // Probability argmax and vote usually agree (they are different rules).
  EXPECT_GT(agree, p.rows() * 8 / 10);
}

// Classify is Predict and PredictProbabilities from one evaluation of the
// decision values: the same numbers, to the bit; and the same errors.
TEST(ClassifySvm, ClassifyIsPredictAndPredictProbabilities) {
  const SvmTrainingSet set = Blobs(4, 30, 3, 3, 13);
  const Svm svm = TrainSvm(set, {.c = 10.0, .gamma = 0.5}, {.probability = true});
  const FrameMatrix frames = Blobs(4, 70, 3, 1, 14).features * 1.5;
  const Svm::Classified c = svm.Classify(View(frames));
  EXPECT_EQ(c.decisions, svm.Predict(View(frames)));
  EXPECT_EQ(c.probabilities, svm.PredictProbabilities(View(frames)));
  EXPECT_THAT(InvalidArgumentMessage([&] { Svm().Classify(View(frames)); }),
              HasSubstr("found an empty one"));
  const Svm plain = TrainSvm(set, {.c = 10.0, .gamma = 0.5}, {});
  EXPECT_THAT(InvalidArgumentMessage([&] { plain.Classify(View(frames)); }),
              HasSubstr("without Platt sigmoids"));
}

TEST(ClassifySvm, BinaryProbabilityIsMonotoneInTheDecisionValue) {
  const SvmTrainingSet set = Blobs(2, 60, 2, 3, 13);
  const Svm svm = TrainSvm(set, {.c = 1.0, .gamma = 0.5}, {.probability = true});
  const FrameMatrix frames = Blobs(2, 100, 2, 1, 14).features * 2.0;
  const FrameMatrix dec = svm.DecisionValues(View(frames));
  const FrameMatrix p = svm.PredictProbabilities(View(frames));
  std::vector<Eigen::Index> order(static_cast<size_t>(frames.rows()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return dec(a, 0) < dec(b, 0); });
  for (size_t i = 1; i < order.size(); ++i) EXPECT_LE(p(order[i - 1], 0), p(order[i], 0));
  EXPECT_LT(p(order.front(), 0), 0.5);
  EXPECT_GT(p(order.back(), 0), 0.5);
}

TEST(ClassifySvm, SingleClassIsAConstantClassifier) {
  SvmTrainingSet set = Blobs(1, 10, 2, 2, 15);
  for (auto& l : set.labels) l = 2;
  set.num_classes = 3;
  const Svm svm = TrainSvm(set, {.c = 1.0, .gamma = 1.0}, {.probability = true});
  EXPECT_EQ(svm.num_support_vectors(), 0);
  EXPECT_EQ(svm.trained_classes(), std::vector<int32_t>{2});
  const FrameMatrix x = FrameMatrix::Random(5, 2);
  EXPECT_EQ(svm.Predict(View(x)), Eigen::VectorXi::Constant(5, 2));
  EXPECT_EQ(svm.DecisionValues(View(x)).cols(), 0);
  const FrameMatrix p = svm.PredictProbabilities(View(x));
  for (Eigen::Index t = 0; t < 5; ++t) EXPECT_EQ(p.row(t), Eigen::RowVector3d(0, 0, 1));
}

TEST(ClassifySvm, RejectsInvalidInput) {
  SvmTrainingSet set = Blobs(2, 10, 2, 2, 16);
  SvmTrainingSet nan = set;
  nan.features(7, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(InvalidArgumentMessage([&] { TrainSvm(nan, {}); }), HasSubstr("row 7, column 1"));
  SvmTrainingSet bad_label = set;
  bad_label.labels[3] = 2;
  EXPECT_THAT(InvalidArgumentMessage([&] { TrainSvm(bad_label, {}); }),
              HasSubstr("label of frame 3: expected a class in [0, 2), found 2"));
  SvmTrainingSet short_labels = set;
  short_labels.labels.pop_back();
  EXPECT_THAT(InvalidArgumentMessage([&] { TrainSvm(short_labels, {}); }),
              HasSubstr("expected 20 labels"));
  EXPECT_THAT(InvalidArgumentMessage([&] { TrainSvm(set, {.c = 0.0, .gamma = 1.0}); }),
              HasSubstr("C = 0"));
  EXPECT_THAT(InvalidArgumentMessage([&] { GridSearch(set, {.folds = 3}); }),
              HasSubstr("expected at least 3 groups for 3 grouped folds, found 2"));
  const Svm svm = TrainSvm(set, {});
  FrameMatrix x = FrameMatrix::Zero(3, 2);
  x(2, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(InvalidArgumentMessage([&] { svm.Predict(View(x)); }), HasSubstr("row 2, column 0"));
  const FrameMatrix wide = FrameMatrix::Zero(3, 4);
  EXPECT_THAT(InvalidArgumentMessage([&] { svm.Predict(View(wide)); }),
              HasSubstr("expected 2 features per frame, found 4"));
  EXPECT_THAT(InvalidArgumentMessage([&] { svm.PredictProbabilities(View(x)); }),
              HasSubstr("probability = true"));
  EXPECT_THAT(InvalidArgumentMessage([] { SubsampleIndices(10, 0); }), HasSubstr("rate 0"));
}

TEST(ClassifySvm, SubsampleIndicesKeepsEveryRateThFrame) {
  EXPECT_EQ(SubsampleIndices(10, 3, 1), (std::vector<Eigen::Index>{1, 4, 7}));
  EXPECT_EQ(SubsampleIndices(6, 1), (std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(SubsampleIndices(2, 6, 3).empty());
}

TEST(ClassifySvm, ScaleGammaIsOneOverDimensionTimesVariance) {
  // Values {0, 1, 2, 3}: mean 1.5, population variance 1.25; D = 2 -> 1 / 2.5.
  FrameMatrix x(2, 2);
  x << 0, 1, 2, 3;
  EXPECT_DOUBLE_EQ(ScaleGamma(View(x)), 0.4);
  EXPECT_EQ(ScaleGamma(View(FrameMatrix::Ones(3, 2))), 1.0);
}

TEST(ClassifySvm, InnerFoldsKeepGroupsWholeAndBalanceFrames) {
  // Group sizes 7:5, 3:3, 9:3, 1:2 (id:frames). Largest first, ties to the
  // smaller id: 7 -> fold 0 (5), 3 -> fold 1 (3), 9 -> fold 1 (6), 1 -> fold 0 (7).
  SvmTrainingSet set;
  set.num_classes = 1;
  set.groups = {7, 7, 7, 7, 7, 3, 3, 3, 9, 9, 9, 1, 1};
  set.labels.assign(set.groups.size(), 0);
  set.features = FrameMatrix::Zero(13, 1);
  const auto folds = AssignInnerFolds(set, 2);
  const std::vector<int32_t> expected = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0};
  EXPECT_EQ(folds, expected);
  // Without groups: a seeded deal, round-robin sizes.
  set.groups.clear();
  const auto a = AssignInnerFolds(set, 3, 5), b = AssignInnerFolds(set, 3, 5);
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::count(a.begin(), a.end(), 0), 5);
  EXPECT_EQ(std::count(a.begin(), a.end(), 2), 4);
  EXPECT_NE(a, AssignInnerFolds(set, 3, 6));
}

bool Identical(const FrameMatrix& a, const FrameMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

TEST(ClassifySvm, GridSearchIsIdenticalForAnyThreadCount) {
  SvmTrainingSet set = Blobs(3, 40, 3, 6, 17);
  // Class 2 only in group 0, so the fold holding group 0 trains without it (NaN pairs).
  for (size_t i = 0; i < set.labels.size(); ++i) {
    if (set.labels[i] == 2 && set.groups[i] > 0) set.labels[i] = 1;
  }
  const GridOptions options{.c_values = {1.0, 10.0}, .gamma_factors = {0.5, 2.0}, .folds = 3};
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const GridSearchResult one = GridSearch(set, options);
  omp_set_num_threads(2);
  const GridSearchResult two = GridSearch(set, options);
  omp_set_num_threads(saved);
  ASSERT_EQ(one.cells.size(), 4u);
  for (size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(one.cells[c].accuracy, two.cells[c].accuracy);
    EXPECT_EQ(one.cells[c].parameters, two.cells[c].parameters);
  }
  EXPECT_EQ(one.best, two.best);
  EXPECT_EQ(one.out_of_fold_predictions, two.out_of_fold_predictions);
  EXPECT_TRUE(Identical(one.out_of_fold_decisions, two.out_of_fold_decisions));
  EXPECT_EQ(one.fold_of_frame, two.fold_of_frame);
  // gamma = factor / (D * var(X)).
  EXPECT_DOUBLE_EQ(one.cells[1].parameters.gamma, 2.0 * ScaleGamma(View(set.features)));
  EXPECT_EQ(one.cells[2].parameters.c, 10.0);
  // The best cell is the first with the highest accuracy.
  double best = 0;
  for (const auto& c : one.cells) best = std::max(best, c.accuracy);
  const auto first = std::find_if(one.cells.begin(), one.cells.end(),
                                  [&](const auto& c) { return c.accuracy == best; });
  EXPECT_EQ(one.best, first->parameters);

  // Out-of-fold values are those of a fit on the other folds (by hand for fold 0).
  SvmTrainingSet train;
  train.num_classes = set.num_classes;
  std::vector<Eigen::Index> held_out;
  std::vector<Eigen::Index> kept;
  for (size_t i = 0; i < set.labels.size(); ++i) {
    (one.fold_of_frame[i] == 0 ? held_out : kept).push_back(static_cast<Eigen::Index>(i));
  }
  train.features = set.features(kept, Eigen::all);
  for (auto i : kept) train.labels.push_back(set.labels[i]);
  const Svm fold0 = TrainSvm(train, one.best);
  const FrameMatrix x = set.features(held_out, Eigen::all);
  const Eigen::VectorXi predicted = fold0.Predict(View(x));
  for (size_t i = 0; i < held_out.size(); ++i) {
    EXPECT_EQ(predicted[static_cast<Eigen::Index>(i)], one.out_of_fold_predictions[held_out[i]]);
  }
  int nan_rows = 0;
  for (Eigen::Index r = 0; r < one.out_of_fold_decisions.rows(); ++r) {
    nan_rows += std::isnan(one.out_of_fold_decisions(r, 1));  // pair (0, 2)
  }
  EXPECT_GT(nan_rows, 0) << "a fold trained without class 2 has no (0, 2) decision";

  // Platt sigmoids from the grid: deterministic, and parameters must match.
  const Svm svm = TrainSvm(set, one.best, {.probability = true}, &one);
  const Svm again = TrainSvm(set, two.best, {.probability = true}, &two);
  EXPECT_TRUE(Identical(svm.PredictProbabilities(View(set.features)),
                        again.PredictProbabilities(View(set.features))));
  EXPECT_THAT(InvalidArgumentMessage(
                  [&] { TrainSvm(set, {.c = 123.0, .gamma = 1.0}, {.probability = true}, &one); }),
              HasSubstr("found parameters C = 123"));
}

TEST(ClassifySvm, JsonRoundTripGivesBitIdenticalOutputs) {
  const SvmTrainingSet set = Blobs(3, 30, 4, 3, 19);
  const Svm svm = TrainSvm(set, {.c = 10.0, .gamma = 0.3}, {.probability = true});
  const std::string text = io::DumpJson(io::SvmToJson(svm));
  const io::JsonDocument doc = io::ParseJson(text, "svm.json");
  const Svm back = io::SvmFromJson(doc.root());
  EXPECT_EQ(back.trained_classes(), svm.trained_classes());
  EXPECT_EQ(back.parameters(), svm.parameters());
  const FrameMatrix frames = Blobs(3, 40, 4, 1, 20).features;
  EXPECT_EQ(back.Predict(View(frames)), svm.Predict(View(frames)));
  EXPECT_TRUE(Identical(back.DecisionValues(View(frames)), svm.DecisionValues(View(frames))));
  EXPECT_TRUE(
      Identical(back.PredictProbabilities(View(frames)), svm.PredictProbabilities(View(frames))));
  EXPECT_EQ(io::DumpJson(io::SvmToJson(back)), text);
}

TEST(ClassifySvm, JsonReaderRejectsMalformedModels) {
  const Svm svm = TrainSvm(Blobs(2, 10, 2, 2, 21), {});
  const io::Json good = io::SvmToJson(svm);
  auto message = [](const io::Json& j) {
    return apprentice::testing::MessageOf<InputError>([&] {
      const io::JsonDocument doc(j, "svm.json");
      io::SvmFromJson(doc.root());
    });
  };
  io::Json j = good;
  j["support_vectors"].erase(0);
  EXPECT_THAT(message(j), HasSubstr("svm.json:/support_vectors"));
  j = good;
  j["typo"] = 1;
  EXPECT_THAT(message(j), HasSubstr("typo"));
  j = good;
  j["trained_classes"] = {1, 0};
  EXPECT_THAT(message(j), HasSubstr("increasing"));
  j = good;
  j["gamma"] = -1.0;
  EXPECT_THAT(message(j), HasSubstr("/gamma"));
  j = good;
  j["rho"].push_back(0.5);
  EXPECT_THAT(message(j), HasSubstr("/rho"));
}

TEST(ClassifySvm, FromModelRefusesInconsistentMembers) {
  const Svm svm = TrainSvm(Blobs(3, 12, 2, 3, 22), {}, {.probability = true});
  const Svm same = Svm::FromModel(svm.model());
  const FrameMatrix frames = Blobs(3, 5, 2, 1, 23).features;
  EXPECT_TRUE(Identical(same.DecisionValues(View(frames)), svm.DecisionValues(View(frames))));
  SvmModel m = svm.model();
  m.class_sv_counts.back() += 1;
  EXPECT_THAT(InvalidArgumentMessage([&] { Svm::FromModel(m); }), HasSubstr("disagree in size"));
  m = svm.model();
  m.trained_classes = {2, 1, 0};
  EXPECT_THAT(InvalidArgumentMessage([&] { Svm::FromModel(m); }), HasSubstr("increasing id"));
  m = svm.model();
  m.prob_b.resize(1);
  EXPECT_THAT(InvalidArgumentMessage([&] { Svm::FromModel(m); }), HasSubstr("Platt"));
  EXPECT_THAT(InvalidArgumentMessage([] { Svm{}.model(); }), HasSubstr("empty"));
}

// Our SMO (smo.h) against libsvm: with a tight tolerance both reach the same
// optimum, so decision values agree to about the tolerance (not to the bit:
// the iterates differ in float rounding and in the active-set order).
TEST(ClassifySmo, DecisionsMatchLibsvmToTheSolverTolerance) {
  const SvmTrainingSet probe = Blobs(4, 50, 3, 1, 9);
  const FrameMatrix frames = probe.features * 1.3;
  for (const int classes : {2, 4}) {
    const SvmTrainingSet set = Blobs(classes, 40, 3, 4, 21);
    for (const bool shrinking : {true, false}) {
      for (const SvmParameters p :
           {SvmParameters{.c = 1.0, .gamma = 0.3}, SvmParameters{.c = 100.0, .gamma = 2.0}}) {
        SvmOptions options{.tolerance = 1e-7, .shrinking = shrinking};
        const Svm ours = TrainSvm(set, p, options);
        options.solver = SvmSolver::kLibsvm;
        const Svm ref = TrainSvm(set, p, options);
        const FrameMatrix a = ours.DecisionValues(View(frames));
        const FrameMatrix b = ref.DecisionValues(View(frames));
        ASSERT_EQ(a.cols(), b.cols());
        EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-4)
            << classes << " classes, C = " << p.c << ", shrinking " << shrinking;
        EXPECT_LT((ours.model().rho - ref.model().rho).cwiseAbs().maxCoeff(), 1e-4);
        EXPECT_EQ(ours.Predict(View(frames)), ref.Predict(View(frames)));
      }
    }
  }
}

// The binary dual 1/2 a'Qa - e'a of a solution, its largest KKT violation
// (libsvm's m(a) - M(a), from a gradient recomputed in double), and a brute
// force over every pair (i, j): no feasible two-variable step decreases the
// objective by more than the tolerance allows.
struct DualCheck {
  double objective = 0, violation = 0, best_pair_gain = 0;
};

DualCheck CheckDual(const FrameMatrix& x, const std::vector<int8_t>& y, double gamma, double c,
                    const Eigen::VectorXd& alpha) {
  const Eigen::Index l = x.rows();
  Eigen::MatrixXd q(l, l);
  for (Eigen::Index i = 0; i < l; ++i) {
    for (Eigen::Index j = 0; j < l; ++j) {
      q(i, j) = y[i] * y[j] * std::exp(-gamma * (x.row(i) - x.row(j)).squaredNorm());
    }
  }
  DualCheck out;
  const Eigen::VectorXd g = q * alpha - Eigen::VectorXd::Ones(l);
  out.objective = 0.5 * alpha.dot(q * alpha) - alpha.sum();
  double up = -1e300, low = 1e300;  // max over I_up of -y G, min over I_low of -y G
  for (Eigen::Index i = 0; i < l; ++i) {
    const bool in_up = (y[i] > 0 && alpha[i] < c) || (y[i] < 0 && alpha[i] > 0);
    const bool in_low = (y[i] > 0 && alpha[i] > 0) || (y[i] < 0 && alpha[i] < c);
    if (in_up) up = std::max(up, -y[i] * g[i]);
    if (in_low) low = std::min(low, -y[i] * g[i]);
  }
  out.violation = up - low;
  // Step a_i += y_i t, a_j -= y_j t keeps y'a = 0; the exact minimiser in t, clipped to the box.
  for (Eigen::Index i = 0; i < l; ++i) {
    for (Eigen::Index j = 0; j < l; ++j) {
      if (i == j) continue;
      const double slope = y[i] * g[i] - y[j] * g[j];
      const double curv = q(i, i) + q(j, j) - 2 * y[i] * y[j] * q(i, j);
      double t = curv > 1e-12 ? -slope / curv : (slope > 0 ? -1e300 : 1e300);
      auto range = [&](Eigen::Index k, double sign, double& lo, double& hi) {
        // a_k + sign * y_k t in [0, C]
        const double s = sign * y[k];
        const double t0 = (0 - alpha[k]) / s, t1 = (c - alpha[k]) / s;
        lo = std::max(lo, std::min(t0, t1));
        hi = std::min(hi, std::max(t0, t1));
      };
      double lo = -1e300, hi = 1e300;
      range(i, 1, lo, hi);
      range(j, -1, lo, hi);
      t = std::clamp(t, lo, hi);
      const double gain = -(slope * t + 0.5 * curv * t * t);
      out.best_pair_gain = std::max(out.best_pair_gain, gain);
    }
  }
  return out;
}

TEST(ClassifySmo, BinaryDualIsOptimalByBruteForceAndMatchesLibsvm) {
  svm_set_print_string_function(&SilentPrint);
  const SvmTrainingSet set = Blobs(2, 30, 2, 1, 5);
  FrameMatrix x(60, 2);
  std::vector<int8_t> y;
  // libsvm's binary layout: the frames of class 0 (+1), then of class 1 (-1).
  Eigen::Index r = 0;
  for (int cls : {0, 1}) {
    for (Eigen::Index i = 0; i < 60; ++i) {
      if (set.labels[i] != cls) continue;
      x.row(r++) = set.features.row(i);
      y.push_back(cls == 0 ? 1 : -1);
    }
  }
  const double gamma = 0.7, eps = 1e-3;
  for (const double c : {0.5, 10.0}) {
    smo::KernelRows kernel(x, gamma, 1.0);
    const smo::Solution s = smo::Solve(kernel, y, c, eps, true);
    const DualCheck ours = CheckDual(x, y, gamma, c, s.alpha);
    EXPECT_LT(ours.violation, eps * 1.01) << "C = " << c;
    EXPECT_LT(ours.best_pair_gain, eps * eps) << "C = " << c;
    EXPECT_NEAR(smo::DualObjective(kernel, y, s.alpha), ours.objective,
                1e-5 * std::fabs(ours.objective));
    // libsvm's alphas (|sv_coef|) on the same problem.
    const LibsvmReference ref(set, {.c = c, .gamma = gamma});
    Eigen::VectorXd alpha = Eigen::VectorXd::Zero(60);
    for (int k = 0; k < ref.model->l; ++k) {
      alpha[ref.model->sv_indices[k] - 1] = std::fabs(ref.model->sv_coef[0][k]);
    }
    const DualCheck theirs = CheckDual(x, y, gamma, c, alpha);
    EXPECT_NEAR(ours.objective, theirs.objective, 1e-3 * std::fabs(theirs.objective));
    EXPECT_NEAR(s.rho, ref.model->rho[0], 1e-2);
    // A tight tolerance, without shrinking: optimal up to the kernel's single
    // precision (libsvm's Qfloat), against which CheckDual's double kernel is exact.
    smo::KernelRows tight_kernel(x, gamma, 1.0);
    const smo::Solution tight = smo::Solve(tight_kernel, y, c, 1e-9, false);
    EXPECT_LT(CheckDual(x, y, gamma, c, tight.alpha).violation, 1e-5);
    EXPECT_LE(CheckDual(x, y, gamma, c, tight.alpha).objective, ours.objective + 1e-12);
  }
}

// The C path: C = 10 started from the scaled alphas of C = 1 reaches the
// optimum of a cold start at C = 10, in a cache too small for all rows (LRU).
TEST(ClassifySmo, WarmStartedPathReachesTheColdOptimum) {
  const SvmTrainingSet set = Blobs(2, 150, 3, 1, 11);
  std::vector<int8_t> y;
  for (int32_t label : set.labels) y.push_back(label == 0 ? 1 : -1);
  const double gamma = 0.5;
  smo::KernelRows small(set.features, gamma, 300 * 4 * 20 / (1024.0 * 1024.0));  // 20 rows
  smo::KernelRows full(set.features, gamma, 10.0);
  const smo::Solution c1 = smo::Solve(small, y, 1.0, 1e-6, true);
  const smo::Solution warm = smo::Solve(small, y, 10.0, 1e-6, true, &c1);
  const smo::Solution cold = smo::Solve(full, y, 10.0, 1e-6, true);
  EXPECT_NEAR(smo::DualObjective(full, y, warm.alpha), smo::DualObjective(full, y, cold.alpha),
              1e-5 * std::fabs(smo::DualObjective(full, y, cold.alpha)));
  EXPECT_NEAR(warm.rho, cold.rho, 1e-4);
  EXPECT_LT((warm.alpha - cold.alpha).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_GT(small.rows_computed(), 20) << "the small cache should have evicted rows";
}

// The grid with our solver chooses as libsvm's grid and its out-of-fold
// outputs agree at a tight tolerance.
TEST(ClassifySmo, GridSearchAgreesWithLibsvmGrid) {
  const SvmTrainingSet set = Blobs(3, 40, 3, 6, 17);
  GridOptions options{.c_values = {1.0, 10.0, 100.0}, .gamma_factors = {0.5, 2.0}, .folds = 3};
  options.svm.tolerance = 1e-7;
  const GridSearchResult ours = GridSearch(set, options);
  options.svm.solver = SvmSolver::kLibsvm;
  const GridSearchResult ref = GridSearch(set, options);
  ASSERT_EQ(ours.cells.size(), ref.cells.size());
  for (size_t c = 0; c < ours.cells.size(); ++c) {
    EXPECT_EQ(ours.cells[c].accuracy, ref.cells[c].accuracy) << "cell " << c;
  }
  EXPECT_EQ(ours.best, ref.best);
  EXPECT_EQ(ours.out_of_fold_predictions, ref.out_of_fold_predictions);
  EXPECT_LT((ours.out_of_fold_decisions - ref.out_of_fold_decisions).cwiseAbs().maxCoeff(), 1e-4);
}

// The grid's out-of-fold decision values (one product per class of the
// held-out frames' kernel block, each C's coefficients in its own columns)
// equal a plain fit of the fold's training frames evaluated on its held-out
// frames. The smallest C is solved cold (the C path starts there), and it is
// listed last, so its coefficients are the last model of the grid's layout.
TEST(ClassifySmo, GridOutOfFoldDecisionsEqualTheFoldsOwnFits) {
  const SvmTrainingSet set = Blobs(4, 30, 3, 6, 23);
  GridOptions options{.c_values = {1000.0, 0.3}, .gamma_factors = {1.0, 4.0}, .folds = 3};
  const GridSearchResult grid = GridSearch(set, options);
  ASSERT_EQ(grid.best.c, 0.3) << "the data should make the cold-started C the best";
  for (int32_t f = 0; f < options.folds; ++f) {
    SvmTrainingSet train;
    train.num_classes = set.num_classes;
    std::vector<Eigen::Index> train_rows, test_rows;
    for (size_t i = 0; i < set.labels.size(); ++i) {
      (grid.fold_of_frame[i] == f ? test_rows : train_rows).push_back(static_cast<Eigen::Index>(i));
    }
    train.features = set.features(train_rows, Eigen::all);
    for (Eigen::Index r : train_rows) train.labels.push_back(set.labels[static_cast<size_t>(r)]);
    const Svm svm = TrainSvm(train, grid.best, options.svm);
    const FrameMatrix held_out = set.features(test_rows, Eigen::all);
    const FrameMatrix dec = svm.DecisionValues(View(held_out));
    ASSERT_EQ(dec.cols(), grid.out_of_fold_decisions.cols());
    for (size_t t = 0; t < test_rows.size(); ++t) {
      for (Eigen::Index q = 0; q < dec.cols(); ++q) {
        const double expected = dec(static_cast<Eigen::Index>(t), q);
        EXPECT_NEAR(grid.out_of_fold_decisions(test_rows[t], q), expected,
                    1e-12 * std::max(1.0, std::fabs(expected)))
            << "fold " << f << " frame " << test_rows[t] << " pair " << q;
      }
    }
  }
}

}  // namespace
}  // namespace apprentice::classify
