// SPDX-License-Identifier: Apache-2.0
#include "apprentice/classify/svm.h"

#include <svm.h>  // libsvm 3.24 (Debian libsvm-dev)

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/core/shuffle.h"
#include "smo.h"

// Why libsvm may be called from several OpenMP threads at once: in libsvm
// 3.24's svm.cpp (cjlin1/libsvm) the only mutable file-scope state is the
// print hook `static void (*svm_print_string)(const char*)`, set once below
// through std::call_once before any fit. svm_train keeps everything else
// (Solver, Kernel, Cache, the grouped copy of the problem) on its own stack
// and heap, and reads prob->x without writing it, so fits of separate (or
// even shared, read-only) problems are re-entrant. libsvm calls rand() only
// in svm_binary_svc_probability / svm_svr_probability (param.probability = 1)
// and in svm_cross_validation; we set probability = 0 and never call
// svm_cross_validation: the Platt fit below is ours, on seeded grouped folds.

namespace apprentice::classify {

struct Svm::State : SvmModel {
  // Derived (not saved): ||s||^2 per support vector, the offsets of each
  // class's support vectors (sv_start[i] .. sv_start[i + 1]) and, per class i,
  // its support vectors' coefficients as an n_i x (K-1) matrix (libsvm's
  // sv_coef block transposed: column r is the pair with the r-th other class),
  // so a block of decision values is one product per class (ClassProducts).
  Eigen::VectorXd sv_squared_norms;
  std::vector<Eigen::Index> sv_start;
  std::vector<Eigen::MatrixXd> class_weights;
};

namespace {

using RowMajorMatrix = FrameMatrix;

void SilentPrint(const char* /*message*/) {}

void SilenceLibsvm() {
  // Process-global in libsvm: set once, before the first fit (see above).
  static std::once_flag once;
  std::call_once(once, [] { svm_set_print_string_function(&SilentPrint); });
}

// libsvm's pair order: (0,1), (0,2), ..., (0,K-1), (1,2), ...
int64_t PairIndex(int64_t i, int64_t j, int64_t k) { return i * k - i * (i + 1) / 2 + (j - i - 1); }

void CheckFinite(ConstFramesView frames, std::string_view what) {
  for (Eigen::Index r = 0; r < frames.rows(); ++r) {
    for (Eigen::Index c = 0; c < frames.cols(); ++c) {
      if (!std::isfinite(frames(r, c))) {
        throw InvalidArgument(fmt::format(
            "{} row {}, column {}: expected a finite number, found {}", what, r, c, frames(r, c)));
      }
    }
  }
}

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

void ValidateSet(const SvmTrainingSet& set) {
  const auto n = static_cast<size_t>(set.features.rows());
  if (n == 0 || set.features.cols() == 0) {
    throw InvalidArgument(
        fmt::format("SVM training set: expected at least one frame and one "
                    "feature, found {} × {}",
                    set.features.rows(), set.features.cols()));
  }
  if (set.labels.size() != n) {
    throw InvalidArgument(fmt::format(
        "SVM training set: expected {} labels (one per frame), found {}", n, set.labels.size()));
  }
  if (!set.groups.empty() && set.groups.size() != n) {
    throw InvalidArgument(
        fmt::format("SVM training set: expected {} groups (one per frame) or none, found {}", n,
                    set.groups.size()));
  }
  if (set.num_classes < 1) {
    throw InvalidArgument(
        fmt::format("SVM training set: expected num_classes ≥ 1, found {}", set.num_classes));
  }
  for (size_t i = 0; i < n; ++i) {
    if (set.labels[i] < 0 || set.labels[i] >= set.num_classes) {
      throw InvalidArgument(
          fmt::format("SVM training set: label of frame {}: expected a class in "
                      "[0, {}), found {}",
                      i, set.num_classes, set.labels[i]));
    }
  }
  CheckFinite(View(set.features), "SVM training features");
}

void ValidateParameters(const SvmParameters& p) {
  if (!(p.c > 0) || !std::isfinite(p.c) || !(p.gamma > 0) || !std::isfinite(p.gamma)) {
    throw InvalidArgument(fmt::format(
        "SVM parameters: expected C > 0 and gamma > 0, found C = {}, gamma = {}", p.c, p.gamma));
  }
}

// Every frame of the set as a libsvm sparse row (all D features, 1-based
// indices, terminated by index -1). Built once; fits only read it.
class LibsvmRows {
 public:
  explicit LibsvmRows(const FrameMatrix& x) : d_(x.cols()) {
    nodes_.resize(static_cast<size_t>(x.rows() * (d_ + 1)));
    for (Eigen::Index r = 0; r < x.rows(); ++r) {
      svm_node* row = Row(r);
      for (Eigen::Index c = 0; c < d_; ++c) row[c] = {static_cast<int>(c + 1), x(r, c)};
      row[d_] = {-1, 0.0};
    }
  }
  svm_node* Row(Eigen::Index r) { return nodes_.data() + r * (d_ + 1); }

 private:
  Eigen::Index d_;
  std::vector<svm_node> nodes_;
};

std::shared_ptr<Svm::State> FinishState(std::shared_ptr<Svm::State> s) {
  const auto l = s->support_vectors.rows();
  const auto k = static_cast<int64_t>(s->trained_classes.size());
  s->sv_squared_norms = s->support_vectors.rowwise().squaredNorm();
  std::vector<Eigen::Index>& start = s->sv_start;
  start.assign(static_cast<size_t>(k) + 1, 0);
  for (int64_t i = 0; i < k; ++i) start[i + 1] = start[i] + s->class_sv_counts[i];
  APPRENTICE_DEMAND(start[k] == l);
  // seed 001 eq. 4 per pair, in libsvm's layout (svm_predict_values): in pair
  // (i, j), SVs of class i weigh sv_coef[j-1], SVs of class j weigh sv_coef[i];
  // so row r of class i's block is its pair with class r (r < i) or r + 1.
  s->class_weights.clear();
  for (int64_t i = 0; k > 1 && i < k; ++i) {
    s->class_weights.emplace_back(
        s->coefficients.middleCols(start[i], start[i + 1] - start[i]).transpose());
  }
  return s;
}

// The rows of one fit stably sorted by class, with the class ranges. libsvm
// orders classes by first occurrence, so sorting makes its order the sorted
// class ids (scikit-learn's order too) while keeping the within-class order
// that its grouped sub-problems use; our solver takes the same layout.
struct ClassLayout {
  std::vector<Eigen::Index> rows;
  std::vector<int32_t> classes;
  std::vector<Eigen::Index> start;  // classes.size() + 1 offsets into rows
};

ClassLayout Layout(const SvmTrainingSet& set, std::vector<Eigen::Index> rows) {
  std::stable_sort(rows.begin(), rows.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return set.labels[a] < set.labels[b]; });
  ClassLayout c;
  for (size_t t = 0; t < rows.size(); ++t) {
    if (c.classes.empty() || c.classes.back() != set.labels[rows[t]]) {
      c.classes.push_back(set.labels[rows[t]]);
      c.start.push_back(static_cast<Eigen::Index>(t));
    }
  }
  c.start.push_back(static_cast<Eigen::Index>(rows.size()));
  c.rows = std::move(rows);
  return c;
}

std::shared_ptr<Svm::State> EmptyState(const SvmTrainingSet& set, const ClassLayout& layout,
                                       const SvmParameters& params) {
  auto s = std::make_shared<Svm::State>();
  s->num_classes = set.num_classes;
  s->dimension = set.features.cols();
  s->parameters = params;
  s->trained_classes = layout.classes;
  return s;
}

// A single present class: a constant classifier (libsvm would give one too,
// but needs >= 2 classes for a decision function).
std::shared_ptr<Svm::State> ConstantState(std::shared_ptr<Svm::State> s) {
  s->support_vectors.resize(0, s->dimension);
  s->class_sv_counts = {0};
  s->coefficients.resize(0, 0);
  s->rho.resize(0);
  return FinishState(std::move(s));
}

// The binary sub-problem of classes a < b (indices into layout.classes), as
// libsvm builds it: the frames of a (y = +1), then those of b (y = -1).
struct PairProblem {
  FrameMatrix x;
  std::vector<int8_t> y;
};

PairProblem MakePair(const SvmTrainingSet& set, const ClassLayout& layout, int64_t a, int64_t b) {
  const Eigen::Index na = layout.start[a + 1] - layout.start[a];
  const Eigen::Index nb = layout.start[b + 1] - layout.start[b];
  PairProblem p;
  p.x.resize(na + nb, set.features.cols());
  p.y.assign(static_cast<size_t>(na), 1);
  p.y.resize(static_cast<size_t>(na + nb), -1);
  for (Eigen::Index t = 0; t < na; ++t)
    p.x.row(t) = set.features.row(layout.rows[layout.start[a] + t]);
  for (Eigen::Index t = 0; t < nb; ++t) {
    p.x.row(na + t) = set.features.row(layout.rows[layout.start[b] + t]);
  }
  return p;
}

// One pair's decision function: alpha_i y_i per frame of the pair, and rho.
struct PairFit {
  Eigen::VectorXd coef;
  double rho = 0.0;
};

PairFit ToPairFit(const smo::Solution& s, const std::vector<int8_t>& y) {
  PairFit f;
  f.coef.resize(s.alpha.size());
  for (Eigen::Index t = 0; t < f.coef.size(); ++t) {
    f.coef[t] = y[static_cast<size_t>(t)] > 0 ? s.alpha[t] : -s.alpha[t];
  }
  f.rho = s.rho;
  return f;
}

// The multiclass model of the pairs' fits (pair order (0,1), (0,2), ...), in
// the layout of libsvm's svm_train: a frame is a support vector when it has a
// nonzero alpha in any pair; support vectors grouped by class; sv_coef row
// j-1 holds class i's coefficients in pair (i, j), row i class j's.
std::shared_ptr<Svm::State> AssembleState(const SvmTrainingSet& set, const ClassLayout& layout,
                                          const SvmParameters& params,
                                          const std::vector<PairFit>& fits) {
  auto s = EmptyState(set, layout, params);
  const auto k = static_cast<int64_t>(layout.classes.size());
  const auto l = static_cast<Eigen::Index>(layout.rows.size());
  const auto& st = layout.start;
  std::vector<int8_t> nonzero(static_cast<size_t>(l), 0);
  int64_t p = 0;
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j, ++p) {
      const Eigen::Index ci = st[i + 1] - st[i], cj = st[j + 1] - st[j];
      for (Eigen::Index t = 0; t < ci; ++t) {
        if (fits[p].coef[t] != 0) nonzero[st[i] + t] = 1;
      }
      for (Eigen::Index t = 0; t < cj; ++t) {
        if (fits[p].coef[ci + t] != 0) nonzero[st[j] + t] = 1;
      }
    }
  }
  std::vector<Eigen::Index> nz_start(static_cast<size_t>(k) + 1, 0);
  s->class_sv_counts.assign(static_cast<size_t>(k), 0);
  for (int64_t i = 0; i < k; ++i) {
    for (Eigen::Index t = st[i]; t < st[i + 1]; ++t) s->class_sv_counts[i] += nonzero[t];
    nz_start[i + 1] = nz_start[i] + s->class_sv_counts[i];
  }
  const Eigen::Index total = nz_start[k];
  s->support_vectors.resize(total, s->dimension);
  for (Eigen::Index t = 0, q = 0; t < l; ++t) {
    if (nonzero[t]) s->support_vectors.row(q++) = set.features.row(layout.rows[t]);
  }
  s->coefficients = Eigen::MatrixXd::Zero(k - 1, total);
  s->rho.resize(NumPairs(k));
  p = 0;
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j, ++p) {
      const Eigen::Index ci = st[i + 1] - st[i], cj = st[j + 1] - st[j];
      Eigen::Index q = nz_start[i];
      for (Eigen::Index t = 0; t < ci; ++t) {
        if (nonzero[st[i] + t]) s->coefficients(j - 1, q++) = fits[p].coef[t];
      }
      q = nz_start[j];
      for (Eigen::Index t = 0; t < cj; ++t) {
        if (nonzero[st[j] + t]) s->coefficients(i, q++) = fits[p].coef[ci + t];
      }
      s->rho[p] = fits[p].rho;
    }
  }
  return FinishState(std::move(s));
}

// Our solver on every pair of `layout` (in parallel over the pairs; each
// writes its own slot, so the result does not depend on the thread count).
std::shared_ptr<Svm::State> FitRowsSmo(const SvmTrainingSet& set, const ClassLayout& layout,
                                       const SvmParameters& params, const SvmOptions& options) {
  const auto k = static_cast<int64_t>(layout.classes.size());
  std::vector<std::pair<int64_t, int64_t>> pairs;
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j) pairs.emplace_back(i, j);
  }
  std::vector<PairFit> fits(pairs.size());
  ParallelFor(static_cast<int64_t>(pairs.size()), 0, [&](int64_t p) {
    PairProblem problem = MakePair(set, layout, pairs[p].first, pairs[p].second);
    smo::KernelRows kernel(std::move(problem.x), params.gamma, options.cache_mb);
    fits[p] = ToPairFit(
        smo::Solve(kernel, problem.y, params.c, options.tolerance, options.shrinking), problem.y);
  });
  return AssembleState(set, layout, params, fits);
}

// Fits the rows `rows` (indices into `set`), without probabilities, with
// options.solver.
std::shared_ptr<Svm::State> FitRows(const SvmTrainingSet& set, LibsvmRows& nodes,
                                    std::vector<Eigen::Index> rows_in, const SvmParameters& params,
                                    const SvmOptions& options) {
  const ClassLayout layout = Layout(set, std::move(rows_in));
  auto s = EmptyState(set, layout, params);
  if (s->trained_classes.size() == 1) return ConstantState(std::move(s));
  if (options.solver == SvmSolver::kSmo) return FitRowsSmo(set, layout, params, options);
  const std::vector<Eigen::Index>& rows = layout.rows;
  SilenceLibsvm();
  std::vector<double> y(rows.size());
  std::vector<svm_node*> x(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    y[i] = set.labels[rows[i]];
    x[i] = nodes.Row(rows[i]);
  }
  svm_problem problem{};
  problem.l = static_cast<int>(rows.size());
  problem.y = y.data();
  problem.x = x.data();
  svm_parameter p{};
  p.svm_type = C_SVC;
  p.kernel_type = RBF;
  p.gamma = params.gamma;
  p.C = params.c;
  p.eps = options.tolerance;
  p.cache_size = options.cache_mb;
  p.shrinking = options.shrinking ? 1 : 0;
  p.probability = 0;  // libsvm's own probability fit draws from rand(): never.
  p.nr_weight = 0;
  if (const char* error = svm_check_parameter(&problem, &p)) {
    throw InvalidArgument(fmt::format("libsvm rejected the parameters: {}", error));
  }
  svm_model* model = svm_train(&problem, &p);
  // Copy into our own state and free libsvm's model right away.
  const int k = model->nr_class;
  const int l = model->l;
  APPRENTICE_DEMAND(k == static_cast<int>(s->trained_classes.size()));
  for (int i = 0; i < k; ++i) APPRENTICE_DEMAND(model->label[i] == s->trained_classes[i]);
  s->support_vectors.resize(l, s->dimension);
  for (int sv = 0; sv < l; ++sv) {
    s->support_vectors.row(sv).setZero();
    for (const svm_node* node = model->SV[sv]; node->index != -1; ++node) {
      s->support_vectors(sv, node->index - 1) = node->value;
    }
  }
  s->class_sv_counts.assign(model->nSV, model->nSV + k);
  s->coefficients.resize(k - 1, l);
  for (int c = 0; c < k - 1; ++c) {
    for (int sv = 0; sv < l; ++sv) s->coefficients(c, sv) = model->sv_coef[c][sv];
  }
  s->rho.resize(NumPairs(k));
  for (int64_t q = 0; q < NumPairs(k); ++q) s->rho[q] = model->rho[q];
  svm_free_and_destroy_model(&model);
  return FinishState(std::move(s));
}

// The products of a kernel block (B x L, its columns grouped by class: class a
// owns columns start[a] .. start[a + 1]) with each class's coefficients:
// products[a] = K_a * weights[a], weights[a] being n_a x (models (k-1)) with
// column m (k-1) + r for model m and class a's pair with its r-th other class
// (r = o for a class o < a, o - 1 for o > a; libsvm's sv_coef order). A pair's
// decision function reads only the frames of its two classes, so these k
// products do the work of one K * W with a W that is zero outside them, with
// k/2 times fewer multiply-adds (k = 8 gestures: 4 times; the dense product was
// a third of a LOUO run's CPU, docs/results.md, issue 22's fourth lever).
std::vector<Eigen::MatrixXd> ClassProducts(const Eigen::MatrixXd& kernel,
                                           const std::vector<Eigen::Index>& start,
                                           const std::vector<Eigen::MatrixXd>& weights) {
  std::vector<Eigen::MatrixXd> products(weights.size());
  for (size_t a = 0; a < weights.size(); ++a) {
    const Eigen::Index n = start[a + 1] - start[a];
    if (n == 0) {
      products[a] = Eigen::MatrixXd::Zero(kernel.rows(), weights[a].cols());
    } else {
      products[a].noalias() = kernel.middleCols(start[a], n) * weights[a];
    }
  }
  return products;
}

// Decision values of model m (pairs in libsvm's order) from ClassProducts:
// pair (a, b) adds class a's part against b and class b's part against a.
void PairDecisions(const std::vector<Eigen::MatrixXd>& products, int64_t m,
                   const Eigen::Ref<const Eigen::RowVectorXd>& rho,
                   Eigen::Ref<RowMajorMatrix> out) {
  const auto k = static_cast<int64_t>(products.size());
  for (int64_t a = 0, p = 0; a < k; ++a) {
    for (int64_t b = a + 1; b < k; ++b, ++p) {
      out.col(p) =
          (products[a].col(m * (k - 1) + b - 1) + products[b].col(m * (k - 1) + a)).array() -
          rho[p];
    }
  }
}

// The RBF kernel between a block of frames and `y` (rows), expanded as
// ||x||^2 + ||y||^2 - 2 x*y (one matrix product per block instead of libsvm's
// row-by-row sparse loop), clamped at 0 (cancellation), then Eigen's vectorised
// exp: the exponentials, not the products, dominate a scalar loop.
Eigen::MatrixXd RbfBlock(const Eigen::Ref<const RowMajorMatrix>& x, const RowMajorMatrix& y,
                         const Eigen::VectorXd& y_norms, double gamma) {
  const Eigen::VectorXd xn = x.rowwise().squaredNorm();
  Eigen::MatrixXd k = x * y.transpose();  // B x rows of y
  k = ((-2.0 * k).colwise() + xn).rowwise() + y_norms.transpose();
  return (k.array().max(0.0) * -gamma).exp().matrix();
}

// Decision values of a block of frames.
void BlockDecisions(const Svm::State& s, const Eigen::Ref<const RowMajorMatrix>& x,
                    Eigen::Ref<RowMajorMatrix> out) {
  const Eigen::MatrixXd k = RbfBlock(x, s.support_vectors, s.sv_squared_norms, s.parameters.gamma);
  PairDecisions(ClassProducts(k, s.sv_start, s.class_weights), 0, s.rho.transpose(), out);
}

constexpr Eigen::Index kBlock = 256;

RowMajorMatrix AllDecisions(const Svm::State& s, ConstFramesView frames) {
  const auto pairs = NumPairs(static_cast<int64_t>(s.trained_classes.size()));
  RowMajorMatrix out(frames.rows(), pairs);
  if (pairs == 0 || frames.rows() == 0) return out;
  const Eigen::Index blocks = (frames.rows() + kBlock - 1) / kBlock;
  // Each block is independent and written to its own rows: the result does
  // not depend on the thread count.
  ParallelFor(blocks, 0, [&](int64_t b) {
    const Eigen::Index r0 = b * kBlock, len = std::min(kBlock, frames.rows() - r0);
    BlockDecisions(s, frames.middleRows(r0, len), out.middleRows(r0, len));
  });
  return out;
}

void CheckFrames(const Svm::State& s, ConstFramesView frames) {
  if (frames.cols() != s.dimension) {
    throw InvalidArgument(fmt::format("SVM input: expected {} features per frame, found {}",
                                      s.dimension, frames.cols()));
  }
  CheckFinite(frames, "SVM input");
}

// One-vs-one majority vote (seed 001 section 3.1) with libsvm's rule: dec > 0 votes
// for the pair's first class, and the first class with the most votes wins
// (ties to the lower class id).
int32_t Vote(const std::vector<int32_t>& trained, const double* dec, std::vector<int>& votes) {
  const auto k = static_cast<int64_t>(trained.size());
  std::fill(votes.begin(), votes.end(), 0);
  int64_t p = 0;
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j, ++p) ++votes[dec[p] > 0 ? i : j];
  }
  int64_t best = 0;
  for (int64_t i = 1; i < k; ++i) {
    if (votes[i] > votes[best]) best = i;
  }
  return trained[best];
}

// Platt's sigmoid fit as Lin, Lin & Weng (2007), "A note on Platt's
// probabilistic outputs for support vector machines", Algorithm 1 -- the
// Newton method with backtracking that libsvm's sigmoid_train implements;
// transcribed with its constants so fits on the same values agree.
// P(first class | f) = 1 / (1 + exp(A f + B)).
std::pair<double, double> SigmoidTrain(const std::vector<double>& dec,
                                       const std::vector<int8_t>& positive) {
  const size_t l = dec.size();
  double prior1 = 0, prior0 = 0;
  for (size_t i = 0; i < l; ++i) (positive[i] ? prior1 : prior0) += 1;
  const int max_iter = 100;
  const double min_step = 1e-10, sigma = 1e-12, eps = 1e-5;
  const double hi_target = (prior1 + 1.0) / (prior1 + 2.0), lo_target = 1 / (prior0 + 2.0);
  std::vector<double> t(l);
  double a = 0.0, b = std::log((prior0 + 1.0) / (prior1 + 1.0));
  double fval = 0.0;
  for (size_t i = 0; i < l; ++i) {
    t[i] = positive[i] ? hi_target : lo_target;
    const double f = dec[i] * a + b;
    fval +=
        f >= 0 ? t[i] * f + std::log(1 + std::exp(-f)) : (t[i] - 1) * f + std::log(1 + std::exp(f));
  }
  for (int iter = 0; iter < max_iter; ++iter) {
    double h11 = sigma, h22 = sigma, h21 = 0.0, g1 = 0.0, g2 = 0.0;
    for (size_t i = 0; i < l; ++i) {
      const double f = dec[i] * a + b;
      double p, q;
      if (f >= 0) {
        p = std::exp(-f) / (1.0 + std::exp(-f));
        q = 1.0 / (1.0 + std::exp(-f));
      } else {
        p = 1.0 / (1.0 + std::exp(f));
        q = std::exp(f) / (1.0 + std::exp(f));
      }
      const double d2 = p * q;
      h11 += dec[i] * dec[i] * d2;
      h22 += d2;
      h21 += dec[i] * d2;
      const double d1 = t[i] - p;
      g1 += dec[i] * d1;
      g2 += d1;
    }
    if (std::fabs(g1) < eps && std::fabs(g2) < eps) break;
    const double det = h11 * h22 - h21 * h21;
    const double da = -(h22 * g1 - h21 * g2) / det;
    const double db = -(-h21 * g1 + h11 * g2) / det;
    const double gd = g1 * da + g2 * db;
    double step = 1;
    while (step >= min_step) {
      const double na = a + step * da, nb = b + step * db;
      double nf = 0.0;
      for (size_t i = 0; i < l; ++i) {
        const double f = dec[i] * na + nb;
        nf += f >= 0 ? t[i] * f + std::log(1 + std::exp(-f))
                     : (t[i] - 1) * f + std::log(1 + std::exp(f));
      }
      if (nf < fval + 0.0001 * step * gd) {
        a = na;
        b = nb;
        fval = nf;
        break;
      }
      step = step / 2.0;
    }
    if (step < min_step) break;  // libsvm: "line search fails"
  }
  return {a, b};
}

double SigmoidPredict(double dec, double a, double b) {
  const double f = dec * a + b;
  // 1 - p is used later: avoid catastrophic cancellation (libsvm's sigmoid_predict).
  return f >= 0 ? std::exp(-f) / (1.0 + std::exp(-f)) : 1.0 / (1 + std::exp(f));
}

// Wu, Lin & Weng (2004), "Probability estimates for multi-class
// classification by pairwise coupling", method 2 (eq. 21 solved by their
// fixed-point iteration): libsvm's multiclass_probability, transcribed.
void MulticlassProbability(int k, const Eigen::MatrixXd& r, double* p) {
  const int max_iter = std::max(100, k);
  const double eps = 0.005 / k;
  Eigen::MatrixXd q(k, k);
  Eigen::VectorXd qp(k);
  for (int t = 0; t < k; ++t) {
    p[t] = 1.0 / k;
    q(t, t) = 0;
    for (int j = 0; j < t; ++j) {
      q(t, t) += r(j, t) * r(j, t);
      q(t, j) = q(j, t);
    }
    for (int j = t + 1; j < k; ++j) {
      q(t, t) += r(j, t) * r(j, t);
      q(t, j) = -r(j, t) * r(t, j);
    }
  }
  for (int iter = 0; iter < max_iter; ++iter) {
    double pqp = 0;
    for (int t = 0; t < k; ++t) {
      qp[t] = 0;
      for (int j = 0; j < k; ++j) qp[t] += q(t, j) * p[j];
      pqp += p[t] * qp[t];
    }
    double max_error = 0;
    for (int t = 0; t < k; ++t) max_error = std::max(max_error, std::fabs(qp[t] - pqp));
    if (max_error < eps) break;
    for (int t = 0; t < k; ++t) {
      const double diff = (-qp[t] + pqp) / q(t, t);
      p[t] += diff;
      pqp = (pqp + diff * (diff * q(t, t) + 2 * qp[t])) / (1 + diff) / (1 + diff);
      for (int j = 0; j < k; ++j) {
        qp[j] = (qp[j] + diff * q(t, j)) / (1 + diff);
        p[j] /= (1 + diff);
      }
    }
  }
}

// Fold of every frame. With groups: whole groups, largest first (ties to the
// smaller group id), each to the fold with the fewest frames so far (ties to
// the lower fold) -- deterministic and balanced by frame count. Without groups:
// a seeded shuffle of the frames dealt round-robin.
std::vector<int32_t> FoldsOf(const SvmTrainingSet& set, int folds, uint64_t seed,
                             std::string_view what) {
  const auto n = static_cast<size_t>(set.features.rows());
  if (folds < 2)
    throw InvalidArgument(fmt::format("{}: expected ≥ 2 folds, found {}", what, folds));
  std::vector<int32_t> fold(n, 0);
  if (set.groups.empty()) {
    if (n < static_cast<size_t>(folds)) {
      throw InvalidArgument(fmt::format("{}: expected at least {} frames for {} folds, found {}",
                                        what, folds, folds, n));
    }
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t{0});
    std::mt19937_64 rng(seed);
    Shuffle(order, rng);
    for (size_t i = 0; i < n; ++i) fold[order[i]] = static_cast<int32_t>(i % folds);
    return fold;
  }
  std::map<int32_t, int64_t> counts;
  for (int32_t g : set.groups) ++counts[g];
  if (counts.size() < static_cast<size_t>(folds)) {
    throw InvalidArgument(
        fmt::format("{}: expected at least {} groups for {} grouped folds, found {}", what, folds,
                    folds, counts.size()));
  }
  std::vector<std::pair<int32_t, int64_t>> groups(counts.begin(), counts.end());
  std::stable_sort(groups.begin(), groups.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<int64_t> load(static_cast<size_t>(folds), 0);
  std::map<int32_t, int32_t> fold_of_group;
  for (const auto& [g, count] : groups) {
    const auto f = static_cast<int32_t>(std::min_element(load.begin(), load.end()) - load.begin());
    fold_of_group[g] = f;
    load[f] += count;
  }
  for (size_t i = 0; i < n; ++i) fold[i] = fold_of_group[set.groups[i]];
  return fold;
}

struct FoldRows {
  std::vector<Eigen::Index> train, test;
};

std::vector<FoldRows> SplitFolds(const std::vector<int32_t>& fold, int folds) {
  std::vector<FoldRows> out(static_cast<size_t>(folds));
  for (size_t i = 0; i < fold.size(); ++i) {
    for (int f = 0; f < folds; ++f) {
      (f == fold[i] ? out[f].test : out[f].train).push_back(static_cast<Eigen::Index>(i));
    }
  }
  return out;
}

// Out-of-fold results of one fit: predictions and decision values of the
// held-out rows, the latter in the pair order of all num_classes classes (NaN
// for a pair with a class absent from this fold's training frames).
// Stores held-out frames test[0..len) from their decision values `dec`
// (len x pairs over `trained`, libsvm's pair order).
void StoreOutOfFold(const std::vector<int32_t>& trained, int64_t num_classes,
                    const Eigen::Index* test, Eigen::Index len, const RowMajorMatrix& dec,
                    std::vector<int32_t>& predictions, RowMajorMatrix& decisions) {
  const auto k = static_cast<int64_t>(trained.size());
  std::vector<int> votes(static_cast<size_t>(k));
  for (Eigen::Index r = 0; r < len; ++r) {
    const Eigen::Index row = test[r];
    predictions[row] = k == 1 ? trained[0] : Vote(trained, dec.row(r).data(), votes);
    decisions.row(row).setConstant(std::numeric_limits<double>::quiet_NaN());
    for (int64_t a = 0; a < k; ++a) {
      for (int64_t b = a + 1; b < k; ++b) {
        decisions(row, PairIndex(trained[a], trained[b], num_classes)) = dec(r, PairIndex(a, b, k));
      }
    }
  }
}

void OutOfFold(const Svm::State& s, const SvmTrainingSet& set,
               const std::vector<Eigen::Index>& test, std::vector<int32_t>& predictions,
               RowMajorMatrix& decisions) {
  RowMajorMatrix x(static_cast<Eigen::Index>(test.size()), set.features.cols());
  for (size_t i = 0; i < test.size(); ++i)
    x.row(static_cast<Eigen::Index>(i)) = set.features.row(test[i]);
  const RowMajorMatrix dec = AllDecisions(s, View(x));
  StoreOutOfFold(s.trained_classes, set.num_classes, test.data(),
                 static_cast<Eigen::Index>(test.size()), dec, predictions, decisions);
}

// The grid with our solver: one job per (inner fold, gamma, class pair) fits
// that binary sub-problem for every C, ascending, with one kernel cache and
// each C warm-started from the previous one's alphas (smo.h); then one job
// per (cell, fold) assembles the multiclass model and its out-of-fold outputs.
// Cells are laid out C-major (cell = c * gammas + g) as GridSearch builds them.
void GridSearchSmo(const SvmTrainingSet& set, const GridOptions& options,
                   const std::vector<FoldRows>& split, const std::vector<GridCell>& cells,
                   std::vector<std::vector<int32_t>>& predictions,
                   std::vector<RowMajorMatrix>& decisions) {
  const auto folds = static_cast<int64_t>(split.size());
  const auto cs = static_cast<int64_t>(options.c_values.size());
  const auto gammas = static_cast<int64_t>(options.gamma_factors.size());
  std::vector<ClassLayout> layouts;
  for (const FoldRows& f : split) layouts.push_back(Layout(set, f.train));
  struct Job {
    int64_t fold, gamma, pair, a, b;
    Eigen::Index size;
  };
  std::vector<Job> jobs;
  std::vector<int64_t> pairs_of_fold;
  for (int64_t f = 0; f < folds; ++f) {
    const auto k = static_cast<int64_t>(layouts[f].classes.size());
    const auto& st = layouts[f].start;
    pairs_of_fold.push_back(NumPairs(k));
    for (int64_t g = 0; g < gammas; ++g) {
      for (int64_t a = 0, p = 0; a < k; ++a) {
        for (int64_t b = a + 1; b < k; ++b, ++p) {
          jobs.push_back({f, g, p, a, b, st[a + 1] - st[a] + st[b + 1] - st[b]});
        }
      }
    }
  }
  // Largest sub-problems first, so that no long one starts last; the order
  // changes no result (each job writes its own slots).
  std::stable_sort(jobs.begin(), jobs.end(),
                   [](const Job& x, const Job& y) { return x.size > y.size; });
  std::vector<int64_t> c_order(static_cast<size_t>(cs));
  std::iota(c_order.begin(), c_order.end(), int64_t{0});
  std::stable_sort(c_order.begin(), c_order.end(),
                   [&](int64_t x, int64_t y) { return options.c_values[x] < options.c_values[y]; });
  // fits[fold][cell][pair]
  std::vector<std::vector<std::vector<PairFit>>> fits(static_cast<size_t>(folds));
  for (int64_t f = 0; f < folds; ++f) {
    fits[f].assign(cells.size(), std::vector<PairFit>(static_cast<size_t>(pairs_of_fold[f])));
  }
  ParallelFor(static_cast<int64_t>(jobs.size()), 0, [&](int64_t n) {
    const Job& job = jobs[static_cast<size_t>(n)];
    PairProblem problem = MakePair(set, layouts[job.fold], job.a, job.b);
    const double gamma = cells[static_cast<size_t>(job.gamma)].parameters.gamma;
    smo::KernelRows kernel(std::move(problem.x), gamma, options.svm.cache_mb);
    smo::Solution previous;
    for (size_t t = 0; t < c_order.size(); ++t) {
      const int64_t cell = c_order[t] * gammas + job.gamma;
      smo::Solution s =
          smo::Solve(kernel, problem.y, cells[cell].parameters.c, options.svm.tolerance,
                     options.svm.shrinking, t == 0 ? nullptr : &previous);
      fits[job.fold][cell][job.pair] = ToPairFit(s, problem.y);
      previous = std::move(s);
    }
  });
  // Out-of-fold outputs: one job per (fold, gamma). The kernel between the
  // held-out frames and the fold's training frames is the same for every C,
  // so it is computed once per block of held-out frames and multiplied by
  // each C's coefficients (zero for the frames that are no support vector).
  ParallelFor(folds * gammas, 0, [&](int64_t n) {
    const int64_t f = n / gammas, g = n % gammas;
    const ClassLayout& layout = layouts[f];
    const std::vector<Eigen::Index>& test = split[f].test;
    const auto t_count = static_cast<Eigen::Index>(test.size());
    const auto k = static_cast<int64_t>(layout.classes.size());
    if (k == 1) {
      const RowMajorMatrix none(t_count, 0);
      for (int64_t c = 0; c < cs; ++c) {
        const int64_t cell = c * gammas + g;
        StoreOutOfFold(layout.classes, set.num_classes, test.data(), t_count, none,
                       predictions[cell], decisions[cell]);
      }
      return;
    }
    const int64_t pairs = NumPairs(k);
    // Class a's coefficients in its pairs, for every C (ClassProducts' layout;
    // zero for the frames that are no support vector of that C).
    std::vector<Eigen::MatrixXd> weights;
    const std::vector<Eigen::Index>& st = layout.start;
    for (int64_t a = 0; a < k; ++a) weights.emplace_back(st[a + 1] - st[a], cs * (k - 1));
    std::vector<Eigen::RowVectorXd> rho(static_cast<size_t>(cs), Eigen::RowVectorXd(pairs));
    for (int64_t c = 0; c < cs; ++c) {
      const auto& pf = fits[f][c * gammas + g];
      for (int64_t a = 0, p = 0; a < k; ++a) {
        for (int64_t b = a + 1; b < k; ++b, ++p) {
          const Eigen::Index ca = st[a + 1] - st[a], cb = st[b + 1] - st[b];
          weights[a].col(c * (k - 1) + b - 1) = pf[p].coef.head(ca);
          weights[b].col(c * (k - 1) + a) = pf[p].coef.segment(ca, cb);
          rho[c][p] = pf[p].rho;
        }
      }
    }
    const RowMajorMatrix train = set.features(layout.rows, Eigen::all);
    const Eigen::VectorXd train_norms = train.rowwise().squaredNorm();
    const double gamma = cells[static_cast<size_t>(g)].parameters.gamma;
    for (Eigen::Index r0 = 0; r0 < t_count; r0 += kBlock) {
      const Eigen::Index len = std::min(kBlock, t_count - r0);
      RowMajorMatrix x(len, set.features.cols());
      for (Eigen::Index r = 0; r < len; ++r) x.row(r) = set.features.row(test[r0 + r]);
      const std::vector<Eigen::MatrixXd> products =
          ClassProducts(RbfBlock(x, train, train_norms, gamma), st, weights);
      RowMajorMatrix dec(len, pairs);
      for (int64_t c = 0; c < cs; ++c) {
        const int64_t cell = c * gammas + g;
        PairDecisions(products, c, rho[c], dec);
        StoreOutOfFold(layout.classes, set.num_classes, test.data() + r0, len, dec,
                       predictions[cell], decisions[cell]);
      }
    }
  });
}

}  // namespace

Svm::Svm(std::shared_ptr<const State> state) : state_(std::move(state)) {}

int32_t Svm::num_classes() const { return state_ ? state_->num_classes : 0; }
Eigen::Index Svm::dimension() const { return state_ ? state_->dimension : 0; }
const SvmParameters& Svm::parameters() const {
  APPRENTICE_DEMAND(state_ != nullptr);
  return state_->parameters;
}
int64_t Svm::num_support_vectors() const { return state_ ? state_->support_vectors.rows() : 0; }
bool Svm::has_probabilities() const { return state_ && state_->probabilities; }
const std::vector<int32_t>& Svm::trained_classes() const {
  APPRENTICE_DEMAND(state_ != nullptr);
  return state_->trained_classes;
}

namespace {

// The majority vote of every row of decision values `dec`.
Eigen::VectorXi VotesOf(const Svm::State& s, const RowMajorMatrix& dec) {
  Eigen::VectorXi out(dec.rows());
  std::vector<int> votes(s.trained_classes.size());
  for (Eigen::Index r = 0; r < dec.rows(); ++r) {
    out[r] = s.trained_classes.size() == 1 ? s.trained_classes[0]
                                           : Vote(s.trained_classes, dec.row(r).data(), votes);
  }
  return out;
}

void CheckProbabilities(const Svm::State& s) {
  if (!s.probabilities) {
    throw InvalidArgument(
        "SVM: expected a model trained with probability = true, found one without Platt sigmoids");
  }
}

// The class probabilities of every row of decision values `dec`.
FrameMatrix ProbabilitiesOf(const Svm::State& s, const RowMajorMatrix& dec) {
  const int k = static_cast<int>(s.trained_classes.size());
  FrameMatrix out = FrameMatrix::Zero(dec.rows(), s.num_classes);
  // libsvm's svm_predict_probability: pairwise sigmoids clipped to
  // [1e-7, 1 - 1e-7], then coupled (two classes: the sigmoid itself).
  const double min_prob = 1e-7;
  // One job per block of kBlock frames (each frame is independent and writes
  // its own row), so the result does not depend on the thread count.
  const Eigen::Index blocks = (dec.rows() + kBlock - 1) / kBlock;
  ParallelFor(blocks, 0, [&](int64_t b) {
    const Eigen::Index r0 = b * kBlock, r1 = std::min(r0 + kBlock, dec.rows());
    for (Eigen::Index t = r0; t < r1; ++t) {
      if (k == 1) {
        out(t, s.trained_classes[0]) = 1.0;
        continue;
      }
      Eigen::MatrixXd r(k, k);
      int64_t p = 0;
      for (int i = 0; i < k; ++i) {
        for (int j = i + 1; j < k; ++j, ++p) {
          r(i, j) =
              std::min(std::max(SigmoidPredict(dec(t, p), s.prob_a[p], s.prob_b[p]), min_prob),
                       1 - min_prob);
          r(j, i) = 1 - r(i, j);
        }
      }
      std::vector<double> probs(static_cast<size_t>(k));
      if (k == 2) {
        probs = {r(0, 1), r(1, 0)};
      } else {
        MulticlassProbability(k, r, probs.data());
      }
      for (int i = 0; i < k; ++i) out(t, s.trained_classes[i]) = probs[i];
    }
  });
  return out;
}

}  // namespace

const Svm::State& Svm::Checked(ConstFramesView frames) const {
  if (!state_) throw InvalidArgument("SVM: expected a trained model, found an empty one");
  CheckFrames(*state_, frames);
  return *state_;
}

Eigen::VectorXi Svm::Predict(ConstFramesView frames) const {
  const State& s = Checked(frames);
  return VotesOf(s, AllDecisions(s, frames));
}

FrameMatrix Svm::DecisionValues(ConstFramesView frames) const {
  const State& s = Checked(frames);
  return AllDecisions(s, frames);
}

FrameMatrix Svm::PredictProbabilities(ConstFramesView frames) const {
  if (state_) CheckProbabilities(*state_);
  const State& s = Checked(frames);
  return ProbabilitiesOf(s, AllDecisions(s, frames));
}

Svm::Classified Svm::Classify(ConstFramesView frames) const {
  if (state_) CheckProbabilities(*state_);
  const State& s = Checked(frames);
  const RowMajorMatrix dec = AllDecisions(s, frames);
  return {.decisions = VotesOf(s, dec), .probabilities = ProbabilitiesOf(s, dec)};
}

GridSearchResult GridSearch(const SvmTrainingSet& set, const GridOptions& options) {
  ValidateSet(set);
  if (options.c_values.empty() || options.gamma_factors.empty()) {
    throw InvalidArgument("grid search: expected at least one C and one gamma factor, found none");
  }
  for (double c : options.c_values) ValidateParameters({.c = c, .gamma = 1.0});
  for (double g : options.gamma_factors) ValidateParameters({.c = 1.0, .gamma = g});
  const int folds = options.folds;
  GridSearchResult result;
  result.fold_of_frame = FoldsOf(set, folds, options.svm.seed, "grid search");
  const std::vector<FoldRows> split = SplitFolds(result.fold_of_frame, folds);
  const double scale = ScaleGamma(View(set.features));
  for (double c : options.c_values) {
    for (double g : options.gamma_factors) {
      result.cells.push_back({.parameters = {.c = c, .gamma = g * scale}, .accuracy = 0.0});
    }
  }
  const auto n = set.features.rows();
  const auto cells = static_cast<int64_t>(result.cells.size());
  const int64_t pairs = NumPairs(set.num_classes);
  LibsvmRows nodes(set.features);
  // Slot per cell: every fold writes its own held-out rows, so the slots are
  // filled without races and read back in a fixed order.
  std::vector<std::vector<int32_t>> predictions(static_cast<size_t>(cells),
                                                std::vector<int32_t>(static_cast<size_t>(n)));
  std::vector<RowMajorMatrix> decisions(static_cast<size_t>(cells), RowMajorMatrix(n, pairs));
  LogTo(options.reporter, LogLevel::kInfo,
        fmt::format("grid search: {} cells × {} grouped folds on {} frames", cells, folds, n));
  if (options.svm.solver == SvmSolver::kSmo) {
    GridSearchSmo(set, options, split, result.cells, predictions, decisions);
  } else {
    ParallelFor(cells * folds, 0, [&](int64_t job) {
      const int64_t cell = job / folds;
      const auto f = static_cast<size_t>(job % folds);
      const auto state =
          FitRows(set, nodes, split[f].train, result.cells[cell].parameters, options.svm);
      OutOfFold(*state, set, split[f].test, predictions[cell], decisions[cell]);
    });
  }
  int64_t best = 0;
  for (int64_t cell = 0; cell < cells; ++cell) {
    int64_t correct = 0;
    for (Eigen::Index i = 0; i < n; ++i) correct += predictions[cell][i] == set.labels[i];
    result.cells[cell].accuracy = static_cast<double>(correct) / static_cast<double>(n);
    if (result.cells[cell].accuracy > result.cells[best].accuracy) best = cell;  // ties: earlier
    LogTo(options.reporter, LogLevel::kDebug,
          fmt::format("grid search: C = {}, gamma = {}: accuracy {:.4f}",
                      result.cells[cell].parameters.c, result.cells[cell].parameters.gamma,
                      result.cells[cell].accuracy));
  }
  result.best = result.cells[best].parameters;
  result.out_of_fold_predictions = std::move(predictions[best]);
  result.out_of_fold_decisions = std::move(decisions[best]);
  return result;
}

Svm TrainSvm(const SvmTrainingSet& set, const SvmParameters& parameters, const SvmOptions& options,
             const GridSearchResult* grid) {
  ValidateSet(set);
  ValidateParameters(parameters);
  const auto n = set.features.rows();
  std::vector<Eigen::Index> all(static_cast<size_t>(n));
  std::iota(all.begin(), all.end(), Eigen::Index{0});
  LibsvmRows nodes(set.features);
  auto state = FitRows(set, nodes, all, parameters, options);
  if (!options.probability) return Svm(std::move(state));
  if (state->trained_classes.size() == 1) {
    state->probabilities = true;  // the constant classifier: probability 1, no sigmoid
    return Svm(std::move(state));
  }

  // Out-of-fold decision values for the Platt fit (seed 001 section 3.2 uses the SVM's
  // outputs as probabilities; fitting the sigmoids on the SVM's own training
  // frames would make them over-confident -- Platt 1999 section 2.2).
  RowMajorMatrix oof;
  if (grid != nullptr) {
    if (!(grid->best == parameters)) {
      throw InvalidArgument(fmt::format(
          "TrainSvm: the grid search's out-of-fold decision values are for C = {}, gamma = {}, "
          "found parameters C = {}, gamma = {}",
          grid->best.c, grid->best.gamma, parameters.c, parameters.gamma));
    }
    if (grid->out_of_fold_decisions.rows() != n ||
        grid->out_of_fold_decisions.cols() != NumPairs(set.num_classes)) {
      throw InvalidArgument(fmt::format(
          "TrainSvm: expected the grid search of this training set ({} frames, {} pairs), found "
          "{} × {} out-of-fold decision values",
          n, NumPairs(set.num_classes), grid->out_of_fold_decisions.rows(),
          grid->out_of_fold_decisions.cols()));
    }
    oof = grid->out_of_fold_decisions;
  } else {
    const int folds = options.probability_folds;
    const auto fold = FoldsOf(set, folds, options.seed, "Platt fit");
    const auto split = SplitFolds(fold, folds);
    oof.resize(n, NumPairs(set.num_classes));
    std::vector<int32_t> unused(static_cast<size_t>(n));
    ParallelFor(folds, 0, [&](int64_t f) {
      const auto s = FitRows(set, nodes, split[f].train, parameters, options);
      OutOfFold(*s, set, split[f].test, unused, oof);  // disjoint rows per fold
    });
  }
  auto& s = *state;
  const auto k = static_cast<int64_t>(s.trained_classes.size());
  s.prob_a.resize(NumPairs(k));
  s.prob_b.resize(NumPairs(k));
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j) {
      const auto gp = PairIndex(s.trained_classes[i], s.trained_classes[j], set.num_classes);
      std::vector<double> dec;
      std::vector<int8_t> positive;
      for (Eigen::Index r = 0; r < n; ++r) {
        const int32_t y = set.labels[r];
        if ((y == s.trained_classes[i] || y == s.trained_classes[j]) && !std::isnan(oof(r, gp))) {
          dec.push_back(oof(r, gp));
          positive.push_back(y == s.trained_classes[i] ? 1 : 0);
        }
      }
      // No out-of-fold value (a class missing from every other fold): the fit
      // on no data is A = 0, B = 0, i.e. 1/2 -- the coupling then relies on the
      // other pairs.
      const auto [a, b] = SigmoidTrain(dec, positive);
      s.prob_a[PairIndex(i, j, k)] = a;
      s.prob_b[PairIndex(i, j, k)] = b;
    }
  }
  s.probabilities = true;
  return Svm(std::move(state));
}

PlattSigmoid FitPlattSigmoid(std::span<const double> decision_values,
                             std::span<const double> labels) {
  if (decision_values.size() != labels.size()) {
    throw InvalidArgument(
        fmt::format("Platt fit: expected one label per decision value ({}), found {}",
                    decision_values.size(), labels.size()));
  }
  std::vector<double> dec(decision_values.begin(), decision_values.end());
  std::vector<int8_t> positive(labels.size());
  for (size_t i = 0; i < dec.size(); ++i) {
    if (!std::isfinite(dec[i]) || !std::isfinite(labels[i])) {
      throw InvalidArgument(fmt::format(
          "Platt fit: value {}: expected finite numbers, found {}, {}", i, dec[i], labels[i]));
    }
    positive[i] = labels[i] > 0 ? 1 : 0;
  }
  const auto [a, b] = SigmoidTrain(dec, positive);
  return {.a = a, .b = b};
}

double PlattProbability(double decision_value, const PlattSigmoid& sigmoid) {
  return SigmoidPredict(decision_value, sigmoid.a, sigmoid.b);
}

Eigen::VectorXd CouplePairwiseProbabilities(const Eigen::MatrixXd& r) {
  if (r.rows() != r.cols() || r.rows() < 2) {
    throw InvalidArgument(
        fmt::format("pairwise coupling: expected a k × k matrix with k ≥ 2, found {} × {}",
                    r.rows(), r.cols()));
  }
  Eigen::VectorXd p(r.rows());
  MulticlassProbability(static_cast<int>(r.rows()), r, p.data());
  return p;
}

std::vector<int32_t> AssignInnerFolds(const SvmTrainingSet& set, int folds, uint64_t seed) {
  return FoldsOf(set, folds, seed, "inner folds");
}

double ScaleGamma(ConstFramesView x) {
  if (x.size() == 0)
    throw InvalidArgument("gamma scale: expected a non-empty matrix, found 0 values");
  const double mean = x.mean();
  const double var = (x.array() - mean).square().mean();
  return var > 0 ? 1.0 / (static_cast<double>(x.cols()) * var) : 1.0;
}

std::vector<Eigen::Index> SubsampleIndices(Eigen::Index frames, int rate, int offset) {
  if (rate < 1 || offset < 0 || frames < 0) {
    throw InvalidArgument(fmt::format(
        "subsampling: expected rate ≥ 1, offset ≥ 0 and frames ≥ 0, found rate {}, offset {}, "
        "frames {}",
        rate, offset, frames));
  }
  std::vector<Eigen::Index> out;
  for (Eigen::Index i = offset; i < frames; i += rate) out.push_back(i);
  return out;
}

int64_t NumPairs(int64_t k) { return k * (k - 1) / 2; }

const SvmModel& Svm::model() const {
  if (!state_) throw InvalidArgument("Svm::model: expected a trained model, found an empty one");
  return *state_;
}

Svm Svm::FromModel(SvmModel model) {
  const SvmModel& m = model;
  const auto k = static_cast<Eigen::Index>(m.trained_classes.size());
  auto fail = [](const std::string& message) { throw InvalidArgument("SVM model: " + message); };
  if (m.num_classes < 1 || m.dimension < 1 || k < 1) {
    fail(fmt::format("expected at least one class, dimension and trained class, found {}, {}, {}",
                     m.num_classes, m.dimension, k));
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    const int32_t c = m.trained_classes[static_cast<size_t>(i)];
    if (c < 0 || c >= m.num_classes ||
        (i > 0 && c <= m.trained_classes[static_cast<size_t>(i - 1)])) {
      fail(fmt::format("trained class {} is not an increasing id in [0, {})", c, m.num_classes));
    }
  }
  int64_t l = 0;
  for (int64_t n : m.class_sv_counts) l += n;
  if (static_cast<Eigen::Index>(m.class_sv_counts.size()) != k || l != m.support_vectors.rows() ||
      m.support_vectors.cols() != m.dimension || m.coefficients.rows() != (k == 1 ? 0 : k - 1) ||
      m.coefficients.cols() != (k == 1 ? 0 : l) || m.rho.size() != NumPairs(k)) {
    fail("support-vector counts, support vectors, coefficients and rho disagree in size");
  }
  if (m.probabilities && (m.prob_a.size() != NumPairs(k) || m.prob_b.size() != NumPairs(k))) {
    fail("expected one Platt sigmoid per class pair");
  }
  auto s = std::make_shared<Svm::State>();
  static_cast<SvmModel&>(*s) = std::move(model);
  return Svm(FinishState(std::move(s)));
}

}  // namespace apprentice::classify
