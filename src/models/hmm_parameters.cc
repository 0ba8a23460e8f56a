// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/hmm_parameters.h"

#include <cmath>
#include <iterator>
#include <set>
#include <variant>

#include <fmt/format.h>
#include <Eigen/Cholesky>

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

template <class Matrix>
std::vector<GaussianMixtureDiagEmission::ComponentMatrix> ToRowMajor(const std::vector<Matrix>& m) {
  return {m.begin(), m.end()};
}

template <class Matrix>
std::vector<Eigen::MatrixXd> ToColMajor(const std::vector<Matrix>& m) {
  return {m.begin(), m.end()};
}

void CheckEmissionStates(const char* type, Eigen::Index found, Eigen::Index n) {
  if (found != n) {
    throw InvalidArgument(fmt::format("{} emission has {} states, expected {}", type, found, n));
  }
}

// A covariance as the parser reads it: D × D finite numbers, symmetric within
// GaussianFullEmission::kSymmetryTolerance and positive definite, each
// failure located at its JSON pointer.
Eigen::MatrixXd ReadCovariance(const io::JsonValue& v, Eigen::Index d) {
  Eigen::MatrixXd c = v.Matrix(d, d);
  for (Eigen::Index a = 0; a < d; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      const double scale = std::sqrt(std::abs(c(a, a) * c(b, b)));
      if (!(std::abs(c(a, b) - c(b, a)) <= GaussianFullEmission::kSymmetryTolerance * scale)) {
        v.At(static_cast<size_t>(a))
            .At(static_cast<size_t>(b))
            .Fail(fmt::format("covariance entry {} differs from its transpose entry ({}, {}) = {}, "
                              "expected a symmetric matrix",
                              c(a, b), b, a, c(b, a)));
      }
    }
  }
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success || !(llt.matrixLLT().diagonal().minCoeff() > 0.0)) {
    v.Fail(
        "covariance is not positive definite (its Cholesky factorisation fails), expected a "
        "symmetric positive-definite matrix");
  }
  return c;
}

}  // namespace

std::string EmissionTypeName(const EmissionParameters& emission) {
  static constexpr const char* kNames[] = {
      "categorical", "gaussian-diag",       "gaussian-full",       "gmm-diag",
      "gmm-full",    "product-categorical", "classifier-posterior"};
  static_assert(std::size(kNames) == std::variant_size_v<EmissionParameters>);
  return kNames[emission.index()];
}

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
  } else if (const auto* f = std::get_if<GaussianFullEmissionParameters>(&hmm.emission)) {
    CheckEmissionStates("gaussian-full", f->means.rows(), n);
    GaussianFullEmission(f->means, f->covariances);  // Validates shapes, values and definiteness.
  } else if (const auto* md = std::get_if<GaussianMixtureDiagEmissionParameters>(&hmm.emission)) {
    CheckEmissionStates("gmm-diag", md->weights.rows(), n);
    GaussianMixtureDiagEmission(md->weights, ToRowMajor(md->means), ToRowMajor(md->variances));
  } else if (const auto* mf = std::get_if<GaussianMixtureFullEmissionParameters>(&hmm.emission)) {
    CheckEmissionStates("gmm-full", mf->weights.rows(), n);
    GaussianMixtureFullEmission(mf->weights, ToRowMajor(mf->means), mf->covariances);
  } else if (const auto* pc = std::get_if<ProductCategoricalEmissionParameters>(&hmm.emission)) {
    for (size_t ch = 0; ch < pc->probabilities.size(); ++ch) {
      CheckEmissionStates(fmt::format("product-categorical channel {}", ch).c_str(),
                          pc->probabilities[ch].rows(), n);
    }
    ProductCategoricalEmission{pc->probabilities};
  } else if (const auto* cp = std::get_if<ClassifierPosteriorEmissionParameters>(&hmm.emission)) {
    CheckEmissionStates("classifier-posterior", cp->confusion.rows(), n);
    ClassifierPosteriorEmission(cp->confusion, cp->trainable);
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
  } else if (const auto* f = std::get_if<GaussianFullEmissionParameters>(&hmm.emission)) {
    e["type"] = "gaussian-full";
    e["dimensions"] = f->means.cols();
    e["means"] = io::MatrixToJson(f->means, "means");
    io::Json covariances = io::Json::array();
    for (const auto& m : f->covariances) covariances.push_back(io::MatrixToJson(m, "covariances"));
    e["covariances"] = std::move(covariances);
  } else if (const auto* md = std::get_if<GaussianMixtureDiagEmissionParameters>(&hmm.emission)) {
    e["type"] = "gmm-diag";
    e["components"] = md->weights.cols();
    e["dimensions"] = md->means.front().cols();
    e["weights"] = io::MatrixToJson(md->weights, "weights");
    io::Json means = io::Json::array(), variances = io::Json::array();
    for (const auto& m : md->means) means.push_back(io::MatrixToJson(m, "means"));
    for (const auto& v : md->variances) variances.push_back(io::MatrixToJson(v, "variances"));
    e["means"] = std::move(means);
    e["variances"] = std::move(variances);
  } else if (const auto* mf = std::get_if<GaussianMixtureFullEmissionParameters>(&hmm.emission)) {
    e["type"] = "gmm-full";
    e["components"] = mf->weights.cols();
    e["dimensions"] = mf->means.front().cols();
    e["weights"] = io::MatrixToJson(mf->weights, "weights");
    io::Json means = io::Json::array(), covariances = io::Json::array();
    for (const auto& m : mf->means) means.push_back(io::MatrixToJson(m, "means"));
    for (const auto& state : mf->covariances) {
      io::Json list = io::Json::array();
      for (const auto& m : state) list.push_back(io::MatrixToJson(m, "covariances"));
      covariances.push_back(std::move(list));
    }
    e["means"] = std::move(means);
    e["covariances"] = std::move(covariances);
  } else if (const auto* pc = std::get_if<ProductCategoricalEmissionParameters>(&hmm.emission)) {
    e["type"] = "product-categorical";
    e["channels"] = pc->probabilities.size();
    io::Json symbols = io::Json::array(), probabilities = io::Json::array();
    for (const auto& p : pc->probabilities) {
      symbols.push_back(p.cols());
      probabilities.push_back(io::MatrixToJson(p, "emission probabilities"));
    }
    e["symbols"] = std::move(symbols);
    e["probabilities"] = std::move(probabilities);
  } else if (const auto* cp = std::get_if<ClassifierPosteriorEmissionParameters>(&hmm.emission)) {
    e["type"] = "classifier-posterior";
    e["classes"] = cp->confusion.cols();
    e["trainable"] = cp->trainable;
    e["confusion"] = io::MatrixToJson(cp->confusion, "confusion");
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
  } else if (type == "gaussian-full") {
    e.CheckKeys({"type", "dimensions", "means", "covariances"});
    const Eigen::Index d = e.At("dimensions").Int(1, 1 << 12);
    GaussianFullEmissionParameters g;
    g.means = e.At("means").Matrix(n, d);
    io::JsonValue cov = e.At("covariances");
    cov.ArraySize(static_cast<size_t>(n));
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
      g.covariances.push_back(ReadCovariance(cov.At(i), d));
    }
    h.emission = std::move(g);
  } else if (type == "gmm-diag" || type == "gmm-full") {
    const bool full = type == "gmm-full";
    if (full) {
      e.CheckKeys({"type", "components", "dimensions", "weights", "means", "covariances"});
    } else {
      e.CheckKeys({"type", "components", "dimensions", "weights", "means", "variances"});
    }
    const Eigen::Index k = e.At("components").Int(1, 1 << 16);
    const Eigen::Index d = e.At("dimensions").Int(1, full ? 1 << 12 : 1 << 20);
    Eigen::MatrixXd weights = e.At("weights").StochasticMatrix(n, k, kTolerance);
    std::vector<Eigen::MatrixXd> means;
    io::JsonValue mv = e.At("means");
    mv.ArraySize(static_cast<size_t>(n));
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) means.push_back(mv.At(i).Matrix(k, d));
    if (full) {
      GaussianMixtureFullEmissionParameters g{std::move(weights), std::move(means), {}};
      io::JsonValue cov = e.At("covariances");
      cov.ArraySize(static_cast<size_t>(n));
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        io::JsonValue state = cov.At(i);
        state.ArraySize(static_cast<size_t>(k));
        std::vector<Eigen::MatrixXd> list;
        for (size_t j = 0; j < static_cast<size_t>(k); ++j) {
          list.push_back(ReadCovariance(state.At(j), d));
        }
        g.covariances.push_back(std::move(list));
      }
      h.emission = std::move(g);
    } else {
      GaussianMixtureDiagEmissionParameters g{std::move(weights), std::move(means), {}};
      io::JsonValue var = e.At("variances");
      var.ArraySize(static_cast<size_t>(n));
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        g.variances.push_back(var.At(i).PositiveMatrix(k, d));
      }
      h.emission = std::move(g);
    }
  } else if (type == "product-categorical") {
    e.CheckKeys({"type", "channels", "symbols", "probabilities"});
    const Eigen::Index channels = e.At("channels").Int(1, 1 << 16);
    io::JsonValue symbols = e.At("symbols");
    symbols.ArraySize(static_cast<size_t>(channels));
    io::JsonValue probabilities = e.At("probabilities");
    probabilities.ArraySize(static_cast<size_t>(channels));
    ProductCategoricalEmissionParameters p;
    for (size_t c = 0; c < static_cast<size_t>(channels); ++c) {
      const Eigen::Index m = symbols.At(c).Int(1, 1 << 24);
      p.probabilities.push_back(probabilities.At(c).StochasticMatrix(n, m, kTolerance));
    }
    h.emission = std::move(p);
  } else if (type == "classifier-posterior") {
    e.CheckKeys({"type", "classes", "trainable", "confusion"});
    const Eigen::Index c = e.At("classes").Int(1, 1 << 24);
    ClassifierPosteriorEmissionParameters p;
    p.trainable = e.At("trainable").Bool();
    p.confusion = e.At("confusion").StochasticMatrix(n, c, kTolerance);
    h.emission = std::move(p);
  } else {
    e.At("type").Fail(fmt::format(
        "emission type \"{}\", expected \"categorical\", \"gaussian-diag\", \"gaussian-full\", "
        "\"gmm-diag\", \"gmm-full\", \"product-categorical\" or \"classifier-posterior\"",
        type));
  }
  // Everything the reader accepts must also pass Validate (what parses can
  // be written back); the checks above are located, this is the backstop.
  try {
    Validate(h);
  } catch (const InvalidArgument& error) {
    e.Fail(error.what());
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

namespace {

template <class Parameters>
const Parameters& Expect(const HmmParameters& p, const char* expected) {
  const auto* e = std::get_if<Parameters>(&p.emission);
  if (e == nullptr) {
    throw InvalidArgument(fmt::format("the model has a {} emission, expected {}",
                                      EmissionTypeName(p.emission), expected));
  }
  return *e;
}

StateChain ChainOf(const HmmParameters& p) { return StateChain(p.initial, p.transitions, p.exit); }

template <class E>
HmmParameters WithChain(const Hmm<E>& hmm, EmissionParameters emission,
                        std::vector<std::string> state_names) {
  HmmParameters p{hmm.chain().initial(), hmm.chain().transitions(), hmm.chain().exit(),
                  std::move(emission), std::move(state_names)};
  Validate(p);
  return p;
}

}  // namespace

HmmParameters ToParameters(const Hmm<GaussianFullEmission>& hmm,
                           std::vector<std::string> state_names) {
  return WithChain(
      hmm, GaussianFullEmissionParameters{hmm.emission().means(), hmm.emission().covariances()},
      std::move(state_names));
}

HmmParameters ToParameters(const Hmm<GaussianMixtureDiagEmission>& hmm,
                           std::vector<std::string> state_names) {
  const auto& e = hmm.emission();
  return WithChain(hmm,
                   GaussianMixtureDiagEmissionParameters{e.weights(), ToColMajor(e.means()),
                                                         ToColMajor(e.variances())},
                   std::move(state_names));
}

HmmParameters ToParameters(const Hmm<GaussianMixtureFullEmission>& hmm,
                           std::vector<std::string> state_names) {
  const auto& e = hmm.emission();
  return WithChain(
      hmm,
      GaussianMixtureFullEmissionParameters{e.weights(), ToColMajor(e.means()), e.covariances()},
      std::move(state_names));
}

HmmParameters ToParameters(const Hmm<ProductCategoricalEmission>& hmm,
                           std::vector<std::string> state_names) {
  return WithChain(hmm, ProductCategoricalEmissionParameters{hmm.emission().probabilities()},
                   std::move(state_names));
}

HmmParameters ToParameters(const Hmm<ClassifierPosteriorEmission>& hmm,
                           std::vector<std::string> state_names) {
  return WithChain(
      hmm,
      ClassifierPosteriorEmissionParameters{hmm.emission().confusion(), hmm.emission().trainable()},
      std::move(state_names));
}

Hmm<GaussianDiagEmission> GaussianDiagHmm(const HmmParameters& p) {
  const auto& g = Expect<GaussianDiagEmissionParameters>(p, "gaussian-diag");
  return Hmm<GaussianDiagEmission>(ChainOf(p), GaussianDiagEmission(g.means, g.variances));
}

Hmm<CategoricalEmission> CategoricalHmm(const HmmParameters& p) {
  const auto& c = Expect<CategoricalEmissionParameters>(p, "categorical");
  return Hmm<CategoricalEmission>(ChainOf(p), CategoricalEmission(c.probabilities));
}

Hmm<GaussianFullEmission> GaussianFullHmm(const HmmParameters& p) {
  const auto& g = Expect<GaussianFullEmissionParameters>(p, "gaussian-full");
  return Hmm<GaussianFullEmission>(ChainOf(p), GaussianFullEmission(g.means, g.covariances));
}

Hmm<GaussianMixtureDiagEmission> GaussianMixtureDiagHmm(const HmmParameters& p) {
  const auto& g = Expect<GaussianMixtureDiagEmissionParameters>(p, "gmm-diag");
  return Hmm<GaussianMixtureDiagEmission>(
      ChainOf(p),
      GaussianMixtureDiagEmission(g.weights, ToRowMajor(g.means), ToRowMajor(g.variances)));
}

Hmm<GaussianMixtureFullEmission> GaussianMixtureFullHmm(const HmmParameters& p) {
  const auto& g = Expect<GaussianMixtureFullEmissionParameters>(p, "gmm-full");
  return Hmm<GaussianMixtureFullEmission>(
      ChainOf(p), GaussianMixtureFullEmission(g.weights, ToRowMajor(g.means), g.covariances));
}

Hmm<ProductCategoricalEmission> ProductCategoricalHmm(const HmmParameters& p) {
  const auto& c = Expect<ProductCategoricalEmissionParameters>(p, "product-categorical");
  return Hmm<ProductCategoricalEmission>(ChainOf(p), ProductCategoricalEmission(c.probabilities));
}

Hmm<ClassifierPosteriorEmission> ClassifierPosteriorHmm(const HmmParameters& p) {
  const auto& c = Expect<ClassifierPosteriorEmissionParameters>(p, "classifier-posterior");
  return Hmm<ClassifierPosteriorEmission>(ChainOf(p),
                                          ClassifierPosteriorEmission(c.confusion, c.trainable));
}

}  // namespace apprentice::models
