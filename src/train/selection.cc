// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/selection.h"

#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::train {

template <models::EmissionModel E>
models::Hmm<E> SupervisedEstimate(const models::Hmm<E>& shape,
                                  std::span<const typename E::Sequence> sequences,
                                  std::span<const std::span<const int32_t>> states,
                                  const SupervisedOptions& options) {
  if (sequences.size() != states.size()) {
    throw InvalidArgument(
        fmt::format("{} sequences and {} state paths, expected one path per sequence",
                    sequences.size(), states.size()));
  }
  if (sequences.empty()) throw InvalidArgument("no sequences, expected at least one");
  const Eigen::Index n = shape.num_states();
  Statistics<E> stats(shape);
  models::Posteriors onehot;
  for (size_t k = 0; k < sequences.size(); ++k) {
    const auto path = states[k];
    const Eigen::Index frames = E::SequenceLength(sequences[k]);
    if (static_cast<Eigen::Index>(path.size()) != frames || frames == 0) {
      throw InvalidArgument(
          fmt::format("sequence {} has {} frames and a state path of {}, expected equal and > 0", k,
                      frames, path.size()));
    }
    onehot.gamma.setZero(frames, n);
    onehot.expected_transitions.setZero(n, n);
    for (Eigen::Index t = 0; t < frames; ++t) {
      const int32_t s = path[static_cast<size_t>(t)];
      if (s < 0 || s >= n) {
        throw InvalidArgument(
            fmt::format("sequence {} frame {} has state {}, expected [0, {})", k, t, s, n));
      }
      onehot.gamma(t, s) = 1.0;
      if (t > 0) onehot.expected_transitions(path[static_cast<size_t>(t - 1)], s) += 1.0;
    }
    onehot.log_likelihood = 0.0;
    stats.Add(sequences[k], onehot);
  }
  stats.initial.array() += options.initial_pseudo_count;
  stats.transitions.array() += options.transition_pseudo_count;
  BaumWelchOptions m;
  m.emission = options.emission;
  return Maximization(shape, stats, m);
}

int64_t FreeParameters(const models::Hmm<models::GaussianDiagEmission>& hmm) {
  const auto& c = hmm.chain();
  const Eigen::Index n = hmm.num_states(), d = hmm.emission().num_dimensions();
  // Each row of the chain's distributions has (non-zero entries − 1) free values.
  auto free_in = [](const Eigen::Ref<const Eigen::VectorXd>& row) {
    const int64_t nonzero = (row.array() > 0.0).count();
    return nonzero > 0 ? nonzero - 1 : 0;
  };
  int64_t k = free_in(c.initial());
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::VectorXd row = c.transitions().row(i).transpose();
    if (c.exit()) {
      row.conservativeResize(n + 1);
      row(n) = (*c.exit())(i);
    }
    k += free_in(row);
  }
  return k + 2 * n * d;
}

double Bic(double log_likelihood, int64_t parameters, int64_t frames) {
  return -2.0 * log_likelihood +
         static_cast<double>(parameters) * std::log(static_cast<double>(frames));
}

double Aic(double log_likelihood, int64_t parameters) {
  return -2.0 * log_likelihood + 2.0 * static_cast<double>(parameters);
}

std::vector<SelectionRow> SelectStates(std::span<const ConstFramesView> sequences,
                                       Eigen::Index min_states, Eigen::Index max_states,
                                       const SelectionOptions& options) {
  if (min_states < 1 || max_states < min_states) {
    throw InvalidArgument(
        fmt::format("state range [{}, {}], expected 1 ≤ min ≤ max", min_states, max_states));
  }
  int64_t frames = 0;
  for (const auto& x : sequences) frames += x.rows();
  std::vector<SelectionRow> rows;
  for (Eigen::Index n = min_states; n <= max_states; ++n) {
    const bool ergodic = options.topology == Topology::kErgodic;
    models::Hmm<models::GaussianDiagEmission> start(
        ergodic ? ErgodicChain(n) : LeftToRightChain(n, options.max_jump),
        ergodic ? KMeansGaussian(sequences, n, options.init)
                : UniformSegmentationGaussian(sequences, n, options.init));
    BaumWelchResult<models::GaussianDiagEmission> fit =
        BaumWelch(start, sequences, options.training);
    // Score the returned model itself (the trace's last entry belongs to the
    // model before the last update unless training converged).
    const double ll = Expectation(fit.model, sequences).log_likelihood;
    SelectionRow row;
    row.states = n;
    row.log_likelihood = ll;
    row.parameters = FreeParameters(fit.model);
    row.bic = Bic(ll, row.parameters, frames);
    row.aic = Aic(ll, row.parameters);
    row.updates = fit.updates;
    row.converged = fit.converged;
    rows.push_back(row);
  }
  return rows;
}

template models::Hmm<models::GaussianDiagEmission> SupervisedEstimate<models::GaussianDiagEmission>(
    const models::Hmm<models::GaussianDiagEmission>&, std::span<const ConstFramesView>,
    std::span<const std::span<const int32_t>>, const SupervisedOptions&);
template models::Hmm<models::CategoricalEmission> SupervisedEstimate<models::CategoricalEmission>(
    const models::Hmm<models::CategoricalEmission>&, std::span<const std::span<const int32_t>>,
    std::span<const std::span<const int32_t>>, const SupervisedOptions&);

}  // namespace apprentice::train
