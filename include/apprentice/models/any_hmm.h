// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// AnyHmm: an engine model of any emission kind a model file can hold, as one
/// std::variant. The engine (Hmm<E>) is generic over its emission; AnyHmm is
/// the edge where a kind is chosen at run time (a file read, a command-line
/// option), and callers std::visit it to reach the typed model.
///
/// The alternatives are in the order of EmissionParameters, so index k of an
/// AnyHmm and of its parameters name the same kind (EmissionTypeName).

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/hmm_parameters.h"

namespace apprentice::models {

/// One engine model of any emission kind.
using AnyHmm = std::variant<Hmm<CategoricalEmission>, Hmm<GaussianDiagEmission>,
                            Hmm<GaussianFullEmission>, Hmm<GaussianMixtureDiagEmission>,
                            Hmm<GaussianMixtureFullEmission>, Hmm<ProductCategoricalEmission>,
                            Hmm<ClassifierPosteriorEmission>, Hmm<ScaledPosteriorEmission>>;
static_assert(std::variant_size_v<AnyHmm> == std::variant_size_v<EmissionParameters>);

/// The engine emission of any kind, in the same order (the emissions of
/// AnyHmm's alternatives), for models that hold an emission without a plain
/// chain (models/any_hhmm.h).
using AnyEmission =
    std::variant<CategoricalEmission, GaussianDiagEmission, GaussianFullEmission,
                 GaussianMixtureDiagEmission, GaussianMixtureFullEmission,
                 ProductCategoricalEmission, ClassifierPosteriorEmission, ScaledPosteriorEmission>;
static_assert(std::variant_size_v<AnyEmission> == std::variant_size_v<EmissionParameters>);

/// The engine emission of emission parameters.
/// @throws InvalidArgument when the emission's own checks refuse them.
AnyEmission MakeEmission(const EmissionParameters& parameters);
/// The parameters of an engine emission (not validated here).
EmissionParameters EmissionParametersOf(const AnyEmission& emission);

/// The engine model of (validated) parameters; state names are not part of it.
/// @throws InvalidArgument when the emission's own checks refuse the parameters.
AnyHmm MakeHmm(const HmmParameters& parameters);

/// The parameters of an engine model (validated), for writing a model file.
/// A typed Hmm<E> converts to AnyHmm implicitly.
HmmParameters ToParameters(const AnyHmm& hmm, std::vector<std::string> state_names = {});

/// The file's name of the model's emission kind (as EmissionTypeName).
std::string EmissionTypeName(const AnyHmm& hmm);

/// What one frame of a model's input holds: symbols of a categorical alphabet,
/// channels of a product, classes of a classifier, or dimensions of a Gaussian.
struct FrameWidth {
  Eigen::Index count = 0;
  std::string unit;  ///< "symbols", "channels", "classes" or "dimensions".
};
FrameWidth FrameWidthOf(const AnyHmm& hmm);
FrameWidth FrameWidthOf(const AnyEmission& emission);

/// The index in AnyHmm of the kind a model file names `name` ("gmm-diag"), or
/// nullopt for a name that is none of them.
std::optional<size_t> EmissionKindIndex(std::string_view name);

/// The emission type E of Hmm<E>.
template <class H>
struct HmmEmission;
template <class E>
struct HmmEmission<Hmm<E>> {
  using type = E;
};

/// The index of Hmm<E> among AnyHmm's alternatives (its EmissionKindName).
template <class E, size_t I = 0>
constexpr size_t EmissionKindIndexOf() {
  if constexpr (std::is_same_v<Hmm<E>, std::variant_alternative_t<I, AnyHmm>>) {
    return I;
  } else {
    return EmissionKindIndexOf<E, I + 1>();
  }
}

/// Calls `f(std::type_identity<E>{})` for the emission E of the kind at
/// `index` of AnyHmm, so a caller that picks a kind at run time before any
/// model exists (to train one) reaches a template over E.
/// @pre index < std::variant_size_v<AnyHmm>.
template <class F>
decltype(auto) WithEmissionType(size_t index, F&& f) {
  using First = typename HmmEmission<std::variant_alternative_t<0, AnyHmm>>::type;
  using Result = decltype(f(std::type_identity<First>{}));
  return [&]<size_t... I>(std::index_sequence<I...>)->Result {
    using Call = Result (*)(F&);
    static constexpr Call kCalls[] = {+[](F& g) -> Result {
      return g(
          std::type_identity<typename HmmEmission<std::variant_alternative_t<I, AnyHmm>>::type>{});
    }...};
    return kCalls[index](f);
  }
  (std::make_index_sequence<std::variant_size_v<AnyHmm>>{});
}

}  // namespace apprentice::models
