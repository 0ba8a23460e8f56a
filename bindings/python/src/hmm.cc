// SPDX-License-Identifier: Apache-2.0
// apprentice._apprentice.hmm: the engine calls under the hmmlearn-style
// estimators of apprentice/hmm.py. A model crosses the boundary as a dict of
// numpy arrays in hmmlearn's layout ("kind", "startprob", "transmat" and the
// emission's arrays), so the estimators keep hmmlearn's plain attributes and
// every call builds the engine model (a Cholesky per full covariance: small
// next to any E-step). The EM loop itself is the engine's Expectation and
// Maximization (train/baum_welch.h), with hmmlearn's stopping rule.

#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm.h"
#include "apprentice/train/baum_welch.h"
#include "apprentice/train/initialize.h"
#include "bindings.h"

namespace apprentice::python {
namespace {

using models::CategoricalEmission;
using models::GaussianDiagEmission;
using models::GaussianFullEmission;
using models::GaussianMixtureDiagEmission;
using models::GaussianMixtureFullEmission;
using models::Hmm;
using models::StateChain;
using ComponentMatrix = GaussianMixtureDiagEmission::ComponentMatrix;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The array `name` of a model dict, C-contiguous float64 with `ndim` axes.
Array Field(const py::dict& model, const char* name, py::ssize_t ndim) {
  if (!model.contains(name)) throw InvalidArgument(std::string("model: no array ") + name);
  Array a = py::cast<Array>(model[name]);
  if (a.ndim() != ndim) {
    throw InvalidArgument(std::string("model ") + name + ": expected " + std::to_string(ndim) +
                          " axes, found " + std::to_string(a.ndim()));
  }
  return a;
}

Eigen::MatrixXd Matrix2(const Array& a) {
  return Eigen::Map<const RowMatrix>(a.data(), a.shape(0), a.shape(1));
}

// Slice k of a 3-axis array as a matrix.
RowMatrix Slice3(const Array& a, py::ssize_t k) {
  const py::ssize_t rows = a.shape(1), cols = a.shape(2);
  return Eigen::Map<const RowMatrix>(a.data() + k * rows * cols, rows, cols);
}

StateChain ChainOf(const py::dict& model) {
  const Array start = Field(model, "startprob", 1);
  return StateChain(Eigen::Map<const Eigen::VectorXd>(start.data(), start.shape(0)),
                    Matrix2(Field(model, "transmat", 2)));
}

std::vector<Eigen::MatrixXd> Covariances(const Array& a) {
  std::vector<Eigen::MatrixXd> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out.push_back(Slice3(a, i));
  return out;
}

Hmm<CategoricalEmission> CategoricalOf(const py::dict& model) {
  return {ChainOf(model), CategoricalEmission(Matrix2(Field(model, "emissionprob", 2)))};
}
Hmm<GaussianDiagEmission> DiagOf(const py::dict& model) {
  return {ChainOf(model), GaussianDiagEmission(Matrix2(Field(model, "means", 2)),
                                               Matrix2(Field(model, "covars", 2)))};
}
Hmm<GaussianFullEmission> FullOf(const py::dict& model) {
  return {ChainOf(model), GaussianFullEmission(Matrix2(Field(model, "means", 2)),
                                               Covariances(Field(model, "covars", 3)))};
}
Hmm<GaussianMixtureDiagEmission> GmmDiagOf(const py::dict& model) {
  const Array means = Field(model, "means", 3), covars = Field(model, "covars", 3);
  std::vector<ComponentMatrix> m, v;
  for (py::ssize_t i = 0; i < means.shape(0); ++i) m.push_back(Slice3(means, i));
  for (py::ssize_t i = 0; i < covars.shape(0); ++i) v.push_back(Slice3(covars, i));
  return {ChainOf(model), GaussianMixtureDiagEmission(Matrix2(Field(model, "weights", 2)), m, v)};
}
Hmm<GaussianMixtureFullEmission> GmmFullOf(const py::dict& model) {
  const Array means = Field(model, "means", 3), covars = Field(model, "covars", 4);
  std::vector<ComponentMatrix> m;
  std::vector<std::vector<Eigen::MatrixXd>> c(static_cast<size_t>(covars.shape(0)));
  for (py::ssize_t i = 0; i < means.shape(0); ++i) m.push_back(Slice3(means, i));
  const py::ssize_t k = covars.shape(1), d = covars.shape(2);
  for (py::ssize_t i = 0; i < covars.shape(0); ++i) {
    for (py::ssize_t j = 0; j < k; ++j) {
      c[static_cast<size_t>(i)].push_back(
          Eigen::Map<const RowMatrix>(covars.data() + (i * k + j) * d * d, d, d));
    }
  }
  return {ChainOf(model), GaussianMixtureFullEmission(Matrix2(Field(model, "weights", 2)), m, c)};
}

py::array ToArray(const Eigen::MatrixXd& m) { return py::cast(RowMatrix(m)); }

// A (n, rows, cols) array from n matrices of one shape.
template <class M>
py::array Stack(const std::vector<M>& parts) {
  const auto rows = static_cast<py::ssize_t>(parts.front().rows());
  const auto cols = static_cast<py::ssize_t>(parts.front().cols());
  Array out({static_cast<py::ssize_t>(parts.size()), rows, cols});
  for (size_t i = 0; i < parts.size(); ++i) {
    Eigen::Map<RowMatrix>(out.mutable_data() + static_cast<py::ssize_t>(i) * rows * cols, rows,
                          cols) = parts[i];
  }
  return out;
}

py::dict ChainDict(const char* kind, const StateChain& chain) {
  py::dict d;
  d["kind"] = kind;
  d["startprob"] = py::cast(Eigen::VectorXd(chain.initial()));
  d["transmat"] = ToArray(chain.transitions());
  return d;
}
py::dict ToDict(const Hmm<CategoricalEmission>& h) {
  py::dict d = ChainDict("categorical", h.chain());
  d["emissionprob"] = ToArray(h.emission().probabilities());
  return d;
}
py::dict ToDict(const Hmm<GaussianDiagEmission>& h) {
  py::dict d = ChainDict("diag", h.chain());
  d["means"] = ToArray(h.emission().means());
  d["covars"] = ToArray(h.emission().variances());
  return d;
}
py::dict ToDict(const Hmm<GaussianFullEmission>& h) {
  py::dict d = ChainDict("full", h.chain());
  d["means"] = ToArray(h.emission().means());
  d["covars"] = Stack(h.emission().covariances());
  return d;
}
py::dict ToDict(const Hmm<GaussianMixtureDiagEmission>& h) {
  py::dict d = ChainDict("gmm_diag", h.chain());
  d["weights"] = ToArray(h.emission().weights());
  d["means"] = Stack(h.emission().means());
  d["covars"] = Stack(h.emission().variances());
  return d;
}
py::dict ToDict(const Hmm<GaussianMixtureFullEmission>& h) {
  py::dict d = ChainDict("gmm_full", h.chain());
  d["weights"] = ToArray(h.emission().weights());
  d["means"] = Stack(h.emission().means());
  const auto& c = h.emission().covariances();
  const auto n = static_cast<py::ssize_t>(c.size()), k = static_cast<py::ssize_t>(c[0].size());
  const auto dim = static_cast<py::ssize_t>(c[0][0].rows());
  Array out({n, k, dim, dim});
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t j = 0; j < k; ++j) {
      Eigen::Map<RowMatrix>(out.mutable_data() + (i * k + j) * dim * dim, dim, dim) =
          c[static_cast<size_t>(i)][static_cast<size_t>(j)];
    }
  }
  d["covars"] = out;
  return d;
}

// The sequences of X for a model of frames, or of symbols (CategoricalHMM's
// X: integers, (n_samples, 1) or (n_samples,)). Views into X (or one
// converted copy), valid while this object lives.
struct Sequences {
  FramesArray frame_array;
  FrameSequences frames;
  py::array_t<int32_t, py::array::c_style | py::array::forcecast> symbol_array;
  std::vector<std::span<const int32_t>> symbols;
  std::vector<int64_t> offsets;
  int64_t total = 0;

  template <class E>
  const auto& Of() const {
    if constexpr (std::is_same_v<E, CategoricalEmission>) {
      return symbols;
    } else {
      return frames.views;
    }
  }
};

Sequences FramesOf(const py::object& x, const Lengths& lengths) {
  Sequences s;
  s.frame_array = AsFrames(x);
  s.frames = SplitFrames(s.frame_array, lengths);
  s.offsets = s.frames.offsets;
  s.total = s.frame_array.shape(0);
  return s;
}

Sequences SymbolsOf(const py::object& x, const Lengths& lengths) {
  Sequences s;
  s.symbol_array = py::cast<decltype(s.symbol_array)>(x);
  if (s.symbol_array.ndim() == 2 && s.symbol_array.shape(1) != 1) {
    throw InvalidArgument("X: expected symbols of shape (n_samples, 1), found " +
                          std::to_string(s.symbol_array.shape(1)) + " columns");
  }
  if (s.symbol_array.ndim() != 1 && s.symbol_array.ndim() != 2) {
    throw InvalidArgument("X: expected symbols of shape (n_samples, 1), found " +
                          std::to_string(s.symbol_array.ndim()) + " axes");
  }
  s.total = s.symbol_array.shape(0);
  int64_t offset = 0;
  for (int64_t len : CheckLengths(lengths, s.total)) {
    s.offsets.push_back(offset);
    s.symbols.emplace_back(s.symbol_array.data() + offset, static_cast<size_t>(len));
    offset += len;
  }
  return s;
}

// Calls f(hmm, sequences) for the engine model of `model` and the sequences
// of X, with the GIL held (f releases it around its computation).
template <class F>
py::object WithModel(const py::dict& model, const py::object& x, const Lengths& lengths, F&& f) {
  const std::string kind = py::cast<std::string>(model["kind"]);
  if (kind == "categorical") return f(CategoricalOf(model), SymbolsOf(x, lengths));
  if (kind == "diag") return f(DiagOf(model), FramesOf(x, lengths));
  if (kind == "full") return f(FullOf(model), FramesOf(x, lengths));
  if (kind == "gmm_diag") return f(GmmDiagOf(model), FramesOf(x, lengths));
  if (kind == "gmm_full") return f(GmmFullOf(model), FramesOf(x, lengths));
  throw InvalidArgument(
      "model kind: expected categorical, diag, full, gmm_diag or gmm_full, "
      "found " +
      QuoteFound(kind));
}

template <class E>
using SequenceOf = typename E::Sequence;

// Runs f() for sequence k, naming the sequence in an InvalidArgument it throws
// (as train::Expectation names it).
template <class F>
void ForSequence(int64_t k, F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("sequence " + std::to_string(k) + ": " + e.what());
  }
}

// log p(x) of every sequence (in parallel; each value is the sequence's own).
py::object ScoreSequences(const py::dict& model, const py::object& x, const Lengths& lengths) {
  return WithModel(model, x, lengths, [](const auto& hmm, const Sequences& s) -> py::object {
    using E = std::decay_t<decltype(hmm.emission())>;
    const auto& seqs = s.Of<E>();
    std::vector<double> out(seqs.size());
    {
      py::gil_scoped_release release;
      ParallelFor(static_cast<int64_t>(seqs.size()), 0, [&](int64_t k) {
        ForSequence(k, [&] {
          out[static_cast<size_t>(k)] = hmm.LogLikelihood(seqs[static_cast<size_t>(k)]);
        });
      });
    }
    return py::cast(out);
  });
}

// (Sigma log p(x), gamma of every frame: (n_samples, n_components)).
py::object PosteriorProbabilities(const py::dict& model, const py::object& x,
                                  const Lengths& lengths) {
  return WithModel(model, x, lengths, [](const auto& hmm, const Sequences& s) -> py::object {
    using E = std::decay_t<decltype(hmm.emission())>;
    const auto& seqs = s.Of<E>();
    RowMatrix gamma(s.total, hmm.num_states());
    std::vector<double> ll(seqs.size());
    {
      py::gil_scoped_release release;
      ParallelFor(static_cast<int64_t>(seqs.size()), 0, [&](int64_t k) {
        ForSequence(k, [&] {
          const auto kk = static_cast<size_t>(k);
          const models::Posteriors p = hmm.Posterior(seqs[kk]);
          ll[kk] = p.log_likelihood;
          gamma.middleRows(s.offsets[kk], p.gamma.rows()) = p.gamma;
        });
      });
    }
    double total = 0;
    for (double v : ll) total += v;  // In sequence order: thread-count independent.
    return py::make_tuple(total, std::move(gamma));
  });
}

// (Sigma best-path log p(x, path), the states of every frame).
py::object ViterbiDecode(const py::dict& model, const py::object& x, const Lengths& lengths) {
  return WithModel(model, x, lengths, [](const auto& hmm, const Sequences& s) -> py::object {
    using E = std::decay_t<decltype(hmm.emission())>;
    const auto& seqs = s.Of<E>();
    Eigen::Matrix<int64_t, Eigen::Dynamic, 1> states(s.total);
    std::vector<double> lp(seqs.size());
    {
      py::gil_scoped_release release;
      ParallelFor(static_cast<int64_t>(seqs.size()), 0, [&](int64_t k) {
        const auto kk = static_cast<size_t>(k);
        const models::ViterbiPath path = hmm.Decode(seqs[kk]);
        if (static_cast<Eigen::Index>(path.states.size()) != E::SequenceLength(seqs[kk])) {
          throw InvalidArgument("sequence " + std::to_string(k) +
                                ": the sequence has probability 0 under the model (no state "
                                "path can emit it)");
        }
        lp[kk] = path.log_probability;
        for (size_t t = 0; t < path.states.size(); ++t) {
          states(s.offsets[kk] + static_cast<Eigen::Index>(t)) = path.states[t];
        }
      });
    }
    double total = 0;
    for (double v : lp) total += v;
    return py::make_tuple(total, std::move(states));
  });
}

// hmmlearn's fit loop on the engine's E- and M-steps: each iteration is one
// E-step (its log-likelihood appended to the history) and one update; the
// loop stops after n_iter updates or once an update's gain in log-likelihood
// is below tol (absolute, as hmmlearn's ConvergenceMonitor; the update of that
// iteration is kept, as hmmlearn keeps it).
py::object Fit(const py::dict& model, const py::object& x, const Lengths& lengths, int n_iter,
               double tol, bool update_start, bool update_trans, bool update_emission,
               double min_covar) {
  if (n_iter < 0) throw InvalidArgument("n_iter: expected >= 0, found " + std::to_string(n_iter));
  if (!(min_covar > 0) || !std::isfinite(min_covar)) {
    throw InvalidArgument("min_covar: expected a finite value > 0, found " +
                          std::to_string(min_covar));
  }
  train::BaumWelchOptions options;
  options.update_initial = update_start;
  options.update_transitions = update_trans;
  options.update_emission = update_emission;
  options.emission.variance_floor = min_covar;
  return WithModel(model, x, lengths, [&](const auto& hmm, const Sequences& s) -> py::object {
    using E = std::decay_t<decltype(hmm.emission())>;
    const auto& seqs = s.Of<E>();
    std::vector<double> history;
    std::optional<Hmm<E>> current(hmm);
    {
      py::gil_scoped_release release;
      const std::span<const SequenceOf<E>> all(seqs.data(), seqs.size());
      for (int it = 0; it < n_iter; ++it) {
        const train::Statistics<E> stats = train::Expectation(*current, all);
        current.emplace(train::Maximization(*current, stats, options));
        history.push_back(stats.log_likelihood);
        const size_t n = history.size();
        if (n >= 2 && history[n - 1] - history[n - 2] < tol) break;
      }
    }
    return py::make_tuple(ToDict(*current), history);
  });
}

// k-means means of the frames (train::KMeansGaussian: k-means++ from `seed`,
// then Lloyd iterations), for init_params "m".
RowMatrix KMeansMeans(const py::object& x, const Lengths& lengths, int64_t n, uint64_t seed) {
  const Sequences s = FramesOf(x, lengths);
  py::gil_scoped_release release;
  const GaussianDiagEmission e =
      train::KMeansGaussian(std::span<const ConstFramesView>(s.frames.views), n, {.seed = seed});
  return e.means();
}

}  // namespace

void BindHmm(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "hmm", "Engine calls under apprentice.hmm (models as dicts in hmmlearn's layout).");
  m.def("score_sequences", &ScoreSequences, py::arg("model"), py::arg("X"),
        py::arg("lengths") = py::none(),
        "log p(x) of every sequence of X under the model (scaled forward recursion).");
  m.def("posteriors", &PosteriorProbabilities, py::arg("model"), py::arg("X"),
        py::arg("lengths") = py::none(),
        "(sum of log p(x), state posteriors of every sample) by forward-backward.");
  m.def("viterbi", &ViterbiDecode, py::arg("model"), py::arg("X"), py::arg("lengths") = py::none(),
        "(sum of best-path log-probabilities, the best path's state of every sample).");
  m.def("fit", &Fit, py::arg("model"), py::arg("X"), py::arg("lengths"), py::arg("n_iter"),
        py::arg("tol"), py::arg("update_start"), py::arg("update_trans"),
        py::arg("update_emission"), py::arg("min_covar"),
        "Baum-Welch from `model`: (the trained model, the log-likelihood of every E-step).");
  m.def("kmeans_means", &KMeansMeans, py::arg("X"), py::arg("lengths"), py::arg("n"),
        py::arg("seed"), "n k-means centres of the samples of X (k-means++ seeding from seed).");
}

}  // namespace apprentice::python
