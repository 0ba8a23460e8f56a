// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The member list of an "hmm" model file (docs/formats.md), declared once for
/// io's archive (io/archive.h), which writes, reads and checks it: the counts
/// that size the arrays ("states", "symbols", "dimensions", ...) are written
/// from the matrices and read before them, and every array carries its
/// entries' constraints (probability vectors, stochastic rows, positive
/// variances, symmetric positive-definite covariances). The archive is a
/// template parameter, so this header needs nothing of io.

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/member_problem.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm_parameters.h"

namespace apprentice::models {

/// The file's names of the emission kinds, by EmissionParameters index.
inline constexpr std::array<std::string_view, 8> kEmissionKindNames = {
    "categorical", "gaussian-diag",       "gaussian-full",        "gmm-diag",
    "gmm-full",    "product-categorical", "classifier-posterior", "scaled-posterior"};
static_assert(kEmissionKindNames.size() == std::variant_size_v<EmissionParameters>);

namespace detail {

inline int Cols(const Eigen::MatrixXd& m) { return static_cast<int>(m.cols()); }

// The column count of the first matrix of a per-state list (0 when empty:
// Validate refuses such a model before it is written).
template <class List>
int FirstCols(const List& list) {
  return list.empty() ? 0 : static_cast<int>(list.front().cols());
}

}  // namespace detail

/// With exit probabilities: the first row i of "transmat" whose entries and
/// exit(i) do not sum to 1 within kStochasticTolerance ("row sums to 0.5 with
/// exit 0.25, expected 1 (within 1e-09)"); nullopt without exits or when all do.
std::optional<MemberProblem> ExitRowProblem(const HmmParameters& h);
/// The same for any chain with exits: the first row i of `transitions` whose
/// entries and `exit`(i) do not sum to 1, at `member` (row i), the message
/// naming the exit as `exit_name` ("row sums to 0.5 with end 0.25, ...").
std::optional<MemberProblem> ExitRowProblem(const Eigen::MatrixXd& transitions,
                                            const Eigen::VectorXd& exit, std::string member,
                                            std::string_view exit_name);

template <class A>
void Describe(A& a, CategoricalEmissionParameters& e, Eigen::Index n) {
  int m = detail::Cols(e.probabilities);
  a.Count("symbols", m, 1, 1 << 24);
  a.Matrix("probabilities", e.probabilities,
           {.what = "emission probabilities",
            .rows = n,
            .cols = m,
            .sum_tolerance = kStochasticTolerance});
}

template <class A>
void Describe(A& a, GaussianDiagEmissionParameters& e, Eigen::Index n) {
  int d = detail::Cols(e.means);
  a.Count("dimensions", d, 1, 1 << 20);
  a.Matrix("means", e.means, {.what = "means", .rows = n, .cols = d});
  a.Matrix("variances", e.variances, {.what = "variances", .rows = n, .cols = d, .positive = true});
}

template <class A>
void Describe(A& a, GaussianFullEmissionParameters& e, Eigen::Index n) {
  int d = detail::Cols(e.means);
  a.Count("dimensions", d, 1, 1 << 12);
  a.Matrix("means", e.means, {.what = "means", .rows = n, .cols = d});
  a.Matrices("covariances", e.covariances, static_cast<size_t>(n),
             {.what = "covariances",
              .rows = d,
              .cols = d,
              .symmetry_tolerance = GaussianFullEmission::kSymmetryTolerance});
}

namespace detail {

// The members every mixture has: "components" K, "dimensions" D (at most
// `max_dimensions`), the N x K "weights" (stochastic rows) and the N K x D
// "means"; returns {K, D} for the members that follow.
template <class A, class Mixture>
std::pair<int, int> DescribeMixture(A& a, Mixture& e, Eigen::Index n, int max_dimensions) {
  int k = Cols(e.weights);
  int d = FirstCols(e.means);
  a.Count("components", k, 1, 1 << 16);
  a.Count("dimensions", d, 1, max_dimensions);
  a.Matrix("weights", e.weights,
           {.what = "weights", .rows = n, .cols = k, .sum_tolerance = kStochasticTolerance});
  a.Matrices("means", e.means, static_cast<size_t>(n), {.what = "means", .rows = k, .cols = d});
  return {k, d};
}

}  // namespace detail

template <class A>
void Describe(A& a, GaussianMixtureDiagEmissionParameters& e, Eigen::Index n) {
  const auto [k, d] = detail::DescribeMixture(a, e, n, 1 << 20);
  a.Matrices("variances", e.variances, static_cast<size_t>(n),
             {.what = "variances", .rows = k, .cols = d, .positive = true});
}

template <class A>
void Describe(A& a, GaussianMixtureFullEmissionParameters& e, Eigen::Index n) {
  const auto [k, d] = detail::DescribeMixture(a, e, n, 1 << 12);
  a.MatrixLists("covariances", e.covariances, static_cast<size_t>(n), static_cast<size_t>(k),
                {.what = "covariances",
                 .rows = d,
                 .cols = d,
                 .symmetry_tolerance = GaussianFullEmission::kSymmetryTolerance});
}

template <class A>
void Describe(A& a, ProductCategoricalEmissionParameters& e, Eigen::Index n) {
  int channels = static_cast<int>(e.probabilities.size());
  a.Count("channels", channels, 1, 1 << 16);
  std::vector<int> symbols;
  for (const auto& p : e.probabilities) symbols.push_back(detail::Cols(p));
  a.Integers("symbols", symbols, static_cast<size_t>(channels), 1, 1 << 24);
  a.Matrices("probabilities", e.probabilities, static_cast<size_t>(channels),
             {.what = "emission probabilities", .rows = n, .sum_tolerance = kStochasticTolerance},
             symbols);
}

template <class A>
void Describe(A& a, ClassifierPosteriorEmissionParameters& e, Eigen::Index n) {
  int c = detail::Cols(e.confusion);
  a.Count("classes", c, 1, 1 << 24);
  a.Flag("trainable", e.trainable);
  a.Matrix("confusion", e.confusion,
           {.what = "confusion", .rows = n, .cols = c, .sum_tolerance = kStochasticTolerance});
}

template <class A>
void Describe(A& a, ScaledPosteriorEmissionParameters& e, Eigen::Index n) {
  int c = static_cast<int>(e.priors.size());
  a.Count("classes", c, 1, 1 << 24);
  a.Integers("state_classes", e.state_classes, static_cast<size_t>(n), 0, c - 1);
  a.Vector("priors", e.priors,
           {.what = "priors", .size = c, .positive = true, .sum_tolerance = kStochasticTolerance});
  a.Number("weight", e.weight,
           {.lo = 0.0,
            .hi = ScaledPosteriorEmission::kMaxWeight,
            .hi_open = false,
            .text = "a number in (0, 1e9]"});
  a.Number("floor", e.floor,
           {.lo = 0.0, .hi = 1.0, .lo_open = false, .text = "a number in [0, 1)"});
}

/// The "emission" object: "type", then the members of that kind.
template <class A>
void Describe(A& a, EmissionParameters& e, Eigen::Index n) {
  a.Variant("type", e, {.names = kEmissionKindNames, .what = "emission type"},
            [n](auto& archive, auto& alternative) { Describe(archive, alternative, n); });
}

/// The model's members after the envelope: "states", "initial", "transmat",
/// "exit" (optional: rows of [transmat | exit] then sum to 1), "emission" and
/// "state_names" (optional).
template <class A>
void Describe(A& a, HmmParameters& h) {
  int n = static_cast<int>(h.num_states());
  a.Count("states", n, 1, 1 << 20);
  a.Vector("initial", h.initial,
           {.what = "initial", .size = n, .sum_tolerance = kStochasticTolerance});
  const bool with_exit = a.Present("exit", h.exit.has_value());
  a.Matrix("transmat", h.transitions,
           {.what = "transmat",
            .rows = n,
            .cols = n,
            .probability = with_exit,
            .sum_tolerance = with_exit ? 0.0 : kStochasticTolerance});
  a.OptionalVector("exit", h.exit, {.what = "exit", .size = n, .probability = true});
  a.Check([&] { return ExitRowProblem(h); });
  a.Object("emission", h.emission, static_cast<Eigen::Index>(n));
  a.Names("state_names", h.state_names, static_cast<size_t>(n), "state name");
}

}  // namespace apprentice::models
