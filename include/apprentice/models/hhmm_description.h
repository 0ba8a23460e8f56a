// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The parameters of a two-level hierarchical HMM (models/hhmm.h) as a model
/// file of kind "hhmm" holds them (docs/hhmm.md section 4), and their
/// member list declared once for io's archive (io/archive.h), as
/// models/hmm_description.h does for kind "hmm". The emission is described by
/// hmm_description.h's Describe over the production states.
///
/// Members after the envelope: "primitive_level" and "activity_level" (the
/// label levels of a dataset the model recognises), "primitives" (each with
/// its name, the level-1 label it decodes to, whether it is shared, and its
/// chain: "states", "initial", "transmat", "exit"), "activities" (each with
/// its name, "slots", the primitive of each slot, "initial", "transmat" and
/// "end"), "top" (pi^2, A^2 and optional "end" over activities) and
/// "emission" (over the production states, primitive by primitive).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/member_problem.h"
#include "apprentice/models/hmm_description.h"
#include "apprentice/models/hmm_parameters.h"

namespace apprentice::models {

/// A primitive as the file holds it.
struct HhmmPrimitiveParameters {
  std::string name;   ///< Unique among primitives ("G3@Suturing" for a per-activity copy).
  std::string label;  ///< The level-1 label it decodes to ("G3").
  bool shared =
      false;  ///< Tied across activities: true exactly when it fills slots of 2+ activities.
  Eigen::VectorXd initial;      ///< Over its production states; sums to 1.
  Eigen::MatrixXd transitions;  ///< States x states; row i of [transmat | exit] sums to 1.
  Eigen::VectorXd exit;

  Eigen::Index num_states() const { return initial.size(); }
};

/// An activity (level-2 state) as the file holds it.
struct HhmmActivityParameters {
  std::string name;             ///< Unique among activities; its level-2 label.
  std::vector<int> slots;       ///< The primitive index of each slot.
  Eigen::VectorXd initial;      ///< pi^1_k over slots.
  Eigen::MatrixXd transitions;  ///< A^1_k; row s of [transmat | end] sums to 1.
  Eigen::VectorXd end;          ///< A^1_k(s, end).
};

/// The top level over activities (a NetworkGrammar).
struct HhmmTopParameters {
  Eigen::VectorXd initial;
  Eigen::MatrixXd transitions;
  std::optional<Eigen::VectorXd> end;
};

/// A complete HHMM parameter set with the names a recogniser needs.
struct HhmmParameters {
  std::string primitive_level;  ///< Level 1's label level ("gesture").
  std::string activity_level;   ///< Level 2's label level ("task").
  std::vector<HhmmPrimitiveParameters> primitives;
  std::vector<HhmmActivityParameters> activities;
  HhmmTopParameters top;
  EmissionParameters emission;  ///< Over the production states, primitive by primitive.

  /// Sigma over primitives of their states (the emission's state count).
  Eigen::Index num_production_states() const {
    Eigen::Index n = 0;
    for (const auto& p : primitives) n += p.num_states();
    return n;
  }
};

/// The first problem of the parameters' cross-references (no primitive or no
/// activity, a slot naming a primitive out of range, a primitive in no slot,
/// a repeated name, a shared flag that disagrees with the slots), reported at
/// its top-level member and element.
std::optional<MemberProblem> HhmmStructureProblem(const HhmmParameters& h);

template <class A>
void Describe(A& a, HhmmPrimitiveParameters& p) {
  int n = static_cast<int>(p.num_states());
  a.Text("name", p.name, {});
  a.Text("label", p.label, {});
  a.Flag("shared", p.shared);
  a.Count("states", n, 1, 1 << 16);
  a.Vector("initial", p.initial,
           {.what = "initial", .size = n, .sum_tolerance = kStochasticTolerance});
  a.Matrix("transmat", p.transitions,
           {.what = "transmat", .rows = n, .cols = n, .probability = true});
  a.Vector("exit", p.exit, {.what = "exit", .size = n, .probability = true});
  a.Check([&] { return ExitRowProblem(p.transitions, p.exit, "transmat", "exit"); });
}

template <class A>
void Describe(A& a, HhmmActivityParameters& k) {
  int n = static_cast<int>(k.slots.size());
  a.Text("name", k.name, {});
  a.Count("slots", n, 1, 1 << 16);
  a.Integers("primitives", k.slots, static_cast<size_t>(n), 0, (1 << 20) - 1);
  a.Vector("initial", k.initial,
           {.what = "initial", .size = n, .sum_tolerance = kStochasticTolerance});
  a.Matrix("transmat", k.transitions,
           {.what = "transmat", .rows = n, .cols = n, .probability = true});
  a.Vector("end", k.end, {.what = "end", .size = n, .probability = true});
  a.Check([&] { return ExitRowProblem(k.transitions, k.end, "transmat", "end"); });
}

/// The top level over `k` activities.
template <class A>
void Describe(A& a, HhmmTopParameters& t, Eigen::Index k) {
  const bool with_end = a.Present("end", t.end.has_value());
  a.Vector("initial", t.initial,
           {.what = "initial", .size = k, .sum_tolerance = kStochasticTolerance});
  a.Matrix("transmat", t.transitions,
           {.what = "transmat",
            .rows = k,
            .cols = k,
            .probability = with_end,
            .sum_tolerance = with_end ? 0.0 : kStochasticTolerance});
  a.OptionalVector("end", t.end, {.what = "end", .size = k, .probability = true});
  a.Check([&]() -> std::optional<MemberProblem> {
    if (!t.end) return std::nullopt;
    return ExitRowProblem(t.transitions, *t.end, "transmat", "end");
  });
}

/// The model's members after the envelope (see the file comment).
template <class A>
void Describe(A& a, HhmmParameters& h) {
  a.Text("primitive_level", h.primitive_level, {});
  a.Text("activity_level", h.activity_level, {});
  a.List("primitives", h.primitives);
  a.List("activities", h.activities);
  a.Check([&] { return HhmmStructureProblem(h); });
  a.Object("top", h.top, static_cast<Eigen::Index>(h.activities.size()));
  a.Object("emission", h.emission, h.num_production_states());
}

}  // namespace apprentice::models
