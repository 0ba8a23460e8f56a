// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// AnyHhmm: a two-level hierarchical HMM (models/hhmm.h) of any emission kind
/// a model file can hold, as one std::variant, the counterpart of AnyHmm
/// (models/any_hmm.h) for kind "hhmm". Alternative k has the emission of
/// AnyEmission's alternative k, so the kinds' names and indices are
/// EmissionKindName / EmissionKindIndex, and a kind chosen at run time before
/// a model exists reaches a template over E through WithEmissionType.

#include <cstddef>
#include <string>
#include <variant>

#include "apprentice/models/any_hmm.h"
#include "apprentice/models/hhmm.h"
#include "apprentice/models/hhmm_description.h"

namespace apprentice::models {

namespace detail {
template <class V>
struct HhmmVariantOf;
template <class... E>
struct HhmmVariantOf<std::variant<E...>> {
  using type = std::variant<Hhmm<E>...>;
};
}  // namespace detail

/// One HHMM of any emission kind (the kinds of AnyEmission, in its order).
using AnyHhmm = detail::HhmmVariantOf<AnyEmission>::type;

/// The structure of parameters (models::HhmmStructure's checks).
/// @throws InvalidArgument naming the offending entry.
HhmmStructure MakeHhmmStructure(const HhmmParameters& parameters);

/// The engine model of parameters.
/// @throws InvalidArgument as HhmmStructure's constructor or the emission's own checks.
AnyHhmm MakeHhmm(const HhmmParameters& parameters);

/// What the engine model does not hold: the level names and, per primitive,
/// the level-1 label it decodes to (empty: its name).
struct HhmmNames {
  std::string primitive_level;
  std::string activity_level;
  std::vector<std::string> primitive_labels;
};

/// The parameters of an engine model (validated), for writing a model file;
/// shared flags follow the slots (a primitive of 2+ parents is shared).
/// @throws InvalidArgument if `names` has another count of labels than primitives.
HhmmParameters ToHhmmParameters(const AnyHhmm& hhmm, const HhmmNames& names);

/// Checks everything the file reader checks, as InvalidArgument.
void Validate(const HhmmParameters& parameters);

/// The emission type E of Hhmm<E>.
template <class H>
struct HhmmEmission;
template <class E>
struct HhmmEmission<Hhmm<E>> {
  using type = E;
};

}  // namespace apprentice::models
