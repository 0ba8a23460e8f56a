// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/hmm_parameters.h"

#include <cmath>
#include <iterator>
#include <set>
#include <variant>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm_description.h"

namespace apprentice::models {
namespace {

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
    if (rows_stochastic && std::abs(sum - 1.0) > kStochasticTolerance) {
      throw InvalidArgument(fmt::format("{} row {} sums to {:.12g}, expected 1", what, r, sum));
    }
  }
}

template <class Matrix>
std::vector<GaussianMixtureDiagEmission::ComponentMatrix> ToRowMajor(const std::vector<Matrix>& m) {
  return {m.begin(), m.end()};
}

void CheckEmissionStates(const char* type, Eigen::Index found, Eigen::Index n) {
  if (found != n) {
    throw InvalidArgument(fmt::format("{} emission has {} states, expected {}", type, found, n));
  }
}

}  // namespace

std::string EmissionKindName(size_t index) { return std::string(kEmissionKindNames[index]); }

std::optional<MemberProblem> ExitRowProblem(const Eigen::MatrixXd& transitions,
                                            const Eigen::VectorXd& exit, std::string member,
                                            std::string_view exit_name) {
  for (Eigen::Index i = 0; i < transitions.rows(); ++i) {
    // The exit, then the row in index order, so that the check is reproducible.
    double sum = exit(i);
    for (Eigen::Index j = 0; j < transitions.cols(); ++j) sum += transitions(i, j);
    if (std::abs(sum - 1.0) > kStochasticTolerance) {
      return MemberProblem{std::move(member), i,
                           fmt::format("row sums to {:.12g} with {} {}, expected 1 (within {:g})",
                                       sum - exit(i), exit_name, exit(i), kStochasticTolerance)};
    }
  }
  return std::nullopt;
}

std::optional<MemberProblem> ExitRowProblem(const HmmParameters& h) {
  if (!h.exit) return std::nullopt;
  return ExitRowProblem(h.transitions, *h.exit, "transmat", "exit");
}

std::string EmissionTypeName(const EmissionParameters& emission) {
  return EmissionKindName(emission.index());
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
  } else if (const auto* sp = std::get_if<ScaledPosteriorEmissionParameters>(&hmm.emission)) {
    CheckEmissionStates("scaled-posterior", static_cast<Eigen::Index>(sp->state_classes.size()), n);
    ScaledPosteriorEmission({sp->state_classes.begin(), sp->state_classes.end()}, sp->priors,
                            sp->weight, sp->floor);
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

}  // namespace apprentice::models
