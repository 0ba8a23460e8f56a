// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The member list of an "imitation" model file (docs/formats.md section
/// 6.4, docs/schemas/model-imitation.schema.json), declared once for io's
/// archive (io/archive.h), as models/hmm_description.h does for kind "hmm".
/// The archive is a template parameter, so this header needs nothing of io.
///
/// Members after the envelope: "label_key", "frames", "shift_start",
/// "rejection_rule", "reject_quantile", "modalities" (each: "name",
/// "pattern", "stream", "num_channels", "channels", "sigma_min",
/// "sigma_max") and "gestures" (each: "name", "demonstrations", "pca" (one
/// PCA per modality, signal/pca.h), "hmm" (the members of an "hmm" model
/// file with a gaussian-diag emission), "mean_scores" (frames x
/// dimensions), "start" (every modality's channels), "time_means" and
/// "time_variances" (one per state) and "thresholds" (each: "subset",
/// "log_likelihood", "margin")). Cross-member checks
/// (imitation::FindProblem) run last.

#include <optional>
#include <string>
#include <variant>

#include "apprentice/core/member_problem.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/models/hmm_description.h"
#include "apprentice/signal/pca.h"

namespace apprentice::imitation {

template <class A>
void Describe(A& a, Modality& m) {
  int n = static_cast<int>(m.channels.size());
  a.Text("name", m.name, {});
  a.Text("pattern", m.pattern, {});
  a.Text("stream", m.stream, {});
  a.Count("num_channels", n, 1, 1 << 20);
  a.Names("channels", m.channels, static_cast<size_t>(n), "channel");
  a.Check([&]() -> std::optional<MemberProblem> {
    if (!m.channels.empty()) return std::nullopt;
    return MemberProblem{"channels", {}, "expected the modality's channel names"};
  });
  a.Number("sigma_min", m.sigma_min, {.lo = 0, .lo_open = false, .text = "a finite number >= 0"});
  a.Number("sigma_max", m.sigma_max, {.lo = 0, .text = "a finite number > 0"});
}

template <class A>
void Describe(A& a, Threshold& t) {
  int subset = static_cast<int>(t.subset);
  a.Count("subset", subset, 1, (1 << kMaxModalities) - 1);
  t.subset = static_cast<Subset>(subset);
  a.Number("log_likelihood", t.log_likelihood, {});
  a.Number("margin", t.margin, {.lo = 0, .lo_open = false, .text = "a finite number >= 0"});
}

template <class A>
void Describe(A& a, GestureModel& g) {
  a.Text("name", g.name, {});
  a.Count("demonstrations", g.demonstrations, 1, 1 << 30);
  a.List("pca", g.pca);
  a.Object("hmm", g.hmm);
  a.Check([&]() -> std::optional<MemberProblem> {
    if (std::holds_alternative<models::GaussianDiagEmissionParameters>(g.hmm.emission)) {
      return std::nullopt;
    }
    return MemberProblem{
        "hmm",
        {},
        "expected a gaussian-diag emission, found " + models::EmissionTypeName(g.hmm.emission)};
  });
  const auto* e = std::get_if<models::GaussianDiagEmissionParameters>(&g.hmm.emission);
  a.Matrix("mean_scores", g.mean_scores,
           {.what = "mean scores",
            .cols = e == nullptr ? 0 : e->means.cols(),
            .min_rows = 2,
            .max_rows = 100000,
            .row_text = "frames"});
  a.Vector("start", g.start, {.what = "start"});
  a.Vector("time_means", g.time_means, {.what = "time means", .size = g.hmm.num_states()});
  a.Vector("time_variances", g.time_variances,
           {.what = "time variances", .size = g.hmm.num_states(), .positive = true});
  a.List("thresholds", g.thresholds);
}

/// The model's members after the envelope (see the file comment).
template <class A>
void Describe(A& a, ImitationModel& m) {
  int frames = static_cast<int>(m.frames);
  a.Text("label_key", m.label_key, {});
  a.Count("frames", frames, 2, 100000);
  m.frames = frames;
  a.Flag("shift_start", m.shift_start);
  a.Choice("rejection_rule", m.rule,
           {{"margin", RejectionRule::kMargin}, {"likelihood", RejectionRule::kLikelihood}});
  a.Number("reject_quantile", m.reject_quantile,
           {.lo = 0, .hi = 1, .lo_open = false, .text = "a number in [0, 1)"});
  a.List("modalities", m.modalities);
  a.List("gestures", m.gestures);
  a.Check([&] { return FindProblem(m); });
}

}  // namespace apprentice::imitation
