// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/hmm_parameters.h"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

namespace apprentice::models {
namespace {

constexpr double kTolerance = 1e-9;

void CheckProbabilities(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* what,
                        bool rows_stochastic, const Eigen::VectorXd* exit) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    double sum = exit ? (*exit)(r) : 0.0;
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      const double p = m(r, c);
      if (!(p >= 0.0 && p <= 1.0)) {
        throw InvalidArgument(
            fmt::format("{}({}, {}) is {}, expected a probability in [0, 1]", what, r, c, p));
      }
      sum += p;
    }
    if (rows_stochastic && std::abs(sum - 1.0) > kTolerance) {
      throw InvalidArgument(fmt::format("{} row {} sums to {:.12g}, expected 1", what, r, sum));
    }
  }
}

}  // namespace

void Validate(const HmmParameters& hmm) {
  const Eigen::Index n = hmm.num_states();
  if (n < 1) throw InvalidArgument("HMM has no states, expected at least one");
  CheckProbabilities(hmm.initial.transpose(), "initial", true, nullptr);
  if (hmm.transitions.rows() != n || hmm.transitions.cols() != n) {
    throw InvalidArgument(fmt::format("transitions are {}×{}, expected {}×{}",
                                      hmm.transitions.rows(), hmm.transitions.cols(), n, n));
  }
  if (hmm.exit) {
    if (hmm.exit->size() != n)
      throw InvalidArgument(fmt::format("exit has {} entries, expected {}", hmm.exit->size(), n));
    CheckProbabilities(hmm.exit->transpose(), "exit", false, nullptr);
  }
  CheckProbabilities(hmm.transitions, "transitions", true, hmm.exit ? &*hmm.exit : nullptr);
  if (const auto* c = std::get_if<CategoricalEmissionParameters>(&hmm.emission)) {
    if (c->probabilities.rows() != n || c->probabilities.cols() < 1) {
      throw InvalidArgument(fmt::format("categorical emission is {}×{}, expected {}×M with M ≥ 1",
                                        c->probabilities.rows(), c->probabilities.cols(), n));
    }
    CheckProbabilities(c->probabilities, "emission probabilities", true, nullptr);
  } else {
    const auto& g = std::get<GaussianDiagEmissionParameters>(hmm.emission);
    if (g.means.rows() != n || g.means.cols() < 1 || g.variances.rows() != n ||
        g.variances.cols() != g.means.cols()) {
      throw InvalidArgument(fmt::format(
          "gaussian-diag emission has means {}×{} and variances {}×{}, expected {}×D each",
          g.means.rows(), g.means.cols(), g.variances.rows(), g.variances.cols(), n));
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index d = 0; d < g.means.cols(); ++d) {
        if (!std::isfinite(g.means(i, d)))
          throw InvalidArgument(fmt::format("mean({}, {}) is not finite", i, d));
        if (!(g.variances(i, d) > 0.0 && std::isfinite(g.variances(i, d)))) {
          throw InvalidArgument(
              fmt::format("variance({}, {}) is {}, expected a positive finite variance", i, d,
                          g.variances(i, d)));
        }
      }
    }
  }
  if (!hmm.state_names.empty()) {
    if (static_cast<Eigen::Index>(hmm.state_names.size()) != n) {
      throw InvalidArgument(fmt::format("{} state names for {} states", hmm.state_names.size(), n));
    }
    std::set<std::string> seen;
    for (const auto& s : hmm.state_names) {
      if (s.empty() || !seen.insert(s).second) {
        throw InvalidArgument(
            fmt::format("state name \"{}\" is empty or repeated, expected unique names", s));
      }
    }
  }
}

io::Json HmmModelToJson(const HmmParameters& hmm, const Provenance& provenance) {
  Validate(hmm);
  io::Json j = io::ModelEnvelope("hmm", kHmmModelVersion, provenance);
  j["states"] = hmm.num_states();
  j["initial"] = io::VectorToJson(hmm.initial, "initial");
  j["transmat"] = io::MatrixToJson(hmm.transitions, "transmat");
  if (hmm.exit) j["exit"] = io::VectorToJson(*hmm.exit, "exit");
  io::Json e;
  if (const auto* c = std::get_if<CategoricalEmissionParameters>(&hmm.emission)) {
    e["type"] = "categorical";
    e["symbols"] = c->probabilities.cols();
    e["probabilities"] = io::MatrixToJson(c->probabilities, "emission probabilities");
  } else {
    const auto& g = std::get<GaussianDiagEmissionParameters>(hmm.emission);
    e["type"] = "gaussian-diag";
    e["dimensions"] = g.means.cols();
    e["means"] = io::MatrixToJson(g.means, "means");
    e["variances"] = io::MatrixToJson(g.variances, "variances");
  }
  j["emission"] = std::move(e);
  if (!hmm.state_names.empty()) j["state_names"] = hmm.state_names;
  return j;
}

HmmModelFile ParseHmmModel(std::string_view text, std::string file) {
  io::JsonDocument doc = io::ParseJson(text, std::move(file));
  io::JsonValue root = doc.root();
  HmmModelFile out;
  out.header = io::ReadModelHeader(root, "hmm", kHmmModelVersion);
  root.CheckKeys({"format", "version", "kind", "provenance", "states", "initial", "transmat",
                  "exit", "emission", "state_names"});
  HmmParameters& h = out.hmm;
  const Eigen::Index n = root.At("states").Int(1, 1 << 20);
  h.initial = root.At("initial").ProbabilityVector(n, kTolerance);
  if (auto exit = root.Find("exit")) {
    h.exit = exit->Vector(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!((*h.exit)(i) >= 0 && (*h.exit)(i) <= 1)) {
        exit->At(static_cast<size_t>(i))
            .Fail(fmt::format("probability {}, expected a value in [0, 1]", (*h.exit)(i)));
      }
    }
    io::JsonValue tm = root.At("transmat");
    h.transitions = tm.Matrix(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      double sum = (*h.exit)(i);
      for (Eigen::Index j = 0; j < n; ++j) {
        const double p = h.transitions(i, j);
        if (p < 0 || p > 1) {
          tm.At(static_cast<size_t>(i))
              .At(static_cast<size_t>(j))
              .Fail(fmt::format("probability {}, expected a value in [0, 1]", p));
        }
        sum += p;
      }
      if (std::abs(sum - 1.0) > kTolerance) {
        tm.At(static_cast<size_t>(i))
            .Fail(fmt::format("row sums to {:.12g} with exit {}, expected 1 (within {:g})",
                              sum - (*h.exit)(i), (*h.exit)(i), kTolerance));
      }
    }
  } else {
    h.transitions = root.At("transmat").StochasticMatrix(n, n, kTolerance);
  }
  io::JsonValue e = root.At("emission");
  const std::string type = e.At("type").String();
  if (type == "categorical") {
    e.CheckKeys({"type", "symbols", "probabilities"});
    const Eigen::Index m = e.At("symbols").Int(1, 1 << 24);
    h.emission =
        CategoricalEmissionParameters{e.At("probabilities").StochasticMatrix(n, m, kTolerance)};
  } else if (type == "gaussian-diag") {
    e.CheckKeys({"type", "dimensions", "means", "variances"});
    const Eigen::Index d = e.At("dimensions").Int(1, 1 << 20);
    GaussianDiagEmissionParameters g;
    g.means = e.At("means").Matrix(n, d);
    g.variances = e.At("variances").PositiveMatrix(n, d);
    h.emission = std::move(g);
  } else {
    e.At("type").Fail(
        fmt::format("emission type \"{}\", expected \"categorical\" or \"gaussian-diag\"", type));
  }
  if (auto names = root.Find("state_names")) {
    names->ArraySize(static_cast<size_t>(n));
    std::set<std::string> seen;
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
      std::string s = names->At(i).Name();
      if (!seen.insert(s).second)
        names->At(i).Fail(fmt::format("state name \"{}\" appears twice, expected unique names", s));
      h.state_names.push_back(std::move(s));
    }
  }
  return out;
}

HmmModelFile ReadHmmModel(const std::string& path) {
  return ParseHmmModel(io::ReadInputFile(path), path);
}

void WriteHmmModel(const std::string& path, const HmmParameters& hmm,
                   const Provenance& provenance) {
  io::WriteJsonFile(path, HmmModelToJson(hmm, provenance));
}

}  // namespace apprentice::models

namespace apprentice::models {

HmmParameters ToParameters(const Hmm<GaussianDiagEmission>& hmm,
                           std::vector<std::string> state_names) {
  HmmParameters p{
      hmm.chain().initial(), hmm.chain().transitions(), hmm.chain().exit(),
      GaussianDiagEmissionParameters{hmm.emission().means(), hmm.emission().variances()},
      std::move(state_names)};
  Validate(p);
  return p;
}

HmmParameters ToParameters(const Hmm<CategoricalEmission>& hmm,
                           std::vector<std::string> state_names) {
  HmmParameters p{hmm.chain().initial(), hmm.chain().transitions(), hmm.chain().exit(),
                  CategoricalEmissionParameters{hmm.emission().probabilities()},
                  std::move(state_names)};
  Validate(p);
  return p;
}

Hmm<GaussianDiagEmission> GaussianDiagHmm(const HmmParameters& p) {
  const auto* g = std::get_if<GaussianDiagEmissionParameters>(&p.emission);
  if (g == nullptr)
    throw InvalidArgument("the model has a categorical emission, expected gaussian-diag");
  return Hmm<GaussianDiagEmission>(StateChain(p.initial, p.transitions, p.exit),
                                   GaussianDiagEmission(g->means, g->variances));
}

Hmm<CategoricalEmission> CategoricalHmm(const HmmParameters& p) {
  const auto* c = std::get_if<CategoricalEmissionParameters>(&p.emission);
  if (c == nullptr)
    throw InvalidArgument("the model has a gaussian-diag emission, expected categorical");
  return Hmm<CategoricalEmission>(StateChain(p.initial, p.transitions, p.exit),
                                  CategoricalEmission(c->probabilities));
}

}  // namespace apprentice::models
