// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/hhmm_training.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/parallel.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"
#include "statistics_bytes.h"

namespace apprentice::train {
using models::LogLikelihoodMatrix;
namespace {

using models::HhmmCounts;
using models::HhmmStructure;

// Fixed chunking of the E-step: the reduction order depends on the data
// only, never on the number of threads (as in baum_welch.cc).
constexpr size_t kMaxEStepChunks = 64;

void CheckPseudoCount(double pseudo, const char* what = "transition") {
  if (!(pseudo >= 0.0) || !std::isfinite(pseudo)) {
    throw InvalidArgument(
        fmt::format("{} pseudo-count {}, expected a finite number >= 0", what, pseudo));
  }
}

// The label constraints of one sequence, after checking their lengths.
template <models::EmissionModel E>
models::HhmmLabels LabelsOf(const HhmmSequence<E>& s, bool use_labels) {
  const auto frames = static_cast<size_t>(E::SequenceLength(s.x));
  if (frames == 0) throw InvalidArgument("empty sequence");
  auto check = [frames](const std::vector<int32_t>& labels, const char* level) {
    if (!labels.empty() && labels.size() != frames) {
      throw InvalidArgument(fmt::format("{} {} labels, expected {} (one per frame) or none",
                                        labels.size(), level, frames));
    }
  };
  check(s.activities, "activity");
  check(s.primitives, "primitive");
  if (!use_labels) return {};
  return {s.activities, s.primitives};
}

// The new distribution over the entries of one row of [transitions | end]
// (or of an initial vector): counts + pseudo on the structural non-zeros of
// `old` (its zeros stay zero: masks, left-to-right chains, grammars), scaled
// to sum 1. A row without data (no counts on its non-zeros) keeps `old`.
// `end`/`end_counts` are null when the row has no end column.
template <class Row, class CountRow>
void Renormalise(Row&& row, double* end, const CountRow& counts, const double* end_counts,
                 double pseudo) {
  double data = 0.0;
  for (Eigen::Index j = 0; j < row.size(); ++j) {
    if (row(j) != 0.0) data += counts(j);
  }
  if (end != nullptr && *end != 0.0) data += *end_counts;
  if (!(data > 0.0)) return;
  double total = 0.0;
  for (Eigen::Index j = 0; j < row.size(); ++j) {
    row(j) = row(j) != 0.0 ? counts(j) + pseudo : 0.0;
    total += row(j);
  }
  if (end != nullptr) {
    *end = *end != 0.0 ? *end_counts + pseudo : 0.0;
    total += *end;
  }
  row /= total;
  if (end != nullptr) *end /= total;
}

// Rows of [a | end] from [counts | end_counts] (end may be absent).
void RenormaliseRows(Eigen::MatrixXd& a, Eigen::VectorXd* end, const Eigen::MatrixXd& counts,
                     const Eigen::VectorXd& end_counts, double pseudo) {
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    Renormalise(a.row(i), end != nullptr ? &(*end)(i) : nullptr, counts.row(i),
                end != nullptr ? &end_counts(i) : nullptr, pseudo);
  }
}

void RenormaliseVector(Eigen::VectorXd& v, const Eigen::VectorXd& counts, double pseudo) {
  Renormalise(v, nullptr, counts, nullptr, pseudo);
}

// The structure parameters that maximise the expected complete-data
// log-likelihood given the counts (seed 000 section 4.6; the HMM's eqs. 40a-c
// per level): each distribution is its counts normalised, a shared
// primitive's internal chain from its counts summed over all its parents
// (HhmmCounts holds one set per primitive: that sum is the tie).
HhmmStructure MaximizeStructure(const HhmmStructure& old, const HhmmCounts& c,
                                const HhmmUpdate& update, double pseudo,
                                std::optional<double> top_pseudo) {
  std::vector<models::HhmmPrimitive> primitives = old.primitives();
  std::vector<models::HhmmActivity> activities = old.activities();
  models::NetworkGrammar top = old.top();
  if (update.top) {
    const double p = top_pseudo.value_or(pseudo);
    RenormaliseVector(top.initial, c.top_initial, p);
    RenormaliseRows(top.transitions, top.end ? &*top.end : nullptr, c.top_transitions, c.top_end,
                    p);
  }
  if (update.activities) {
    for (size_t k = 0; k < activities.size(); ++k) {
      models::HhmmActivity& a = activities[k];
      RenormaliseVector(a.initial, c.activity_initial[k], pseudo);
      RenormaliseRows(a.transitions, &a.end, c.activity_transitions[k], c.activity_end[k], pseudo);
    }
  }
  if (update.primitives) {
    for (size_t p = 0; p < primitives.size(); ++p) {
      const models::StateChain& chain = primitives[p].chain;
      Eigen::VectorXd initial = chain.initial();
      Eigen::MatrixXd transitions = chain.transitions();
      Eigen::VectorXd exit = *chain.exit();  // HhmmStructure demands exits.
      RenormaliseVector(initial, c.primitive_initial[p], pseudo);
      RenormaliseRows(transitions, &exit, c.primitive_transitions[p], c.primitive_exit[p], pseudo);
      primitives[p].chain = models::StateChain(std::move(initial), std::move(transitions),
                                               std::move(exit), chain.kernel());
    }
  }
  return HhmmStructure(std::move(primitives), std::move(activities), std::move(top), old.options());
}

// The log-prior of one row (or initial vector) whose M-step is Renormalise
// with `pseudo`: pseudo * log(p) over exactly the entries Renormalise adds
// `pseudo` to, the structural non-zeros of the row and its end (a Dirichlet
// with parameters pseudo + 1 on those entries, without its constant; its
// mode is Renormalise's update). A row without data keeps its values, so its
// term stays as it was (a generalised M-step: the objective cannot fall).
template <class Row>
double RowLogPrior(const Row& row, const double* end, double pseudo) {
  if (pseudo == 0.0) return 0.0;  // Not 0 * log(0) for a zero row.
  double sum = 0.0;
  for (Eigen::Index j = 0; j < row.size(); ++j) {
    if (row(j) != 0.0) sum += std::log(row(j));
  }
  if (end != nullptr && *end != 0.0) sum += std::log(*end);
  return pseudo * sum;
}

double RowsLogPrior(const Eigen::MatrixXd& a, const Eigen::VectorXd* end, double pseudo) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    sum += RowLogPrior(a.row(i), end != nullptr ? &(*end)(i) : nullptr, pseudo);
  }
  return sum;
}

// The log-prior of the distributions MaximizeStructure re-estimates (the
// same groups, rows and pseudo-counts).
double StructureLogPrior(const HhmmStructure& s, const HhmmUpdate& update, double pseudo,
                         std::optional<double> top_pseudo) {
  double sum = 0.0;
  if (update.top) {
    const double p = top_pseudo.value_or(pseudo);
    const models::NetworkGrammar& top = s.top();
    sum += RowLogPrior(top.initial, nullptr, p);
    sum += RowsLogPrior(top.transitions, top.end ? &*top.end : nullptr, p);
  }
  if (update.activities) {
    for (const models::HhmmActivity& a : s.activities()) {
      sum += RowLogPrior(a.initial, nullptr, pseudo);
      sum += RowsLogPrior(a.transitions, &a.end, pseudo);
    }
  }
  if (update.primitives) {
    for (const models::HhmmPrimitive& p : s.primitives()) {
      sum += RowLogPrior(p.chain.initial(), nullptr, pseudo);
      sum += RowsLogPrior(p.chain.transitions(), &*p.chain.exit(), pseudo);
    }
  }
  return sum;
}

// pseudo * Sigma log(p) over every entry of a categorical table: the
// categorical kinds' Maximize adds the symbol pseudo-count to every entry
// (not only the non-zeros), so a zero entry gives -inf.
double TableLogPrior(const Eigen::MatrixXd& p, double pseudo) {
  if (pseudo == 0.0) return 0.0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    for (Eigen::Index m = 0; m < p.cols(); ++m) sum += std::log(p(i, m));
  return pseudo * sum;
}

// The log-prior of the emission's Maximize: the categorical kinds add
// EmissionTrainingOptions::pseudo_count to their symbol counts; the Gaussian
// kinds (and the fixed classifier emissions) have none.
template <models::EmissionModel E>
double EmissionLogPrior(const E& e, double pseudo) {
  if constexpr (std::is_same_v<E, models::CategoricalEmission>) {
    CheckPseudoCount(pseudo, "symbol");
    return TableLogPrior(e.probabilities(), pseudo);
  } else if constexpr (std::is_same_v<E, models::ProductCategoricalEmission>) {
    CheckPseudoCount(pseudo, "symbol");
    double sum = 0.0;
    for (const Eigen::MatrixXd& p : e.probabilities()) sum += TableLogPrior(p, pseudo);
    return sum;
  } else if constexpr (std::is_same_v<E, models::ClassifierPosteriorEmission>) {
    if (!e.trainable()) return 0.0;  // Maximize returns it unchanged.
    CheckPseudoCount(pseudo, "symbol");
    return TableLogPrior(e.confusion(), pseudo);
  } else {
    return 0.0;
  }
}

void ScaleCounts(HhmmCounts& c, double factor) {
  c.log_likelihood *= factor;
  c.top_initial *= factor;
  c.top_transitions *= factor;
  c.top_end *= factor;
  for (auto* group :
       {&c.activity_initial, &c.activity_end, &c.primitive_initial, &c.primitive_exit})
    for (Eigen::VectorXd& v : *group) v *= factor;
  for (auto* group : {&c.activity_transitions, &c.primitive_transitions})
    for (Eigen::MatrixXd& m : *group) m *= factor;
}

}  // namespace

template <models::EmissionModel E>
void HhmmStatistics<E>::Merge(const HhmmStatistics& other) {
  counts.Merge(other.counts);
  emission.Merge(other.emission);
}

template <models::EmissionModel E>
void HhmmStatistics<E>::Scale(double factor) {
  ScaleCounts(counts, factor);
  emission.Scale(factor);
}

namespace {

// The statistics of chunks [first, last) of `chunks` contiguous chunks of
// `sequences`, one parallel job per chunk, each its own statistics (merged in
// chunk order by the caller); an error names its sequence (ParallelFor
// rethrows the lowest chunk's). Each chunk reuses its buffers (emission
// log-likelihoods, posteriors, the recursion's workspace) across its
// sequences.
template <models::EmissionModel E>
std::vector<HhmmStatistics<E>> HhmmChunkStatistics(const models::Hhmm<E>& model,
                                                   std::span<const HhmmSequence<E>> sequences,
                                                   bool use_labels, size_t chunks, size_t first,
                                                   size_t last) {
  const size_t n = sequences.size();
  std::vector<std::optional<HhmmStatistics<E>>> parts(last - first);
  ParallelFor(static_cast<int64_t>(last - first), 0, [&](int64_t j) {
    const size_t c = first + static_cast<size_t>(j);
    HhmmStatistics<E> part(model);
    LogLikelihoodMatrix production, gamma;
    models::HhmmWorkspace workspace;
    const size_t end = (c + 1) * n / chunks;
    for (size_t k = c * n / chunks; k < end; ++k) {
      try {
        const HhmmSequence<E>& s = sequences[k];
        const models::HhmmLabels labels = LabelsOf(s, use_labels);
        model.emission().LogLikelihood(s.x, production);
        models::HhmmExpectation(model.structure(), production, labels, part.counts, gamma,
                                workspace);
        part.emission.Add(s.x, gamma);
      } catch (const Error& e) {
        throw InvalidArgument(fmt::format("sequence {}: {}", k, e.what()));
      }
    }
    parts[static_cast<size_t>(j)] = std::move(part);
  });
  std::vector<HhmmStatistics<E>> out;
  out.reserve(parts.size());
  for (auto& part : parts) out.push_back(std::move(*part));
  return out;
}

// Every array of the counts, in a fixed order (shapes from the structure,
// the same on every rank).
template <class Counts, class Visit>
void ForEachCountArray(Counts& c, Visit&& visit) {
  visit(c.top_initial);
  visit(c.top_transitions);
  visit(c.top_end);
  for (auto* group :
       {&c.activity_initial, &c.activity_end, &c.primitive_initial, &c.primitive_exit}) {
    for (auto& v : *group) visit(v);
  }
  for (auto* group : {&c.activity_transitions, &c.primitive_transitions}) {
    for (auto& m : *group) visit(m);
  }
}

template <models::EmissionModel E>
std::string PackStatistics(const HhmmStatistics<E>& s) {
  std::string out;
  PutArray(out, &s.counts.log_likelihood, 1);
  PutInt(out, s.counts.sequences);
  ForEachCountArray(s.counts, [&out](const auto& m) { PutArray(out, m.data(), m.size()); });
  // ForEachArray hands out writable pointers; packing only reads them.
  const_cast<typename E::Accumulator&>(s.emission)
      .ForEachArray([&out](const double* data, Eigen::Index size) { PutArray(out, data, size); });
  return out;
}

template <models::EmissionModel E>
void UnpackStatistics(std::string_view bytes, HhmmStatistics<E>& s) {
  StatisticsReader in(bytes);
  in.Array(&s.counts.log_likelihood, 1);
  s.counts.sequences = in.Int();
  ForEachCountArray(s.counts, [&in](auto& m) { in.Array(m.data(), m.size()); });
  s.emission.ForEachArray([&in](double* data, Eigen::Index size) { in.Array(data, size); });
  in.End();
}

}  // namespace

template <models::EmissionModel E>
HhmmStatistics<E> HhmmExpectationStep(const models::Hhmm<E>& model,
                                      std::span<const HhmmSequence<E>> sequences, bool use_labels,
                                      Communicator* communicator) {
  const size_t n = sequences.size();
  if (n == 0) throw InvalidArgument("no training sequences, expected at least one");
  const size_t chunks = std::min(n, kMaxEStepChunks);
  HhmmStatistics<E> total(model);
  if (communicator == nullptr || communicator->size() == 1) {
    for (const auto& part : HhmmChunkStatistics(model, sequences, use_labels, chunks, 0, chunks)) {
      total.Merge(part);
    }
    return total;
  }
  HhmmStatistics<E> part(model);
  GatherChunks(
      *communicator, chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packed;
        for (const auto& c :
             HhmmChunkStatistics(model, sequences, use_labels, chunks, first, last)) {
          packed.push_back(PackStatistics(c));
        }
        return packed;
      },
      [&](std::string_view bytes) {
        UnpackStatistics(bytes, part);
        total.Merge(part);
      });
  return total;
}

template <models::EmissionModel E>
models::Hhmm<E> HhmmMaximizationStep(const models::Hhmm<E>& model, const HhmmStatistics<E>& stats,
                                     const HhmmUpdate& update, double transition_pseudo_count,
                                     const models::EmissionTrainingOptions& emission,
                                     std::optional<double> top_pseudo_count) {
  CheckPseudoCount(transition_pseudo_count);
  if (top_pseudo_count) CheckPseudoCount(*top_pseudo_count);
  HhmmStructure structure = MaximizeStructure(model.structure(), stats.counts, update,
                                              transition_pseudo_count, top_pseudo_count);
  E e = update.emission ? model.emission().Maximize(stats.emission, emission) : model.emission();
  return models::Hhmm<E>(std::move(structure), std::move(e));
}

template <models::EmissionModel E>
double HhmmLogPrior(const models::Hhmm<E>& model, const HhmmUpdate& update,
                    double transition_pseudo_count, const models::EmissionTrainingOptions& emission,
                    std::optional<double> top_pseudo_count) {
  CheckPseudoCount(transition_pseudo_count);
  if (top_pseudo_count) CheckPseudoCount(*top_pseudo_count);
  double sum =
      StructureLogPrior(model.structure(), update, transition_pseudo_count, top_pseudo_count);
  if (update.emission) sum += EmissionLogPrior(model.emission(), emission.pseudo_count);
  return sum;
}

template <models::EmissionModel E>
HhmmEmResult<E> HhmmEm(const models::Hhmm<E>& start, std::span<const HhmmSequence<E>> sequences,
                       const HhmmEmOptions& options) {
  if (options.max_iterations < 0) {
    throw InvalidArgument(fmt::format("max_iterations {}, expected >= 0", options.max_iterations));
  }
  if (std::isnan(options.tolerance)) {
    throw InvalidArgument("tolerance is NaN, expected a number (negative = never stop early)");
  }
  CheckPseudoCount(options.transition_pseudo_count);
  HhmmEmResult<E> result{start, {}, {}, 0, false};
  for (int it = 0; it < options.max_iterations; ++it) {
    const HhmmStatistics<E> stats =
        HhmmExpectationStep(result.model, sequences, options.use_labels, options.communicator);
    const double ll = stats.counts.log_likelihood;
    // The pseudo-counts make the M-step a MAP step: it never lowers
    // log p(x) + log p(theta), but may lower log p(x) alone, so the stop rule
    // watches the objective (with zero pseudo-counts the same number).
    const double objective =
        ll + HhmmLogPrior(result.model, options.update, options.transition_pseudo_count,
                          options.emission, options.top_pseudo_count);
    const bool stalled = !result.objectives.empty() && objective - result.objectives.back() <
                                                           options.tolerance * std::abs(objective);
    result.log_likelihoods.push_back(ll);
    result.objectives.push_back(objective);
    if (stalled) {
      result.converged = true;
      break;
    }
    result.model =
        HhmmMaximizationStep(result.model, stats, options.update, options.transition_pseudo_count,
                             options.emission, options.top_pseudo_count);
    result.updates += 1;
    ProgressTo(options.reporter, "hhmm-em", it + 1, options.max_iterations);
  }
  return result;
}

// ------------------------------------------------------------------ online EM

template <models::EmissionModel E>
HhmmOnlineEm<E>::HhmmOnlineEm(models::Hhmm<E> start, HhmmOnlineEmOptions options)
    : start_(std::make_shared<const models::Hhmm<E>>(start)),
      model_(std::move(start)),
      options_(std::move(options)) {
  if (!(options_.decay > 0.5 && options_.decay <= 1.0)) {
    throw InvalidArgument(fmt::format(
        "online EM decay {}, expected 0.5 < decay <= 1 (Robbins-Monro)", options_.decay));
  }
  if (!(options_.offset >= 0.0) || !std::isfinite(options_.offset)) {
    throw InvalidArgument(
        fmt::format("online EM offset {}, expected a finite number >= 0", options_.offset));
  }
  if (!(options_.prior_weight > 0.0) || !std::isfinite(options_.prior_weight)) {
    throw InvalidArgument(fmt::format("online EM prior weight {}, expected a finite number > 0",
                                      options_.prior_weight));
  }
  CheckPseudoCount(options_.transition_pseudo_count);
}

template <models::EmissionModel E>
const models::Hhmm<E>& HhmmOnlineEm<E>::Update(const HhmmSequence<E>& sequence) {
  const double eta = next_step();
  HhmmStatistics<E> fresh = HhmmExpectationStep(
      model_, std::span<const HhmmSequence<E>>(&sequence, 1), options_.use_labels);
  // The running statistics are kept on accumulators of the start model's
  // emission (which lives as long as this object); Merge carries other
  // models' statistics over (the full-covariance ones re-centred).
  HhmmStatistics<E> next(*start_);
  if (statistics_) {
    next.Merge(*statistics_);
  } else {
    // s_0: the start model's E-step on the first sequence, as prior_weight
    // sequences (docs/hmm.md, "HHMM training", explains the choice).
    next.Merge(fresh);
    next.Scale(options_.prior_weight);
  }
  next.Scale(1.0 - eta);
  fresh.Scale(eta);
  next.Merge(fresh);
  models::Hhmm<E> model =
      HhmmMaximizationStep(model_, next, options_.update, options_.transition_pseudo_count,
                           options_.emission, options_.top_pseudo_count);
  // Nothing below throws: the state changes only on success.
  model_ = std::move(model);
  statistics_ = std::move(next);
  updates_ += 1;
  return model_;
}

template <models::EmissionModel E>
const models::Hhmm<E>& HhmmOnlineEm<E>::model() const {
  return model_;
}

template <models::EmissionModel E>
int64_t HhmmOnlineEm<E>::updates() const {
  return updates_;
}

template <models::EmissionModel E>
double HhmmOnlineEm<E>::next_step() const {
  // eta_n = (n + offset)^(-decay) for the n-th sequence, n = 1, 2, ...
  return std::pow(static_cast<double>(updates_ + 1) + options_.offset, -options_.decay);
}

template <models::EmissionModel E>
const std::optional<HhmmStatistics<E>>& HhmmOnlineEm<E>::statistics() const {
  return statistics_;
}

// ------------------------------------------------------ supervised estimation

namespace {

// One frame's place in the model, from its two labels.
struct LabelledFrame {
  int32_t activity = 0;
  int32_t slot = 0;
  int32_t primitive = 0;
  int32_t state = 0;  // Production state within the primitive.
};

// Resolves the (activity, primitive) labels of every frame to a slot: the
// first slot of the activity naming the primitive. A frame labelled at one
// level only is completed when that names a free primitive (an activity of
// one slot named as its primitive: APPRH, RETRT).
std::vector<LabelledFrame> ResolveFrames(const HhmmStructure& structure,
                                         std::span<const int32_t> activities,
                                         std::span<const int32_t> primitives, size_t frames) {
  const auto& acts = structure.activities();
  const auto num_activities = static_cast<int32_t>(structure.num_activities());
  const auto num_primitives = static_cast<int32_t>(structure.num_primitives());
  if (activities.size() != frames || primitives.size() != frames) {
    throw InvalidArgument(
        fmt::format("{} activity and {} primitive labels, expected {} of each (one per frame)",
                    activities.size(), primitives.size(), frames));
  }
  std::vector<LabelledFrame> out(frames);
  for (size_t t = 0; t < frames; ++t) {
    int32_t k = activities[t], p = primitives[t];
    if (k < kUnlabelled || k >= num_activities || p < kUnlabelled || p >= num_primitives) {
      throw InvalidArgument(
          fmt::format("frame {}: labels ({}, {}), expected activity ids in [0, {}) and primitive "
                      "ids in [0, {})",
                      t, k, p, num_activities, num_primitives));
    }
    if (k == kUnlabelled && p != kUnlabelled) {
      for (int32_t a = 0; a < num_activities; ++a) {
        if (structure.is_free_primitive(a) && acts[static_cast<size_t>(a)].slots[0] == p) k = a;
      }
    } else if (p == kUnlabelled && k != kUnlabelled && structure.is_free_primitive(k)) {
      p = acts[static_cast<size_t>(k)].slots[0];
    }
    if (k == kUnlabelled || p == kUnlabelled) {
      throw InvalidArgument(
          fmt::format("frame {} is unlabelled, expected an activity and a primitive label", t));
    }
    const std::vector<int32_t>& slots = acts[static_cast<size_t>(k)].slots;
    const auto found = std::find(slots.begin(), slots.end(), p);
    if (found == slots.end()) {
      throw InvalidArgument(fmt::format(
          "frame {}: primitive '{}' in activity '{}', which has no slot for it", t,
          structure.primitive_vocabulary().Name(p), structure.activity_vocabulary().Name(k)));
    }
    out[t] = {k, static_cast<int32_t>(found - slots.begin()), p, 0};
  }
  // Production states: a run of one slot is one instance of its primitive
  // (a single-state primitive: one instance per frame, eq. 5). A primitive of
  // Q > 1 states has latent internal states: its run of L frames is cut into Q
  // equal parts in order, the flat start of a left-to-right sub-chain.
  for (size_t begin = 0; begin < frames;) {
    size_t end = begin + 1;
    while (end < frames && out[end].activity == out[begin].activity &&
           out[end].slot == out[begin].slot)
      ++end;
    const auto states = static_cast<size_t>(
        structure.primitives()[static_cast<size_t>(out[begin].primitive)].chain.num_states());
    const size_t length = end - begin;
    for (size_t i = 0; i < length; ++i)
      out[begin + i].state = static_cast<int32_t>(length >= states ? i * states / length : i);
    begin = end;
  }
  return out;
}

// Adds one count of a structure event; the labels must not contradict the
// structure (`allowed` is the event's probability in it).
void CountEvent(double& count, double allowed, size_t frame, const std::string& what) {
  if (allowed == 0.0) {
    throw InvalidArgument(
        fmt::format("frame {}: {}, which the structure forbids (probability 0)", frame, what));
  }
  count += 1.0;
}

// Adds a primitive-internal count where the structure allows it: the
// internal states of a labelled run are a heuristic cut, not data.
void CountInternal(double& count, double allowed) {
  if (allowed != 0.0) count += 1.0;
}

// The counts of the label runs of one sequence (the complete-data
// statistics that HhmmExpectation gives in expectation).
void CountLabelRuns(const HhmmStructure& structure, const std::vector<LabelledFrame>& f,
                    HhmmCounts& c) {
  const auto& acts = structure.activities();
  const auto& prims = structure.primitives();
  const models::NetworkGrammar& top = structure.top();
  auto activity_name = [&](int32_t k) { return structure.activity_vocabulary().Name(k); };
  auto slot_name = [&](const LabelledFrame& x) {
    return fmt::format("slot {} ('{}') of '{}'", x.slot,
                       structure.primitive_vocabulary().Name(x.primitive),
                       activity_name(x.activity));
  };
  auto enter_primitive = [&](const LabelledFrame& x) {
    CountInternal(c.primitive_initial[static_cast<size_t>(x.primitive)](x.state),
                  prims[static_cast<size_t>(x.primitive)].chain.initial()(x.state));
  };
  auto exit_primitive = [&](const LabelledFrame& x) {
    CountInternal(c.primitive_exit[static_cast<size_t>(x.primitive)](x.state),
                  (*prims[static_cast<size_t>(x.primitive)].chain.exit())(x.state));
  };
  auto enter_activity = [&](const LabelledFrame& x, size_t t) {
    const auto k = static_cast<size_t>(x.activity);
    CountEvent(c.activity_initial[k](x.slot), acts[k].initial(x.slot), t,
               "the activity starts in " + slot_name(x));
    enter_primitive(x);
  };
  auto end_activity = [&](const LabelledFrame& x, size_t t) {
    const auto k = static_cast<size_t>(x.activity);
    exit_primitive(x);
    CountEvent(c.activity_end[k](x.slot), acts[k].end(x.slot), t,
               "the activity ends after " + slot_name(x));
  };
  CountEvent(c.top_initial(f[0].activity), top.initial(f[0].activity), 0,
             fmt::format("the sequence starts with '{}'", activity_name(f[0].activity)));
  enter_activity(f[0], 0);
  for (size_t t = 1; t < f.size(); ++t) {
    const LabelledFrame& a = f[t - 1];
    const LabelledFrame& b = f[t];
    if (a.activity != b.activity) {
      end_activity(a, t);
      CountEvent(c.top_transitions(a.activity, b.activity), top.transitions(a.activity, b.activity),
                 t,
                 fmt::format("'{}' -> '{}'", activity_name(a.activity), activity_name(b.activity)));
      enter_activity(b, t);
      continue;
    }
    const Eigen::MatrixXd& within = prims[static_cast<size_t>(a.primitive)].chain.transitions();
    const bool same_instance = a.slot == b.slot && within.rows() > 1;
    if (same_instance) {
      CountInternal(c.primitive_transitions[static_cast<size_t>(a.primitive)](a.state, b.state),
                    within(a.state, b.state));
      continue;
    }
    exit_primitive(a);
    const auto k = static_cast<size_t>(a.activity);
    CountEvent(c.activity_transitions[k](a.slot, b.slot), acts[k].transitions(a.slot, b.slot), t,
               slot_name(a) + " -> " + slot_name(b));
    enter_primitive(b);
  }
  // A sequence ends every level only when the top level has end
  // probabilities; without them it is a cut-off stream, whose last instances
  // have not ended.
  if (top.end) {
    const LabelledFrame& last = f.back();
    end_activity(last, f.size());
    CountEvent(c.top_end(last.activity), (*top.end)(last.activity), f.size(),
               fmt::format("the sequence ends after '{}'", activity_name(last.activity)));
  }
}

// The label statistics of one chunk: the counts of its label runs, the
// emission statistics of its labelled frames and its frames per primitive.
template <models::EmissionModel E>
struct LabelChunk {
  explicit LabelChunk(const models::Hhmm<E>& start)
      : stats(start), frames_of(static_cast<size_t>(start.structure().num_primitives()), 0) {}
  HhmmStatistics<E> stats;
  std::vector<int64_t> frames_of;
};

// The chunk of `sequences`, the first of them sequence `first` of all (for errors).
template <models::EmissionModel E>
LabelChunk<E> LabelChunkOf(const models::Hhmm<E>& start, std::span<const HhmmSequence<E>> sequences,
                           size_t first) {
  const HhmmStructure& structure = start.structure();
  LabelChunk<E> out(start);
  for (size_t n = 0; n < sequences.size(); ++n) {
    const HhmmSequence<E>& s = sequences[n];
    try {
      const auto frames = static_cast<size_t>(E::SequenceLength(s.x));
      if (frames == 0) throw InvalidArgument("empty sequence");
      const std::vector<LabelledFrame> f =
          ResolveFrames(structure, s.activities, s.primitives, frames);
      CountLabelRuns(structure, f, out.stats.counts);
      // The emission's statistics from one-hot posteriors of the labelled
      // frames: a shared primitive's frames pool into its one set.
      LogLikelihoodMatrix gamma = LogLikelihoodMatrix::Zero(static_cast<Eigen::Index>(frames),
                                                            structure.num_production_states());
      for (size_t t = 0; t < frames; ++t) {
        gamma(static_cast<Eigen::Index>(t),
              structure.production_offset(f[t].primitive) + f[t].state) = 1.0;
        out.frames_of[static_cast<size_t>(f[t].primitive)] += 1;
      }
      out.stats.emission.Add(s.x, gamma);
      out.stats.counts.sequences += 1;
    } catch (const Error& e) {
      throw InvalidArgument(fmt::format("sequence {}: {}", first + n, e.what()));
    }
  }
  return out;
}

template <models::EmissionModel E>
std::string PackLabelChunk(const LabelChunk<E>& c) {
  std::string out;
  for (int64_t f : c.frames_of) PutInt(out, f);
  return out + PackStatistics(c.stats);
}

template <models::EmissionModel E>
void UnpackLabelChunk(std::string_view bytes, LabelChunk<E>& c) {
  StatisticsReader in(bytes);
  for (int64_t& f : c.frames_of) f = in.Int();
  UnpackStatistics(bytes.substr(c.frames_of.size() * sizeof(int64_t)), c.stats);
}

}  // namespace

template <models::EmissionModel E>
models::Hhmm<E> EstimateHhmmFromLabels(const models::HhmmStructure& structure,
                                       std::span<const HhmmSequence<E>> sequences,
                                       const E& emission_start,
                                       const models::EmissionTrainingOptions& emission,
                                       double transition_pseudo_count,
                                       std::optional<double> top_pseudo_count) {
  return EstimateHhmmFromLabels(structure, sequences, HhmmLabelChunks{.ends = {sequences.size()}},
                                emission_start,
                                {.emission = emission,
                                 .transition_pseudo_count = transition_pseudo_count,
                                 .top_pseudo_count = top_pseudo_count});
}

template <models::EmissionModel E>
models::Hhmm<E> EstimateHhmmFromLabels(const models::HhmmStructure& structure,
                                       std::span<const HhmmSequence<E>> sequences,
                                       const HhmmLabelChunks& chunks, const E& emission_start,
                                       const HhmmLabelEstimateOptions& options) {
  CheckPseudoCount(options.transition_pseudo_count);
  if (options.top_pseudo_count) CheckPseudoCount(*options.top_pseudo_count);
  Communicator* communicator = options.communicator;
  // Shapes first: the emission must cover the production states.
  const models::Hhmm<E> start(structure, emission_start);
  LocalCommunicator local;
  Communicator& comm = communicator != nullptr ? *communicator : local;
  const auto p = static_cast<size_t>(comm.size());
  const auto r = static_cast<size_t>(comm.rank());
  APPRENTICE_DEMAND(chunks.chunks >= 1 && chunks.first_chunk == r * chunks.chunks / p &&
                    chunks.first_chunk + chunks.ends.size() == (r + 1) * chunks.chunks / p &&
                    (chunks.ends.empty() || chunks.ends.back() == sequences.size()));
  // The first chunk is the total, the others merged into it in chunk order
  // (one chunk: the one running sum of the sequences, as ever).
  LabelChunk<E> total(start), part(start);
  bool first = true;
  GatherChunks(
      comm, chunks.chunks,
      [&](size_t, size_t) {
        std::vector<std::string> packed;
        size_t begin = 0;
        for (size_t end : chunks.ends) {
          packed.push_back(PackLabelChunk(LabelChunkOf(start, sequences.subspan(begin, end - begin),
                                                       chunks.first_sequence + begin)));
          begin = end;
        }
        return packed;
      },
      [&](std::string_view bytes) {
        UnpackLabelChunk(bytes, first ? total : part);
        if (!first) {
          total.stats.Merge(part.stats);
          for (size_t q = 0; q < total.frames_of.size(); ++q)
            total.frames_of[q] += part.frames_of[q];
        }
        first = false;
      });
  if (total.stats.counts.sequences == 0) {
    throw InvalidArgument("no training sequences, expected at least one");
  }
  // Every primitive needs frames (else its emission would silently stay the
  // start's).
  for (Eigen::Index q = 0; q < structure.num_primitives(); ++q) {
    if (total.frames_of[static_cast<size_t>(q)] == 0) {
      throw InvalidArgument(
          fmt::format("primitive '{}' has no labelled frames, expected some",
                      structure.primitive_vocabulary().Name(static_cast<int32_t>(q))));
    }
  }
  HhmmStructure estimated =
      MaximizeStructure(structure, total.stats.counts, HhmmUpdate{},
                        options.transition_pseudo_count, options.top_pseudo_count);
  return models::Hhmm<E>(std::move(estimated),
                         start.emission().Maximize(total.stats.emission, options.emission));
}

// Explicit instantiations for the emissions the library ships.
#define APPRENTICE_INSTANTIATE_HHMM_TRAINING(E)                                                   \
  template struct HhmmStatistics<E>;                                                              \
  template HhmmStatistics<E> HhmmExpectationStep<E>(                                              \
      const models::Hhmm<E>&, std::span<const HhmmSequence<E>>, bool, Communicator*);             \
  template models::Hhmm<E> HhmmMaximizationStep<E>(                                               \
      const models::Hhmm<E>&, const HhmmStatistics<E>&, const HhmmUpdate&, double,                \
      const models::EmissionTrainingOptions&, std::optional<double>);                             \
  template double HhmmLogPrior<E>(const models::Hhmm<E>&, const HhmmUpdate&, double,              \
                                  const models::EmissionTrainingOptions&, std::optional<double>); \
  template HhmmEmResult<E> HhmmEm<E>(const models::Hhmm<E>&, std::span<const HhmmSequence<E>>,    \
                                     const HhmmEmOptions&);                                       \
  template class HhmmOnlineEm<E>;                                                                 \
  template models::Hhmm<E> EstimateHhmmFromLabels<E>(                                             \
      const models::HhmmStructure&, std::span<const HhmmSequence<E>>, const E&,                   \
      const models::EmissionTrainingOptions&, double, std::optional<double>);                     \
  template models::Hhmm<E> EstimateHhmmFromLabels<E>(                                             \
      const models::HhmmStructure&, std::span<const HhmmSequence<E>>, const HhmmLabelChunks&,     \
      const E&, const HhmmLabelEstimateOptions&);

APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::CategoricalEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::GaussianDiagEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::GaussianMixtureDiagEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::GaussianFullEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::GaussianMixtureFullEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::ProductCategoricalEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::ClassifierPosteriorEmission)
APPRENTICE_INSTANTIATE_HHMM_TRAINING(models::ScaledPosteriorEmission)

}  // namespace apprentice::train
