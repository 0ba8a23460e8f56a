// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/selection.h"

#include <cmath>
#include <exception>
#include <optional>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/models/emissions_full.h"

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

int64_t ChainFreeParameters(const models::StateChain& c) {
  const Eigen::Index n = c.num_states();
  // Each row of the chain's distributions has (non-zero entries - 1) free values.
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
  return k;
}

int64_t EmissionFreeParameters(const models::CategoricalEmission& e) {
  return e.num_states() * (e.num_symbols() - 1);
}

int64_t EmissionFreeParameters(const models::GaussianDiagEmission& e) {
  return 2 * e.num_states() * e.num_dimensions();
}

namespace {
// Mean and symmetric covariance of one D-dimensional Gaussian.
int64_t FullGaussian(int64_t d) { return d + d * (d + 1) / 2; }
}  // namespace

int64_t EmissionFreeParameters(const models::GaussianFullEmission& e) {
  return e.num_states() * FullGaussian(e.num_dimensions());
}

int64_t EmissionFreeParameters(const models::GaussianMixtureFullEmission& e) {
  const int64_t k = e.num_components();
  return e.num_states() * (k - 1 + k * FullGaussian(e.num_dimensions()));
}

int64_t EmissionFreeParameters(const models::ProductCategoricalEmission& e) {
  int64_t per_state = 0;
  for (Eigen::Index c = 0; c < e.num_channels(); ++c) per_state += e.num_symbols(c) - 1;
  return e.num_states() * per_state;
}

int64_t EmissionFreeParameters(const models::ClassifierPosteriorEmission& e) {
  return e.trainable() ? e.num_states() * (e.num_classes() - 1) : 0;
}

int64_t EmissionFreeParameters(const models::ScaledPosteriorEmission&) { return 0; }

int64_t EmissionFreeParameters(const models::GaussianMixtureDiagEmission& e) {
  const int64_t k = e.num_components();
  return e.num_states() * (k - 1 + 2 * k * e.num_dimensions());
}

double Bic(double log_likelihood, int64_t parameters, int64_t frames) {
  return -2.0 * log_likelihood +
         static_cast<double>(parameters) * std::log(static_cast<double>(frames));
}

double Aic(double log_likelihood, int64_t parameters) {
  return -2.0 * log_likelihood + 2.0 * static_cast<double>(parameters);
}

size_t BestRow(std::span<const SelectionRow> rows, Criterion criterion) {
  if (rows.empty()) throw InvalidArgument("no selection rows, expected at least one");
  auto score = [criterion](const SelectionRow& r) {
    return criterion == Criterion::kBic ? r.bic : r.aic;
  };
  size_t best = 0;
  for (size_t k = 1; k < rows.size(); ++k) {
    if (score(rows[k]) < score(rows[best])) best = k;  // Strictly: ties keep fewer states.
  }
  return best;
}

template <models::EmissionModel E>
SelectionResult<E> SelectStates(std::span<const typename E::Sequence> sequences,
                                Eigen::Index min_states, Eigen::Index max_states,
                                const SelectionOptions& options) {
  if (min_states < 1 || max_states < min_states) {
    throw InvalidArgument(
        fmt::format("state range [{}, {}], expected 1 ≤ min ≤ max", min_states, max_states));
  }
  int64_t frames = 0;
  for (const auto& x : sequences) frames += E::SequenceLength(x);
  const int64_t counts = max_states - min_states + 1;
  std::vector<std::optional<RestartResult<E>>> fits(static_cast<size_t>(counts));
  // The fits report nothing themselves: their progress would interleave.
  RestartOptions fit_options = options.fit;
  Reporter* reporter = fit_options.training.reporter;
  fit_options.training.reporter = nullptr;
  // One state count per job, largest first (the slowest), so the dynamic
  // schedule balances; each fit is independent of the schedule. ParallelFor
  // would rethrow the error of the first job, the largest count: the errors
  // are kept by count instead, so the smallest failing count is reported.
  std::vector<std::exception_ptr> errors(static_cast<size_t>(counts));
  ParallelFor(
      counts, 0,
      [&](int64_t j) {
        const int64_t c = counts - 1 - j;
        try {
          fits[static_cast<size_t>(c)] = FitWithRestarts<E>(sequences, min_states + c, fit_options);
        } catch (...) {
          errors[static_cast<size_t>(c)] = std::current_exception();
        }
      },
      ProgressOf(reporter, "select", counts));
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  SelectionResult<E> result;
  for (int64_t c = 0; c < counts; ++c) {
    RestartResult<E>& fit = *fits[static_cast<size_t>(c)];
    SelectionRow row;
    row.states = min_states + c;
    row.log_likelihood = fit.log_likelihood;
    row.parameters = FreeParameters(fit.best.model);
    row.bic = Bic(row.log_likelihood, row.parameters, frames);
    row.aic = Aic(row.log_likelihood, row.parameters);
    row.updates = fit.best.updates;
    row.converged = fit.best.converged;
    row.best_restart = fit.best_restart;
    for (const auto& r : fit.restarts)
      row.restart_log_likelihoods.push_back(r.final_log_likelihood);
    result.rows.push_back(std::move(row));
    result.models.push_back(std::move(fit.best.model));
  }
  result.best = BestRow(result.rows, options.criterion);
  return result;
}

#define APPRENTICE_INSTANTIATE_SELECTION(E)                                               \
  template SelectionResult<E> SelectStates<E>(std::span<const E::Sequence>, Eigen::Index, \
                                              Eigen::Index, const SelectionOptions&);

APPRENTICE_INSTANTIATE_SELECTION(models::CategoricalEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::GaussianDiagEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::GaussianMixtureDiagEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::GaussianFullEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::GaussianMixtureFullEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::ProductCategoricalEmission)
APPRENTICE_INSTANTIATE_SELECTION(models::ClassifierPosteriorEmission)

template models::Hmm<models::GaussianDiagEmission> SupervisedEstimate<models::GaussianDiagEmission>(
    const models::Hmm<models::GaussianDiagEmission>&, std::span<const ConstFramesView>,
    std::span<const std::span<const int32_t>>, const SupervisedOptions&);
template models::Hmm<models::CategoricalEmission> SupervisedEstimate<models::CategoricalEmission>(
    const models::Hmm<models::CategoricalEmission>&, std::span<const std::span<const int32_t>>,
    std::span<const std::span<const int32_t>>, const SupervisedOptions&);

}  // namespace apprentice::train
