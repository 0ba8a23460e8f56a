// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/any_hmm.h"

namespace apprentice::models {
namespace {

// Per kind, the engine emission of its parameters and back: the only code
// that names both; everything else goes through AnyHmm and EmissionParameters.
template <class To, class From>
std::vector<To> Converted(const std::vector<From>& m) {
  return {m.begin(), m.end()};
}

CategoricalEmission EmissionOf(const CategoricalEmissionParameters& p) {
  return CategoricalEmission(p.probabilities);
}
GaussianDiagEmission EmissionOf(const GaussianDiagEmissionParameters& p) {
  return GaussianDiagEmission(p.means, p.variances);
}
GaussianFullEmission EmissionOf(const GaussianFullEmissionParameters& p) {
  return GaussianFullEmission(p.means, p.covariances);
}
GaussianMixtureDiagEmission EmissionOf(const GaussianMixtureDiagEmissionParameters& p) {
  using M = GaussianMixtureDiagEmission::ComponentMatrix;
  return GaussianMixtureDiagEmission(p.weights, Converted<M>(p.means), Converted<M>(p.variances));
}
GaussianMixtureFullEmission EmissionOf(const GaussianMixtureFullEmissionParameters& p) {
  using M = GaussianMixtureDiagEmission::ComponentMatrix;
  return GaussianMixtureFullEmission(p.weights, Converted<M>(p.means), p.covariances);
}
ProductCategoricalEmission EmissionOf(const ProductCategoricalEmissionParameters& p) {
  return ProductCategoricalEmission(p.probabilities);
}
ClassifierPosteriorEmission EmissionOf(const ClassifierPosteriorEmissionParameters& p) {
  return ClassifierPosteriorEmission(p.confusion, p.trainable);
}
ScaledPosteriorEmission EmissionOf(const ScaledPosteriorEmissionParameters& p) {
  return ScaledPosteriorEmission(Converted<int32_t>(p.state_classes), p.priors, p.weight, p.floor);
}

CategoricalEmissionParameters ParametersOf(const CategoricalEmission& e) {
  return {e.probabilities()};
}
GaussianDiagEmissionParameters ParametersOf(const GaussianDiagEmission& e) {
  return {e.means(), e.variances()};
}
GaussianFullEmissionParameters ParametersOf(const GaussianFullEmission& e) {
  return {e.means(), e.covariances()};
}
GaussianMixtureDiagEmissionParameters ParametersOf(const GaussianMixtureDiagEmission& e) {
  return {e.weights(), Converted<Eigen::MatrixXd>(e.means()),
          Converted<Eigen::MatrixXd>(e.variances())};
}
GaussianMixtureFullEmissionParameters ParametersOf(const GaussianMixtureFullEmission& e) {
  return {e.weights(), Converted<Eigen::MatrixXd>(e.means()), e.covariances()};
}
ProductCategoricalEmissionParameters ParametersOf(const ProductCategoricalEmission& e) {
  return {e.probabilities()};
}
ClassifierPosteriorEmissionParameters ParametersOf(const ClassifierPosteriorEmission& e) {
  return {e.confusion(), e.trainable()};
}
ScaledPosteriorEmissionParameters ParametersOf(const ScaledPosteriorEmission& e) {
  return {Converted<int>(e.state_classes()), e.priors(), e.weight(), e.floor()};
}

}  // namespace

AnyEmission MakeEmission(const EmissionParameters& parameters) {
  return std::visit([](const auto& emission) -> AnyEmission { return EmissionOf(emission); },
                    parameters);
}

EmissionParameters EmissionParametersOf(const AnyEmission& emission) {
  return std::visit([](const auto& e) -> EmissionParameters { return ParametersOf(e); }, emission);
}

AnyHmm MakeHmm(const HmmParameters& p) {
  return std::visit(
      [&](auto&& e) -> AnyHmm {
        using E = std::decay_t<decltype(e)>;
        return Hmm<E>(StateChain(p.initial, p.transitions, p.exit), std::move(e));
      },
      MakeEmission(p.emission));
}

HmmParameters ToParameters(const AnyHmm& hmm, std::vector<std::string> state_names) {
  HmmParameters p = std::visit(
      [&](const auto& h) {
        return HmmParameters{h.chain().initial(), h.chain().transitions(), h.chain().exit(),
                             ParametersOf(h.emission()), std::move(state_names)};
      },
      hmm);
  Validate(p);
  return p;
}

FrameWidth FrameWidthOf(const AnyHmm& hmm) {
  return std::visit([](const auto& h) { return FrameWidthOf(AnyEmission(h.emission())); }, hmm);
}

FrameWidth FrameWidthOf(const AnyEmission& emission) {
  return std::visit(
      [](const auto& e) -> FrameWidth {
        if constexpr (requires { e.num_channels(); }) {
          return {e.num_channels(), "channels"};
        } else if constexpr (requires { e.num_symbols(); }) {
          return {e.num_symbols(), "symbols"};
        } else if constexpr (requires { e.num_classes(); }) {
          return {e.num_classes(), "classes"};
        } else {
          return {e.num_dimensions(), "dimensions"};
        }
      },
      emission);
}

std::string EmissionTypeName(const AnyHmm& hmm) { return EmissionKindName(hmm.index()); }

std::optional<size_t> EmissionKindIndex(std::string_view name) {
  for (size_t k = 0; k < std::variant_size_v<AnyHmm>; ++k) {
    if (EmissionKindName(k) == name) return k;
  }
  return std::nullopt;
}

}  // namespace apprentice::models
