// SPDX-License-Identifier: Apache-2.0
// Runs the HMM tasks of the shared peer harness (../shared/bench/) on its
// workload files with its initial model, timed as the harness times them: the
// task alone, in process, loading excluded. One JSON line per measurement:
//   {"peer": "apprentice", "workload", "task", "threads", "seconds", "cpu_seconds", "loglik"}
// (seconds = wall time; cpu_seconds = CPU time of all threads, the least of
// the repeats: the steadier figure on a shared machine).
// Tasks: forward (Sigma log p(x) under the initial model), viterbi (Sigma best-path
// log-probabilities), train (exactly 10 Baum-Welch updates, variances floored
// at 1e-3 as numpy-ref does; loglik = forward log-likelihood of the trained
// model, computed outside the timing).
//
//   hmm_bench WORKLOAD_DIR NAME THREADS [TASK]
// TASK (forward, viterbi or train) runs that task alone, for profiling.

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/io/file.h"
#include "apprentice/io/json.h"
#include "apprentice/models/emissions.h"
#include "apprentice/train/baum_welch.h"

namespace {

using apprentice::ConstFramesView;
using apprentice::FrameMatrix;
using namespace apprentice::models;

std::vector<int64_t> ReadLengths(const std::string& dir) {
  std::ifstream in(dir + "/lengths.txt");
  std::vector<int64_t> out;
  int64_t v;
  while (in >> v) out.push_back(v);
  return out;
}

Eigen::MatrixXd Matrix(const apprentice::io::JsonValue& v) {
  const size_t rows = v.ArraySize();
  const auto cols = static_cast<Eigen::Index>(v.At(0).ArraySize());
  return v.Matrix(static_cast<Eigen::Index>(rows), cols);
}

StateChain Chain(const apprentice::io::JsonValue& init) {
  Eigen::VectorXd start = init.At("startprob").Vector();
  Eigen::MatrixXd a = Matrix(init.At("transmat"));
  // The harness writes probabilities with limited digits; renormalise rows.
  start /= start.sum();
  for (Eigen::Index i = 0; i < a.rows(); ++i) a.row(i) /= a.row(i).sum();
  return StateChain(start, a);
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU seconds of the whole process (every thread): on a shared machine the
// wall time of a single-threaded task includes the time others held its core,
// its CPU time does not.
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void Emit(const std::string& workload, const char* task, int threads, double seconds,
          double cpu_seconds, double loglik) {
  fmt::print(
      "{{\"peer\": \"apprentice\", \"workload\": \"{}\", \"task\": \"{}\", \"threads\": {}, "
      "\"seconds\": {}, \"cpu_seconds\": {}, \"loglik\": {}}}\n",
      workload, task, threads, seconds, cpu_seconds, loglik);
  std::fflush(stdout);
}

// Sigma over sequences of f(sequence), computed in parallel into per-sequence slots
// and summed in order (thread-count independent), on `team` threads.
template <class Hmm, class Seq, class F>
double SumOver(const Hmm& hmm, const std::vector<Seq>& seqs, F f, int team) {
  std::vector<double> parts(seqs.size());
  const auto n = static_cast<int64_t>(seqs.size());
#pragma omp parallel for schedule(dynamic, 4) num_threads(team)
  for (int64_t k = 0; k < n; ++k)
    parts[static_cast<size_t>(k)] = f(hmm, seqs[static_cast<size_t>(k)]);
  double total = 0;
  for (double p : parts) total += p;
  return total;
}

// Work (frames x states x (states + an emission's cost per state, below))
// under which a second thread costs more than it saves, so forward and Viterbi
// run on one thread. From the idle run of docs/benchmarks.md (2026-12-15): W3,
// 1.4e7, ran 2.8 ms at one thread and 5.1 ms at two; W5, 3.5e7, and W1, 4.1e7,
// gained 1.5x and 1.8x.
constexpr double kWorkPerExtraThread = 2e7;

// Operations per state and frame of an emission, roughly (an exp ~ 8).
double EmissionCost(const CategoricalEmission&) { return 1.0; }
double EmissionCost(const GaussianDiagEmission& e) {
  return static_cast<double>(e.num_dimensions());
}
double EmissionCost(const GaussianMixtureDiagEmission& e) {
  return static_cast<double>(e.num_components() * (e.num_dimensions() + 8));
}

// The threads worth using for one pass over `seqs` (at most `threads`).
template <class E>
int UsefulThreads(int threads, const Hmm<E>& hmm, const std::vector<typename E::Sequence>& seqs) {
  double frames = 0;
  for (const auto& x : seqs) frames += static_cast<double>(E::SequenceLength(x));
  const auto states = static_cast<double>(hmm.chain().num_states());
  const double work = frames * states * (states + EmissionCost(hmm.emission()));
  const int useful = 1 + static_cast<int>(work / kWorkPerExtraThread);
  return std::max(1, std::min(threads, useful));
}

std::string g_only_task;  // Empty = every task.

bool Wanted(const char* task) { return g_only_task.empty() || g_only_task == task; }

template <class E>
void RunTasks(const std::string& name, int threads, const Hmm<E>& init,
              const std::vector<typename E::Sequence>& seqs) {
  auto forward = [](const Hmm<E>& h, const typename E::Sequence& x) { return h.LogLikelihood(x); };
  // APPRENTICE_BENCH_REPEAT=K runs each task K times and reports the fastest
  // (for comparing builds on a shared machine; the harness runs once).
  const char* repeat_env = std::getenv("APPRENTICE_BENCH_REPEAT");
  const int repeat = repeat_env ? std::max(1, std::atoi(repeat_env)) : 1;
  // The fastest wall time and, separately, the least CPU time of the repeats.
  double best_cpu = 0;
  auto timed = [&](auto task) {
    double best = std::numeric_limits<double>::infinity(), value = 0;
    best_cpu = std::numeric_limits<double>::infinity();
    for (int r = 0; r < repeat; ++r) {
      const double c0 = ProcessCpuSeconds();
      const auto t0 = std::chrono::steady_clock::now();
      value = task();
      best = std::min(best, Seconds(t0));
      best_cpu = std::min(best_cpu, ProcessCpuSeconds() - c0);
    }
    return std::pair{best, value};
  };
  // Forward and Viterbi: Hmm::SequenceLogLikelihoods / DecodeSequences
  // (several sequences at a time through the recursion, its buffers reused
  // across the call) over one contiguous chunk of the sequences per
  // thread, the chunks in parallel, summed in order; each sequence's result is
  // the same whatever its chunk. Called per pair, and then per chunk of 16,
  // they allocated their T x N buffers again each time (fresh pages: on W2,
  // 2000 x 30, page faults cost more than the recursion). Chunks of whole
  // groups of four, so that only the last has a remainder. Threads only where
  // the work pays for them (UsefulThreads).
  auto chunked = [&](auto score) {
    constexpr size_t kGroup = 4;
    const size_t groups = (seqs.size() + kGroup - 1) / kGroup;
    const int team = UsefulThreads(threads, init, seqs);
    const auto chunks = static_cast<int64_t>(std::min(groups, static_cast<size_t>(team)));
    std::vector<double> parts(seqs.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(team)
    for (int64_t c = 0; c < chunks; ++c) {
      const auto u = static_cast<size_t>(c), m = static_cast<size_t>(chunks);
      const size_t begin = kGroup * (u * groups / m);
      const size_t end = std::min(seqs.size(), kGroup * ((u + 1) * groups / m));
      score(std::span<const typename E::Sequence>(seqs.data() + begin, end - begin),
            parts.data() + begin);
    }
    double total = 0;
    for (double v : parts) total += v;
    return total;
  };
  if (Wanted("forward")) {
    const auto [s, ll] = timed([&] {
      return chunked([&](std::span<const typename E::Sequence> xs, double* out) {
        const std::vector<double> values = init.SequenceLogLikelihoods(xs);
        std::copy(values.begin(), values.end(), out);
      });
    });
    Emit(name, "forward", threads, s, best_cpu, ll);
  }
  if (Wanted("viterbi")) {
    const auto [s, ll] = timed([&] {
      return chunked([&](std::span<const typename E::Sequence> xs, double* out) {
        // Blocks of 16 sequences: all of a chunk's paths alive at once grew
        // the heap past its trim threshold every repeat (page faults, W3).
        // One workspace for the chunk's blocks (its T x N buffers allocated
        // per block were fresh pages each time: W1 Viterbi 6.1 -> 10.5 ms).
        constexpr size_t kBlock = 16;
        typename Hmm<E>::DecodeWorkspace workspace;
        for (size_t begin = 0; begin < xs.size(); begin += kBlock) {
          const size_t end = std::min(xs.size(), begin + kBlock);
          const std::vector<ViterbiPath> paths =
              init.DecodeSequences(xs.subspan(begin, end - begin), workspace);
          for (size_t k = begin; k < end; ++k) out[k] = paths[k - begin].log_probability;
        }
      });
    });
    Emit(name, "viterbi", threads, s, best_cpu, ll);
  }
  if (!Wanted("train")) return;
  apprentice::train::BaumWelchOptions options;
  options.max_iterations = 10;
  options.tolerance = -1.0;  // Exactly 10 updates.
  options.emission.variance_floor = 1e-3;
  std::optional<apprentice::train::BaumWelchResult<E>> result;
  const auto [seconds, unused] = timed([&] {
    result =
        apprentice::train::BaumWelch(init, std::span<const typename E::Sequence>(seqs), options);
    return 0.0;
  });
  const double train_cpu = best_cpu;
  Emit(name, "train", threads, seconds, train_cpu, SumOver(result->model, seqs, forward, threads));
}

// X.f64 read straight into the frames (no second copy of the file), so the
// peak memory measured is the fit's: the data once plus the engine's buffers.
FrameMatrix ReadFrames(const std::string& path, Eigen::Index d) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot read " + path);
  const auto size = static_cast<Eigen::Index>(in.tellg());
  FrameMatrix x(size / 8 / d, d);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(x.data()), static_cast<std::streamsize>(x.size() * 8));
  if (!in) throw std::runtime_error("short read of " + path);
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: hmm_bench WORKLOAD_DIR NAME THREADS [TASK]\n");
    return 2;
  }
  const std::string dir = argv[1], name = argv[2];
  const int threads = std::stoi(argv[3]);
  if (argc == 5) g_only_task = argv[4];
  omp_set_num_threads(threads);
  try {
    auto doc = apprentice::io::ReadJsonFile(dir + "/meta.json");
    auto meta = doc.root();
    auto init = meta.At("init");
    const std::string kind = meta.At("kind").String();
    const std::vector<int64_t> lengths = ReadLengths(dir);
    if (kind == "discrete") {
      const std::string bytes = apprentice::io::ReadBinaryFile(dir + "/X.i32");
      std::vector<int32_t> symbols(bytes.size() / 4);
      std::memcpy(symbols.data(), bytes.data(), symbols.size() * 4);
      std::vector<std::span<const int32_t>> seqs;
      size_t offset = 0;
      for (int64_t len : lengths) {
        seqs.emplace_back(symbols.data() + offset, static_cast<size_t>(len));
        offset += static_cast<size_t>(len);
      }
      Eigen::MatrixXd b = Matrix(init.At("emissionprob"));
      for (Eigen::Index i = 0; i < b.rows(); ++i) b.row(i) /= b.row(i).sum();
      RunTasks(name, threads, Hmm<CategoricalEmission>(Chain(init), CategoricalEmission(b)), seqs);
    } else if (kind == "gauss_diag") {
      const Eigen::Index d = meta.At("D").Int(1);
      const FrameMatrix x = ReadFrames(dir + "/X.f64", d);
      std::vector<ConstFramesView> seqs;
      Eigen::Index offset = 0;
      for (int64_t len : lengths) {
        seqs.emplace_back(x.data() + offset * d, len, d);
        offset += len;
      }
      Hmm<GaussianDiagEmission> hmm(
          Chain(init), GaussianDiagEmission(Matrix(init.At("means")), Matrix(init.At("vars"))));
      RunTasks(name, threads, hmm, seqs);
    } else if (kind == "gmm_diag") {
      const Eigen::Index d = meta.At("D").Int(1);
      const FrameMatrix x = ReadFrames(dir + "/X.f64", d);
      std::vector<ConstFramesView> seqs;
      Eigen::Index offset = 0;
      for (int64_t len : lengths) {
        seqs.emplace_back(x.data() + offset * d, len, d);
        offset += len;
      }
      Eigen::MatrixXd w = Matrix(init.At("weights"));
      for (Eigen::Index i = 0; i < w.rows(); ++i) w.row(i) /= w.row(i).sum();
      std::vector<GaussianMixtureDiagEmission::ComponentMatrix> means, vars;
      for (size_t i = 0; i < init.At("means").ArraySize(); ++i) {
        means.push_back(Matrix(init.At("means").At(i)));
        vars.push_back(Matrix(init.At("vars").At(i)));
      }
      Hmm<GaussianMixtureDiagEmission> hmm(Chain(init),
                                           GaussianMixtureDiagEmission(w, means, vars));
      RunTasks(name, threads, hmm, seqs);
    } else {
      fmt::print(
          "{{\"peer\": \"apprentice\", \"workload\": \"{}\", \"task\": null, \"threads\": {}, "
          "\"seconds\": null, "
          "\"loglik\": null, \"note\": \"emission kind {} not implemented yet\"}}\n",
          name, threads, kind);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmm_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
