// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hmm_file.h"

#include <cmath>
#include <set>
#include <utility>
#include <variant>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/models/emissions_full.h"

namespace apprentice::io {
namespace {

constexpr double kTolerance = models::kStochasticTolerance;

// A covariance as the parser reads it: D x D finite numbers, symmetric within
// models::GaussianFullEmission::kSymmetryTolerance and positive definite, each
// failure located at its JSON pointer.
Eigen::MatrixXd ReadCovariance(const JsonValue& v, Eigen::Index d) {
  Eigen::MatrixXd c = v.Matrix(d, d);
  for (Eigen::Index a = 0; a < d; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      const double scale = std::sqrt(std::abs(c(a, a) * c(b, b)));
      if (!(std::abs(c(a, b) - c(b, a)) <=
            models::GaussianFullEmission::kSymmetryTolerance * scale)) {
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

Json HmmModelToJson(const models::HmmParameters& hmm, const Provenance& provenance) {
  models::Validate(hmm);
  Json j = ModelEnvelope("hmm", kHmmModelVersion, provenance);
  j["states"] = hmm.num_states();
  j["initial"] = VectorToJson(hmm.initial, "initial");
  j["transmat"] = MatrixToJson(hmm.transitions, "transmat");
  if (hmm.exit) j["exit"] = VectorToJson(*hmm.exit, "exit");
  Json e;
  if (const auto* c = std::get_if<models::CategoricalEmissionParameters>(&hmm.emission)) {
    e["type"] = "categorical";
    e["symbols"] = c->probabilities.cols();
    e["probabilities"] = MatrixToJson(c->probabilities, "emission probabilities");
  } else if (const auto* f = std::get_if<models::GaussianFullEmissionParameters>(&hmm.emission)) {
    e["type"] = "gaussian-full";
    e["dimensions"] = f->means.cols();
    e["means"] = MatrixToJson(f->means, "means");
    Json covariances = Json::array();
    for (const auto& m : f->covariances) covariances.push_back(MatrixToJson(m, "covariances"));
    e["covariances"] = std::move(covariances);
  } else if (const auto* md =
                 std::get_if<models::GaussianMixtureDiagEmissionParameters>(&hmm.emission)) {
    e["type"] = "gmm-diag";
    e["components"] = md->weights.cols();
    e["dimensions"] = md->means.front().cols();
    e["weights"] = MatrixToJson(md->weights, "weights");
    Json means = Json::array(), variances = Json::array();
    for (const auto& m : md->means) means.push_back(MatrixToJson(m, "means"));
    for (const auto& v : md->variances) variances.push_back(MatrixToJson(v, "variances"));
    e["means"] = std::move(means);
    e["variances"] = std::move(variances);
  } else if (const auto* mf =
                 std::get_if<models::GaussianMixtureFullEmissionParameters>(&hmm.emission)) {
    e["type"] = "gmm-full";
    e["components"] = mf->weights.cols();
    e["dimensions"] = mf->means.front().cols();
    e["weights"] = MatrixToJson(mf->weights, "weights");
    Json means = Json::array(), covariances = Json::array();
    for (const auto& m : mf->means) means.push_back(MatrixToJson(m, "means"));
    for (const auto& state : mf->covariances) {
      Json list = Json::array();
      for (const auto& m : state) list.push_back(MatrixToJson(m, "covariances"));
      covariances.push_back(std::move(list));
    }
    e["means"] = std::move(means);
    e["covariances"] = std::move(covariances);
  } else if (const auto* pc =
                 std::get_if<models::ProductCategoricalEmissionParameters>(&hmm.emission)) {
    e["type"] = "product-categorical";
    e["channels"] = pc->probabilities.size();
    Json symbols = Json::array(), probabilities = Json::array();
    for (const auto& p : pc->probabilities) {
      symbols.push_back(p.cols());
      probabilities.push_back(MatrixToJson(p, "emission probabilities"));
    }
    e["symbols"] = std::move(symbols);
    e["probabilities"] = std::move(probabilities);
  } else if (const auto* cp =
                 std::get_if<models::ClassifierPosteriorEmissionParameters>(&hmm.emission)) {
    e["type"] = "classifier-posterior";
    e["classes"] = cp->confusion.cols();
    e["trainable"] = cp->trainable;
    e["confusion"] = MatrixToJson(cp->confusion, "confusion");
  } else {
    const auto& g = std::get<models::GaussianDiagEmissionParameters>(hmm.emission);
    e["type"] = "gaussian-diag";
    e["dimensions"] = g.means.cols();
    e["means"] = MatrixToJson(g.means, "means");
    e["variances"] = MatrixToJson(g.variances, "variances");
  }
  j["emission"] = std::move(e);
  if (!hmm.state_names.empty()) j["state_names"] = hmm.state_names;
  return j;
}

HmmModelFile ParseHmmModel(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  JsonValue root = doc.root();
  HmmModelFile out;
  out.header = ReadModelHeader(root, "hmm", kHmmModelVersion);
  root.CheckKeys({"format", "version", "kind", "provenance", "states", "initial", "transmat",
                  "exit", "emission", "state_names"});
  models::HmmParameters& h = out.hmm;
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
    JsonValue tm = root.At("transmat");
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
  JsonValue e = root.At("emission");
  const std::string type = e.At("type").String();
  if (type == "categorical") {
    e.CheckKeys({"type", "symbols", "probabilities"});
    const Eigen::Index m = e.At("symbols").Int(1, 1 << 24);
    h.emission = models::CategoricalEmissionParameters{
        e.At("probabilities").StochasticMatrix(n, m, kTolerance)};
  } else if (type == "gaussian-diag") {
    e.CheckKeys({"type", "dimensions", "means", "variances"});
    const Eigen::Index d = e.At("dimensions").Int(1, 1 << 20);
    models::GaussianDiagEmissionParameters g;
    g.means = e.At("means").Matrix(n, d);
    g.variances = e.At("variances").PositiveMatrix(n, d);
    h.emission = std::move(g);
  } else if (type == "gaussian-full") {
    e.CheckKeys({"type", "dimensions", "means", "covariances"});
    const Eigen::Index d = e.At("dimensions").Int(1, 1 << 12);
    models::GaussianFullEmissionParameters g;
    g.means = e.At("means").Matrix(n, d);
    JsonValue cov = e.At("covariances");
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
    JsonValue mv = e.At("means");
    mv.ArraySize(static_cast<size_t>(n));
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) means.push_back(mv.At(i).Matrix(k, d));
    if (full) {
      models::GaussianMixtureFullEmissionParameters g{std::move(weights), std::move(means), {}};
      JsonValue cov = e.At("covariances");
      cov.ArraySize(static_cast<size_t>(n));
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        JsonValue state = cov.At(i);
        state.ArraySize(static_cast<size_t>(k));
        std::vector<Eigen::MatrixXd> list;
        for (size_t j = 0; j < static_cast<size_t>(k); ++j) {
          list.push_back(ReadCovariance(state.At(j), d));
        }
        g.covariances.push_back(std::move(list));
      }
      h.emission = std::move(g);
    } else {
      models::GaussianMixtureDiagEmissionParameters g{std::move(weights), std::move(means), {}};
      JsonValue var = e.At("variances");
      var.ArraySize(static_cast<size_t>(n));
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        g.variances.push_back(var.At(i).PositiveMatrix(k, d));
      }
      h.emission = std::move(g);
    }
  } else if (type == "product-categorical") {
    e.CheckKeys({"type", "channels", "symbols", "probabilities"});
    const Eigen::Index channels = e.At("channels").Int(1, 1 << 16);
    JsonValue symbols = e.At("symbols");
    symbols.ArraySize(static_cast<size_t>(channels));
    JsonValue probabilities = e.At("probabilities");
    probabilities.ArraySize(static_cast<size_t>(channels));
    models::ProductCategoricalEmissionParameters p;
    for (size_t c = 0; c < static_cast<size_t>(channels); ++c) {
      const Eigen::Index m = symbols.At(c).Int(1, 1 << 24);
      p.probabilities.push_back(probabilities.At(c).StochasticMatrix(n, m, kTolerance));
    }
    h.emission = std::move(p);
  } else if (type == "classifier-posterior") {
    e.CheckKeys({"type", "classes", "trainable", "confusion"});
    const Eigen::Index c = e.At("classes").Int(1, 1 << 24);
    models::ClassifierPosteriorEmissionParameters p;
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
    models::Validate(h);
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
  return ParseHmmModel(ReadInputFile(path, JsonReadLimits()), path);
}

void WriteHmmModel(const std::string& path, const models::HmmParameters& hmm,
                   const Provenance& provenance) {
  WriteJsonFile(path, HmmModelToJson(hmm, provenance));
}

models::AnyHmm EngineHmm(const HmmModelFile& file, const std::string& path) {
  try {
    return models::MakeHmm(file.hmm);
  } catch (const InvalidArgument& error) {
    ThrowInputError(Location{.file = path}, error.what());
  }
}

void WriteHmmModel(const std::string& path, const models::AnyHmm& hmm,
                   std::vector<std::string> state_names, const Provenance& provenance) {
  WriteHmmModel(path, models::ToParameters(hmm, std::move(state_names)), provenance);
}

Json HmmModelDescription(const std::string& path, const HmmModelFile& file,
                         const models::FrameWidth& width) {
  Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["states"] = file.hmm.num_states();
  j["emission"] = models::EmissionTypeName(file.hmm.emission);
  j[width.unit] = width.count;
  j["exit_probabilities"] = file.hmm.exit.has_value();
  j["provenance"] = ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::io
