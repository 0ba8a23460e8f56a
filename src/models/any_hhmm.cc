// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/any_hhmm.h"

#include <map>
#include <set>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::models {

std::optional<MemberProblem> HhmmStructureProblem(const HhmmParameters& h) {
  if (h.primitives.empty()) {
    return MemberProblem{"primitives", std::nullopt, "no primitive, expected at least one"};
  }
  if (h.activities.empty()) {
    return MemberProblem{"activities", std::nullopt, "no activity, expected at least one"};
  }
  std::set<std::string> names;
  for (size_t p = 0; p < h.primitives.size(); ++p) {
    if (!names.insert(h.primitives[p].name).second) {
      return MemberProblem{"primitives", static_cast<std::ptrdiff_t>(p),
                           fmt::format("primitive \"{}\" appears twice, expected unique names",
                                       h.primitives[p].name)};
    }
  }
  names.clear();
  const auto num_primitives = static_cast<int>(h.primitives.size());
  std::vector<std::set<size_t>> parents(h.primitives.size());
  for (size_t k = 0; k < h.activities.size(); ++k) {
    const HhmmActivityParameters& a = h.activities[k];
    if (!names.insert(a.name).second) {
      return MemberProblem{
          "activities", static_cast<std::ptrdiff_t>(k),
          fmt::format("activity \"{}\" appears twice, expected unique names", a.name)};
    }
    for (size_t s = 0; s < a.slots.size(); ++s) {
      if (a.slots[s] >= num_primitives) {
        return MemberProblem{"activities", static_cast<std::ptrdiff_t>(k),
                             fmt::format("slot {} names primitive {}, expected 0 to {}", s,
                                         a.slots[s], num_primitives - 1)};
      }
      parents[static_cast<size_t>(a.slots[s])].insert(k);
    }
  }
  for (size_t p = 0; p < h.primitives.size(); ++p) {
    if (parents[p].empty()) {
      return MemberProblem{"primitives", static_cast<std::ptrdiff_t>(p),
                           fmt::format("primitive \"{}\" fills no slot of any activity, expected "
                                       "at least one",
                                       h.primitives[p].name)};
    }
    const bool shared = parents[p].size() > 1;
    if (h.primitives[p].shared != shared) {
      return MemberProblem{
          "primitives", static_cast<std::ptrdiff_t>(p),
          fmt::format("primitive \"{}\" has shared {} but fills slots of {} "
                      "activit{}, expected shared {}",
                      h.primitives[p].name, h.primitives[p].shared, parents[p].size(),
                      parents[p].size() == 1 ? "y" : "ies", shared)};
    }
  }
  return std::nullopt;
}

HhmmStructure MakeHhmmStructure(const HhmmParameters& parameters) {
  std::vector<HhmmPrimitive> primitives;
  for (const HhmmPrimitiveParameters& p : parameters.primitives) {
    primitives.push_back(HhmmPrimitive{p.name, StateChain(p.initial, p.transitions, p.exit)});
  }
  std::vector<HhmmActivity> activities;
  for (const HhmmActivityParameters& a : parameters.activities) {
    activities.push_back(HhmmActivity{a.name, std::vector<int32_t>(a.slots.begin(), a.slots.end()),
                                      a.initial, a.transitions, a.end});
  }
  return HhmmStructure(
      std::move(primitives), std::move(activities),
      NetworkGrammar{parameters.top.initial, parameters.top.transitions, parameters.top.end});
}

AnyHhmm MakeHhmm(const HhmmParameters& parameters) {
  HhmmStructure structure = MakeHhmmStructure(parameters);
  return std::visit(
      [&](auto&& e) -> AnyHhmm {
        using E = std::decay_t<decltype(e)>;
        return Hhmm<E>(std::move(structure), std::move(e));
      },
      MakeEmission(parameters.emission));
}

HhmmParameters ToHhmmParameters(const AnyHhmm& hhmm, const HhmmNames& names) {
  HhmmParameters out;
  out.primitive_level = names.primitive_level;
  out.activity_level = names.activity_level;
  std::visit(
      [&](const auto& h) {
        const HhmmStructure& s = h.structure();
        if (names.primitive_labels.size() != static_cast<size_t>(s.num_primitives())) {
          throw InvalidArgument(
              fmt::format("{} primitive labels for {} primitives, expected one each",
                          names.primitive_labels.size(), s.num_primitives()));
        }
        for (Eigen::Index p = 0; p < s.num_primitives(); ++p) {
          const HhmmPrimitive& primitive = s.primitives()[static_cast<size_t>(p)];
          const std::string& label = names.primitive_labels[static_cast<size_t>(p)];
          out.primitives.push_back(HhmmPrimitiveParameters{
              primitive.name, label.empty() ? primitive.name : label, s.parents(p).size() > 1,
              primitive.chain.initial(), primitive.chain.transitions(),
              primitive.chain.exit().value_or(Eigen::VectorXd())});
        }
        for (const HhmmActivity& a : s.activities()) {
          out.activities.push_back(
              HhmmActivityParameters{a.name, std::vector<int>(a.slots.begin(), a.slots.end()),
                                     a.initial, a.transitions, a.end});
        }
        out.top = HhmmTopParameters{s.top().initial, s.top().transitions, s.top().end};
        out.emission = EmissionParametersOf(AnyEmission(h.emission()));
      },
      hhmm);
  Validate(out);
  return out;
}

void Validate(const HhmmParameters& parameters) {
  if (parameters.primitive_level.empty() || parameters.activity_level.empty()) {
    throw InvalidArgument("a level name is empty, expected the names of both label levels");
  }
  for (const HhmmPrimitiveParameters& p : parameters.primitives) {
    if (p.name.empty() || p.label.empty()) {
      throw InvalidArgument("a primitive has an empty name or label, expected non-empty names");
    }
  }
  if (auto problem = HhmmStructureProblem(parameters)) {
    throw InvalidArgument(
        problem->index
            ? fmt::format("{} {}: {}", problem->member, *problem->index, problem->message)
            : fmt::format("{}: {}", problem->member, problem->message));
  }
  // The emission's state count and every probability: the engine's own checks.
  Validate(HmmParameters{
      Eigen::VectorXd::Constant(parameters.num_production_states(),
                                1.0 / static_cast<double>(parameters.num_production_states())),
      Eigen::MatrixXd::Identity(parameters.num_production_states(),
                                parameters.num_production_states()),
      std::nullopt,
      parameters.emission,
      {}});
  MakeHhmm(parameters);
}

}  // namespace apprentice::models
