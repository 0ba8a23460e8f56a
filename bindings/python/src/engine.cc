// SPDX-License-Identifier: Apache-2.0
// apprentice.Hmm: the engine's own HMM (models::AnyHmm) of every emission kind
// a model file holds, trained by train::FitWithRestarts as `apprentice hmm fit`
// does, and saved through io::WriteHmmModel, so that a model fitted here on the
// same sequences with the same options and seed is the CLI's file byte for byte
// (the provenance's command line is the caller's to give: it is "" for a
// library call, docs/python.md).

#include <omp.h>

#include <pybind11/stl.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/hhmm_file.h"
#include "apprentice/io/hmm_file.h"
#include "apprentice/io/hmm_results.h"
#include "apprentice/io/json.h"
#include "apprentice/models/any_hmm.h"
#include "apprentice/models/network.h"
#include "apprentice/recognition/hhmm_recognizer.h"
#include "apprentice/train/initialize.h"
#include "apprentice/train/restarts.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

// The sequences of X as emission E reads them, and the storage they view.
template <class E>
struct Sequences {
  std::vector<std::vector<int32_t>> symbols;
  py::object keep;  // the (possibly converted) array the views point into
  std::vector<typename E::Sequence> views;
  std::span<const typename E::Sequence> span() const { return views; }
};

template <class E>
Sequences<E> ToSequences(const py::array& x, const std::optional<std::vector<int64_t>>& lengths) {
  using Seq = typename E::Sequence;
  Sequences<E> out;
  if constexpr (std::is_same_v<Seq, ConstFramesView>) {
    FramesArray a = AsFrames(x);
    for (const auto& v : SplitFrames(a, lengths).views) out.views.push_back(v);
    out.keep = a;
    // As `hmm fit` (issue 15): values whose squares overflow are bad input.
    if (const auto o = train::FindOverflow(out.views)) {
      throw InvalidArgument(fmt::format(
          "X: sequence {}, frame {}, channel {}: the sum of squares of the channel overflows at {} "
          "(expected values a Gaussian can be fitted to, |x| well below 1e153)",
          o->sequence, o->frame, o->channel, o->value));
    }
  } else {
    IntArray a = IntArray::ensure(x);
    if (!a) throw InvalidArgument("X: expected an array of integer symbols (-1 = missing)");
    const Eigen::Index columns = Columns(a);
    const Eigen::Index rows = static_cast<Eigen::Index>(a.shape(0));
    const int32_t* at = a.data();
    if constexpr (std::is_same_v<Seq, std::span<const int32_t>>) {
      if (columns != 1) {
        throw InvalidArgument(
            fmt::format("X has {} columns, expected one column of symbols", columns));
      }
      for (const Eigen::Index n : CheckLengths(lengths, rows)) {
        out.views.emplace_back(at, static_cast<size_t>(n));
        at += n;
      }
    } else {
      static_assert(std::is_same_v<Seq, models::ConstSymbolsView>);
      for (const Eigen::Index n : CheckLengths(lengths, rows)) {
        out.views.emplace_back(at, n, columns);
        at += n * columns;
      }
    }
    out.keep = a;
  }
  return out;
}

// One engine model with what its file records besides the parameters.
struct PyHmm {
  models::AnyHmm hmm;
  std::vector<std::string> state_names;
  std::optional<uint64_t> seed;  // the fit's seed, for the provenance
  std::string fit_record;        // "apprentice-hmm-fit" JSON of the fit, "" when loaded
};

size_t TrainableKind(const std::string& emission) {
  const auto index = models::EmissionKindIndex(emission);
  if (!index || emission == "scaled-posterior") {
    throw InvalidArgument(fmt::format(
        "emission {}: expected gaussian-diag, gmm-diag, categorical, gaussian-full, gmm-full, "
        "product-categorical or classifier-posterior",
        QuoteFound(emission)));
  }
  return *index;
}

struct FitArguments {
  int64_t states = 0;
  std::string emission, topology;
  int max_jump = 1;
  int64_t components = 2, symbols = 0;
  int iterations = 100;
  double tolerance = 1e-6, variance_floor = 1e-3;
  uint64_t seed = 0;
  int restarts = 1;
  std::optional<Eigen::MatrixXd> mask;
  std::vector<Eigen::Index> initial_states;
};

PyHmm Fit(const py::array& x, const std::optional<std::vector<int64_t>>& lengths,
          const FitArguments& a) {
  if (a.states < 1) throw InvalidArgument(fmt::format("n_states {}: expected >= 1", a.states));
  train::RestartOptions o;
  o.restarts = a.restarts;
  if (a.topology == "ergodic") {
    o.start.topology = train::Topology::kErgodic;
  } else if (a.topology == "left-right") {
    o.start.topology = train::Topology::kLeftToRight;
  } else {
    throw InvalidArgument(
        fmt::format("topology {}: expected ergodic or left-right", QuoteFound(a.topology)));
  }
  o.start.max_jump = a.max_jump;
  if (a.mask) o.start.transition_mask = *a.mask;
  o.start.initial_states = a.initial_states;
  o.start.init = {.seed = a.seed, .variance_floor = a.variance_floor};
  o.start.symbols = a.symbols;
  o.training.max_iterations = a.iterations;
  o.training.tolerance = a.tolerance;
  o.training.emission.variance_floor = a.variance_floor;
  return models::WithEmissionType(
      TrainableKind(a.emission), [&]<class E>(std::type_identity<E>) -> PyHmm {
        if constexpr (std::is_same_v<E, models::ScaledPosteriorEmission>) {
          throw InvalidArgument("scaled-posterior is not trainable from unlabelled frames");
        } else {
          // `hmm fit` passes 0 components for a kind without them (unused).
          o.start.components = requires(const E& e) { e.num_components(); }
          ? a.components : 0;
          const Sequences<E> seqs = ToSequences<E>(x, lengths);
          py::gil_scoped_release release;
          train::RestartResult<E> r = train::FitWithRestarts<E>(seqs.span(), a.states, o);
          const std::string record = io::DumpJson(io::HmmFitToJson(io::HmmFitRecordOf(r)));
          return PyHmm{
              models::AnyHmm(std::move(r.best.model)), {}, train::RecordedSeed<E>(o), record};
        }
      });
}

// Per-sequence results of `f(hmm, sequence)` for the sequences of X.
template <class F>
auto PerSequence(const PyHmm& self, const py::array& x,
                 const std::optional<std::vector<int64_t>>& lengths, F&& f) {
  return std::visit(
      [&]<class E>(const models::Hmm<E>& hmm) {
        const Sequences<E> seqs = ToSequences<E>(x, lengths);
        py::gil_scoped_release release;
        std::vector<decltype(f(hmm, seqs.views[0]))> out;
        for (const auto& s : seqs.views) out.push_back(f(hmm, s));
        return out;
      },
      self.hmm);
}

models::HmmParameters Parameters(const PyHmm& self) {
  return models::ToParameters(self.hmm, self.state_names);
}

PyHmm FromFile(const io::HmmModelFile& file, const std::string& where) {
  return PyHmm{io::EngineHmm(file, where), file.hmm.state_names, file.header.provenance.seed, ""};
}

// A network of HMMs (models/network.h) of one emission kind: its flat engine
// model, decoding into labelled segments and per-submodel posteriors.
struct PyNetwork {
  PyHmm flat;
  std::vector<std::string> names;
  std::function<std::vector<Segment>(const py::array&)> segments;
  std::function<FrameMatrix(const py::array&)> posteriors;
};

PyNetwork MakeNetwork(const std::vector<std::pair<std::string, PyHmm>>& parts,
                      models::NetworkGrammar grammar) {
  if (parts.empty()) throw InvalidArgument("submodels: expected at least one (name, Hmm)");
  return std::visit(
      [&]<class E>(const models::Hmm<E>&) -> PyNetwork {
        std::vector<models::Submodel<E>> submodels;
        for (const auto& [name, part] : parts) {
          const auto* hmm = std::get_if<models::Hmm<E>>(&part.hmm);
          if (hmm == nullptr) {
            throw InvalidArgument(fmt::format(
                "submodel {}: emission {}, expected {} as the first submodel's (one kind per "
                "network)",
                QuoteFound(name), models::EmissionTypeName(part.hmm),
                models::EmissionTypeName(parts.front().second.hmm)));
          }
          submodels.push_back({name, *hmm});
        }
        auto net =
            std::make_shared<const models::Network<E>>(std::move(submodels), std::move(grammar));
        PyNetwork out{
            PyHmm{models::AnyHmm(net->hmm()), {}, std::nullopt, ""}, net->names(), {}, {}};
        out.segments = [net](const py::array& x) {
          const Sequences<E> seqs = ToSequences<E>(x, std::nullopt);
          py::gil_scoped_release release;
          return net->DecodeSegments(seqs.views.front()).segments();
        };
        out.posteriors = [net](const py::array& x) {
          const Sequences<E> seqs = ToSequences<E>(x, std::nullopt);
          py::gil_scoped_release release;
          return FrameMatrix(net->SubmodelPosteriors(seqs.views.front()));
        };
        return out;
      },
      parts.front().second.hmm);
}

void BindHmmClass(py::module_& m) {
  py::class_<PyHmm>(m, "Hmm", R"(The engine's HMM (models::AnyHmm) of any emission kind.

Kinds: "categorical", "gaussian-diag", "gaussian-full", "gmm-diag", "gmm-full",
"product-categorical", "classifier-posterior", "scaled-posterior" (docs/hmm.md).
Sequences are given hmmlearn's way: X with the sequences concatenated along
axis 0 and `lengths` (None = one sequence). Continuous kinds read float64
frames (no copy when X is C-contiguous float64), discrete ones int32 symbols
(-1 = missing).)")
      .def_static(
          "fit",
          [](const py::array& x, std::optional<std::vector<int64_t>> lengths, int64_t n_states,
             std::string emission, std::string topology, int max_jump, int64_t components,
             int64_t symbols, int iterations, double tolerance, double variance_floor,
             uint64_t seed, int restarts, std::optional<Eigen::MatrixXd> mask,
             std::vector<Eigen::Index> initial_states) {
            return Fit(x, lengths,
                       FitArguments{n_states, emission, topology, max_jump, components, symbols,
                                    iterations, tolerance, variance_floor, seed, restarts, mask,
                                    initial_states});
          },
          py::arg("X"), py::arg("lengths") = py::none(), py::kw_only(), py::arg("n_states"),
          py::arg("emission") = "gaussian-diag", py::arg("topology") = "ergodic",
          py::arg("max_jump") = 1, py::arg("components") = 2, py::arg("symbols") = 0,
          py::arg("iterations") = 100, py::arg("tolerance") = 1e-6,
          py::arg("variance_floor") = 1e-3, py::arg("seed") = 0, py::arg("restarts") = 1,
          py::arg("mask") = py::none(), py::arg("initial_states") = std::vector<Eigen::Index>{},
          R"(Baum-Welch from the start `apprentice hmm fit` builds (train::FitWithRestarts):
the same options as its --states, --emission NAME[:components], --topology
ergodic|left-right[:max_jump], --iterations, --tolerance, --variance-floor,
--seed, --restarts, --mask (N x N of 0/1) and --initial-states. The GIL is
released while training.)")
      .def_static(
          "load", [](const std::string& path) { return FromFile(io::ReadHmmModel(path), path); },
          py::arg("path"), "Reads an \"hmm\" model file (errors name the file and JSON Pointer).")
      .def_static(
          "from_json",
          [](const std::string& text) {
            return FromFile(io::ParseHmmModel(text, "<json>"), "<json>");
          },
          py::arg("text"), "The model of a model file's text (to_json's inverse).")
      .def(
          "save",
          [](const PyHmm& self, const std::string& path, const std::string& command_line,
             std::optional<uint64_t> seed, std::optional<int32_t> threads) {
            io::WriteHmmModel(path, self.hmm, self.state_names,
                              CurrentProvenance(command_line, seed ? seed : self.seed,
                                                threads.value_or(omp_get_max_threads())));
          },
          py::arg("path"), py::kw_only(), py::arg("command_line") = "",
          py::arg("seed") = py::none(), py::arg("threads") = py::none(),
          R"(Writes the model file atomically, as the CLI does: provenance with
`command_line` (empty for a library call), the fit's seed where it drew random
numbers, and `threads` (default: OpenMP's maximum, as the CLI records).)")
      .def(
          "to_json",
          [](const PyHmm& self, const std::string& command_line) {
            return io::DumpJson(io::HmmModelToJson(
                Parameters(self),
                CurrentProvenance(command_line, self.seed, omp_get_max_threads())));
          },
          py::kw_only(), py::arg("command_line") = "", "The model file's text.")
      .def(
          "score",
          [](const PyHmm& self, const py::array& x, std::optional<std::vector<int64_t>> lengths) {
            const std::vector<double> ll =
                PerSequence(self, x, lengths,
                            [](const auto& hmm, const auto& s) { return hmm.LogLikelihood(s); });
            double total = 0.0;
            for (const double v : ll) total += v;
            return total;
          },
          py::arg("X"), py::arg("lengths") = py::none(),
          "Sum of the sequences' forward log-likelihoods log p(x).")
      .def(
          "score_sequences",
          [](const PyHmm& self, const py::array& x, std::optional<std::vector<int64_t>> lengths) {
            const std::vector<double> ll =
                PerSequence(self, x, lengths,
                            [](const auto& hmm, const auto& s) { return hmm.LogLikelihood(s); });
            return ToNumpy(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
                ll.data(), static_cast<Eigen::Index>(ll.size()))));
          },
          py::arg("X"), py::arg("lengths") = py::none(),
          "Each sequence's log-likelihood, as `apprentice hmm score` lists them.")
      .def(
          "decode",
          [](const PyHmm& self, const py::array& x, std::optional<std::vector<int64_t>> lengths) {
            const auto paths = PerSequence(
                self, x, lengths, [](const auto& hmm, const auto& s) { return hmm.Decode(s); });
            double total = 0.0;
            std::vector<int32_t> states;
            for (const auto& p : paths) {
              total += p.log_probability;
              states.insert(states.end(), p.states.begin(), p.states.end());
            }
            return py::make_tuple(total, ToNumpy(std::move(states)));
          },
          py::arg("X"), py::arg("lengths") = py::none(),
          "Viterbi: (sum of the best paths' log-probabilities, the states concatenated).")
      .def(
          "posteriors",
          [](const PyHmm& self, const py::array& x, std::optional<std::vector<int64_t>> lengths) {
            const auto post = PerSequence(
                self, x, lengths, [](const auto& hmm, const auto& s) { return hmm.Posterior(s); });
            Eigen::Index rows = 0;
            for (const auto& p : post) rows += p.gamma.rows();
            FrameMatrix gamma(rows, models::ToParameters(self.hmm).num_states());
            Eigen::Index at = 0;
            for (const auto& p : post) {
              gamma.middleRows(at, p.gamma.rows()) = p.gamma;
              at += p.gamma.rows();
            }
            return ToNumpy(std::move(gamma));
          },
          py::arg("X"), py::arg("lengths") = py::none(),
          "Forward-backward state posteriors, T x N over the concatenated frames.")
      .def_property_readonly("n_states",
                             [](const PyHmm& self) {
                               return std::visit([](const auto& h) { return h.num_states(); },
                                                 self.hmm);
                             })
      .def_property_readonly("emission",
                             [](const PyHmm& self) { return models::EmissionTypeName(self.hmm); })
      .def_property_readonly(
          "width",
          [](const PyHmm& self) {
            const models::FrameWidth w = models::FrameWidthOf(self.hmm);
            return py::make_tuple(w.count, w.unit);
          },
          "What a frame holds: (count, unit), unit \"dimensions\", \"symbols\", \"channels\" or "
          "\"classes\".")
      .def_property_readonly(
          "initial",
          [](const PyHmm& self) {
            return std::visit([](const auto& h) { return ToNumpy(h.chain().initial()); }, self.hmm);
          })
      .def_property_readonly("transitions",
                             [](const PyHmm& self) {
                               return std::visit(
                                   [](const auto& h) { return ToNumpy(h.chain().transitions()); },
                                   self.hmm);
                             })
      .def_property_readonly(
          "parameters",
          [](const PyHmm& self) {
            return JsonToPython(io::DumpJson(
                io::HmmModelToJson(Parameters(self), CurrentProvenance("", self.seed, 1))));
          },
          "The model file's members as Python objects (emission included).")
      .def_property_readonly(
          "fit_info",
          [](const PyHmm& self) {
            return self.fit_record.empty() ? py::object(py::none()) : JsonToPython(self.fit_record);
          },
          "The training record (`hmm fit --json`): trace, updates, converged, restarts; None "
          "for a loaded model.")
      .def_readwrite("state_names", &PyHmm::state_names)
      .def("__repr__", [](const PyHmm& self) {
        return fmt::format("<apprentice.Hmm {} states, {}>",
                           std::visit([](const auto& h) { return h.num_states(); }, self.hmm),
                           models::EmissionTypeName(self.hmm));
      });
}

// The HHMM of seed 000 with its labels (recognition::HhmmRecognizer), and
// the seed its file records.
struct PyHhmm {
  recognition::HhmmRecognizer recognizer;
  uint64_t seed = 0;
};

struct HhmmFitArguments {
  std::string level, top_level, emission, shared, primitive_states, stream;
  int iterations = 0;
  bool semi_supervised = false, cut_off = false;
  double variance_floor = 1e-3, emission_weight = 1.0, probability_floor = 1e-6,
         transition_pseudo_count = 1.0;
  uint64_t seed = 0;
};

// As `hhmm fit` (apps/cli/hhmm_commands.cc RunFit) on every demonstration.
PyHhmm FitHhmm(const Dataset& d, const HhmmFitArguments& a) {
  recognition::HhmmRecognizerOptions o;
  o.primitive_level = a.level;
  o.activity_level = a.top_level;
  o.layout = recognition::ParseSharedPrimitives(a.shared);
  recognition::ParsePrimitiveStates(a.primitive_states, o.layout);
  o.emission = recognition::ParseHhmmEmission(a.emission);
  o.iterations = a.iterations;
  o.semi_supervised = a.semi_supervised;
  o.complete_trials = !a.cut_off;
  o.variance_floor = a.variance_floor;
  o.transition_pseudo_count = a.transition_pseudo_count;
  o.emission_weight = a.emission_weight;
  o.probability_floor = a.probability_floor;
  o.seed = a.seed;
  if (a.level == a.top_level) {
    throw InvalidArgument(
        fmt::format("level and top_level are both {}, expected two levels", a.level));
  }
  std::vector<size_t> all(d.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  py::gil_scoped_release release;
  const recognition::HhmmDatasetTrials trials =
      recognition::HhmmTrialsOf(d, all, a.stream, a.level, a.top_level);
  return PyHhmm{
      recognition::HhmmRecognizer::Fit(trials.frames, trials.primitives, trials.activities,
                                       d.vocabulary(a.level), d.vocabulary(a.top_level), o),
      a.seed};
}

}  // namespace

void BindEngine(py::module_& m) {
  BindHmmClass(m);
  py::class_<PyNetwork>(m, "Network", R"(A network of HMMs (models/network.h, seed 001
section 3.2-3.3): submodels of one emission kind, each with exit probabilities, joined
by a grammar over them into one flat HMM whose paths are labelled actions.)")
      .def(py::init([](const std::vector<std::pair<std::string, PyHmm>>& submodels,
                       Eigen::VectorXd initial, Eigen::MatrixXd transitions,
                       std::optional<Eigen::VectorXd> end) {
             return MakeNetwork(submodels,
                                models::NetworkGrammar{std::move(initial), std::move(transitions),
                                                       std::move(end)});
           }),
           py::arg("submodels"), py::arg("initial"), py::arg("transitions"),
           py::arg("end") = py::none(),
           "From (name, Hmm) pairs (each Hmm with exit probabilities) and the grammar: "
           "P(first submodel), P(next | ended) (K x K) and optionally P(end | ended).")
      .def_readonly("hmm", &PyNetwork::flat, "The flat engine model (an Hmm).")
      .def_readonly("names", &PyNetwork::names)
      .def(
          "decode_segments",
          [](const PyNetwork& self, const py::array& x) {
            std::vector<py::tuple> out;
            for (const Segment& s : self.segments(x)) {
              out.push_back(
                  py::make_tuple(self.names[static_cast<size_t>(s.label)], s.start, s.end));
            }
            return out;
          },
          py::arg("X"),
          "Viterbi through the network: (submodel name, first frame, end frame) per segment.")
      .def(
          "submodel_posteriors",
          [](const PyNetwork& self, const py::array& x) { return ToNumpy(self.posteriors(x)); },
          py::arg("X"), "T x K posteriors of each submodel per frame.");
  py::class_<PyHhmm>(m, "Hhmm", R"(Seed 000's two-level hierarchical HMM (models/hhmm.h)
with its primitive (level 1) and activity (level 2) labels, as `apprentice
hhmm fit|score|decode` train and apply it; Gaussian frames.)")
      .def_static(
          "fit",
          [](const py::object& dataset, const std::string& level, const std::string& top_level,
             const std::string& emission, const std::string& shared,
             const std::string& primitive_states, int iterations, bool semi_supervised,
             bool cut_off_trials, double variance_floor, double emission_weight,
             double probability_floor, double transition_pseudo_count, uint64_t seed,
             const std::string& stream) {
            return FitHhmm(DatasetOf(dataset),
                           HhmmFitArguments{level, top_level, emission, shared, primitive_states,
                                            stream, iterations, semi_supervised, cut_off_trials,
                                            variance_floor, emission_weight, probability_floor,
                                            transition_pseudo_count, seed});
          },
          py::arg("dataset"), py::kw_only(), py::arg("level"), py::arg("top_level"),
          py::arg("emission") = "gaussian-diag", py::arg("shared") = "auto",
          py::arg("primitive_states") = "1", py::arg("iterations") = 0,
          py::arg("semi_supervised") = false, py::arg("cut_off_trials") = false,
          py::arg("variance_floor") = 1e-3, py::arg("emission_weight") = 1.0,
          py::arg("probability_floor") = 1e-6, py::arg("transition_pseudo_count") = 1.0,
          py::arg("seed") = 0, py::arg("stream") = "",
          R"(`apprentice hhmm fit` on every demonstration of the dataset: primitives from
labels at `level`, activities at `top_level` (the options of its --shared,
--emission, --primitive-states, --iterations, --semi-supervised,
--cut-off-trials, --variance-floor, --emission-weight, --probability-floor,
--transition-pseudo-count, --seed, --stream).)")
      .def_static(
          "load",
          [](const std::string& path) {
            io::HhmmModelFile file = io::ReadHhmmModel(path);
            const uint64_t seed = file.header.provenance.seed.value_or(0);
            return PyHhmm{recognition::HhmmRecognizer(std::move(file.hhmm)), seed};
          },
          py::arg("path"), "Reads an \"hhmm\" model file.")
      .def(
          "save",
          [](const PyHhmm& self, const std::string& path, const std::string& command_line,
             std::optional<int32_t> threads) {
            io::WriteHhmmModel(path, self.recognizer.parameters(),
                               CurrentProvenance(command_line, self.seed,
                                                 threads.value_or(omp_get_max_threads())));
          },
          py::arg("path"), py::kw_only(), py::arg("command_line") = "",
          py::arg("threads") = py::none(),
          "Writes the model file as `hhmm fit` does (provenance: command_line, the seed, threads).")
      .def(
          "score",
          [](const PyHhmm& self, const py::object& x, Lengths lengths) {
            const FramesArray a = AsFrames(x);
            const FrameSequences seqs = SplitFrames(a, lengths);
            py::gil_scoped_release release;
            double total = 0.0;
            for (const auto& v : seqs.views) total += self.recognizer.LogLikelihood(v);
            return total;
          },
          py::arg("X"), py::arg("lengths") = py::none(), "Sum of the forward log-likelihoods.")
      .def(
          "decode",
          [](const PyHhmm& self, const py::object& x) {
            const FramesArray a = AsFrames(x);
            const FrameSequences seqs = SplitFrames(a, std::nullopt);
            std::optional<recognition::HhmmDecoding> d;
            {
              py::gil_scoped_release release;
              d = self.recognizer.Decode(seqs.views.front());
            }
            py::dict out;
            out["log_likelihood"] = d->log_likelihood;
            out["path_log_probability"] = d->path_log_probability;
            out["primitives"] = ToNumpy(std::vector<int32_t>(d->primitives.labels()));
            out["activities"] = ToNumpy(std::vector<int32_t>(d->activities.labels()));
            out["primitive_posteriors"] = ToNumpy(std::move(d->primitive_posteriors));
            out["activity_posteriors"] = ToNumpy(std::move(d->activity_posteriors));
            return out;
          },
          py::arg("X"),
          "One sequence decoded at both levels: Viterbi label ids (of primitive_labels / "
          "activity_labels), the per-level posteriors and log p(x).")
      .def_property_readonly(
          "primitive_labels",
          [](const PyHhmm& self) { return self.recognizer.primitive_labels().names(); })
      .def_property_readonly(
          "activity_labels",
          [](const PyHhmm& self) { return self.recognizer.activity_labels().names(); })
      .def_property_readonly(
          "fit_info",
          [](const PyHhmm& self) {
            return JsonToPython(io::DumpJson(self.recognizer.fit_report()));
          },
          "The training report (`hhmm fit --json`).");
}

}  // namespace apprentice::python
