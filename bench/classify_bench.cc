// SPDX-License-Identifier: Apache-2.0
// The frame classifier of seed 001 section 3.1 (classify::Svm) on synthetic frames:
// 6 classes of Gaussian blobs with overlap in 20 dimensions (the JIGSAWS
// feature count), 10,000 training frames, 60,000 frames to predict.
// One JSON line per measurement:
//   {"task", "threads", "seconds", ...}
// Tasks: train (one libsvm fit, C = 10, gamma = scale), predict (ours: batched
// Eigen kernel blocks), svm_predict (libsvm row by row on the same model),
// grid (3 x 3 grid x 3 grouped folds, 6 groups), platt (TrainSvm with
// probabilities on 3 grouped folds).
//
//   classify_bench [--quick | --cells] [THREADS...]   (default: 1 2; --quick: train and
//   predict only; --cells: one fit per grid cell on 6,667 frames)

#include <omp.h>
#include <svm.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "apprentice/classify/svm.h"

namespace {

using apprentice::ConstFramesView;
using apprentice::FrameMatrix;
using namespace apprentice::classify;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Process CPU seconds (all threads): on a shared, loaded machine the wall
// time of a single-threaded task overstates its cost; CPU time does not.
double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

// Class c centred at 1.5 on dimensions c and c + 6 (unit noise): neighbouring
// blobs overlap, so the SVM keeps thousands of support vectors as on real data.
SvmTrainingSet Blobs(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };
  auto normal = [&] {
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(6.283185307179586 * uniform());
  };
  SvmTrainingSet set;
  set.num_classes = 6;
  set.features.resize(n, 20);
  for (int i = 0; i < n; ++i) {
    const int c = i % 6;
    for (int d = 0; d < 20; ++d) {
      set.features(i, d) = (d == c || d == c + 6 ? 1.5 : 0.0) + normal();
    }
    set.labels.push_back(c);
    set.groups.push_back((i / 6) % 6);
  }
  return set;
}

void SilentPrint(const char*) {}

// libsvm's svm_model rebuilt from our saved model (same support vectors,
// coefficients and rho), to time svm_predict on exactly the same decision function.
struct LibsvmModel {
  std::vector<std::vector<svm_node>> rows;
  std::vector<svm_node*> sv;
  std::vector<std::vector<double>> coef;
  std::vector<double*> coef_rows;
  std::vector<double> rho;
  std::vector<int> label, nsv;
  svm_model model{};

  explicit LibsvmModel(const Svm& svm) {
    const apprentice::classify::SvmModel& m = svm.model();
    for (Eigen::Index r = 0; r < m.support_vectors.rows(); ++r) {
      std::vector<svm_node> row;
      for (Eigen::Index c = 0; c < m.support_vectors.cols(); ++c) {
        row.push_back({static_cast<int>(c) + 1, m.support_vectors(r, c)});
      }
      row.push_back({-1, 0.0});
      rows.push_back(std::move(row));
    }
    for (auto& r : rows) sv.push_back(r.data());
    for (Eigen::Index r = 0; r < m.coefficients.rows(); ++r) {
      coef.emplace_back(m.coefficients.row(r).begin(), m.coefficients.row(r).end());
    }
    for (auto& r : coef) coef_rows.push_back(r.data());
    rho.assign(m.rho.begin(), m.rho.end());
    label.assign(m.trained_classes.begin(), m.trained_classes.end());
    for (int64_t n : m.class_sv_counts) nsv.push_back(static_cast<int>(n));
    model.param.svm_type = C_SVC;
    model.param.kernel_type = RBF;
    model.param.gamma = svm.parameters().gamma;
    model.nr_class = static_cast<int>(label.size());
    model.l = static_cast<int>(sv.size());
    model.SV = sv.data();
    model.sv_coef = coef_rows.data();
    model.rho = rho.data();
    model.label = label.data();
    model.nSV = nsv.data();
    model.free_sv = 0;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> threads;
  bool quick = false;  // --quick: train and predict only
  bool cells = false;  // --cells: one fit per grid cell on 2/3 of the frames (what a fold costs)
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--quick") {
      quick = true;
    } else if (std::string(argv[i]) == "--cells") {
      cells = true;
    } else {
      threads.push_back(std::stoi(argv[i]));
    }
  }
  if (threads.empty()) threads = {1, 2};
  svm_set_print_string_function(&SilentPrint);
  const SvmTrainingSet set = Blobs(10000, 1);
  const FrameMatrix frames = Blobs(60000, 2).features;
  const SvmParameters params{.c = 10.0, .gamma = ScaleGamma(View(set.features))};

  // One JSON line: wall and CPU seconds since the last Start().
  auto t0 = std::chrono::steady_clock::now();
  double c0 = CpuSeconds();
  auto start = [&] {
    t0 = std::chrono::steady_clock::now();
    c0 = CpuSeconds();
  };
  auto print = [&](std::string_view task, int n, std::string extra) {
    fmt::print(R"({{"task": "{}", "threads": {}, "seconds": {:.3f}, "cpu_seconds": {:.3f}{}}})"
               "\n",
               task, n, Seconds(t0), CpuSeconds() - c0, extra);
    std::fflush(stdout);
  };

  if (cells) {
    SvmTrainingSet part;
    part.num_classes = set.num_classes;
    part.features = set.features.topRows(6667);
    part.labels.assign(set.labels.begin(), set.labels.begin() + 6667);
    const double scale = ScaleGamma(View(set.features));
    for (double c : {1.0, 10.0, 100.0}) {
      for (double g : {0.25, 1.0, 4.0}) {
        start();
        const Svm fit = TrainSvm(part, {.c = c, .gamma = g * scale});
        print("cell_fit", 1,
              fmt::format(R"(, "c": {}, "gamma_factor": {}, "frames": 6667, "support_vectors": {})",
                          c, g, fit.num_support_vectors()));
      }
    }
    return 0;
  }
  start();
  const Svm svm = TrainSvm(set, params);
  print("train", 1,
        fmt::format(R"(, "frames": {}, "support_vectors": {})", set.features.rows(),
                    svm.num_support_vectors()));

  const LibsvmModel reference(svm);
  std::vector<int> libsvm_labels(static_cast<size_t>(frames.rows()));
  std::vector<svm_node> row(21);
  start();
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    for (int d = 0; d < 20; ++d) row[d] = {d + 1, frames(t, d)};
    row[20] = {-1, 0.0};
    libsvm_labels[t] = static_cast<int>(svm_predict(&reference.model, row.data()));
  }
  print("svm_predict", 1, fmt::format(R"(, "frames": {})", frames.rows()));

  for (int n : threads) {
    omp_set_num_threads(n);
    start();
    const Eigen::VectorXi ours = svm.Predict(View(frames));
    int64_t differ = 0;
    for (Eigen::Index t = 0; t < frames.rows(); ++t) differ += ours[t] != libsvm_labels[t];
    print("predict", n,
          fmt::format(R"(, "frames": {}, "differ_from_svm_predict": {})", frames.rows(), differ));
  }
  for (int n : quick ? std::vector<int>{} : threads) {
    omp_set_num_threads(n);
    start();
    const GridSearchResult grid = GridSearch(set, {});
    double best = 0;
    for (const auto& c : grid.cells) best = std::max(best, c.accuracy);
    print(
        "grid", n,
        fmt::format(R"(, "fits": {}, "best_c": {}, "best_gamma": {:.6g}, "best_accuracy": {:.4f})",
                    grid.cells.size() * 3, grid.best.c, grid.best.gamma, best));
    start();
    const Svm with_p = TrainSvm(set, grid.best, {.probability = true}, &grid);
    print("train_platt_from_grid", n, "");
    start();
    const Svm own_folds = TrainSvm(set, params, {.probability = true});
    print("train_platt_own_folds", n, "");
    start();
    const FrameMatrix p = own_folds.PredictProbabilities(View(frames));
    print("predict_probabilities", n, fmt::format(R"(, "frames": {})", p.rows()));
  }
  return 0;
}
