// SPDX-License-Identifier: Apache-2.0
#pragma once

// The draws shared by the samplers (online.cc Sample, hhmm.cc SampleHhmm):
// uniforms, inverse-CDF indices and one frame of an emission's state, each
// from std::mt19937_64 with our own arithmetic (identical with every standard
// library). The order of the draws is what makes a seed's output
// reproducible, so it must not change. Internal to src/models.

#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/emissions_discrete.h"
#include "apprentice/models/emissions_full.h"

namespace apprentice::models::internal {

/// A uniform draw in [0, 1) from the top 53 bits.
double Uniform01(std::mt19937_64& rng);
/// Index drawn from probabilities p (inverse CDF); `p.size()` means "the rest"
/// (an exit or an end: one minus the sum).
Eigen::Index Draw(std::mt19937_64& rng, const Eigen::Ref<const Eigen::VectorXd>& p);
/// The same for a vector with no "rest" (an initial state, a mixture
/// component, a symbol): a draw beyond the rounded total goes to the last
/// entry of positive probability, so an impossible index never comes out.
Eigen::Index DrawIndex(std::mt19937_64& rng, const Eigen::Ref<const Eigen::VectorXd>& p);

using FrameRow = FrameMatrix::RowXpr;

/// One frame of `state` into x (online.h's Sample documents the draws per emission).
void DrawFrame(const GaussianDiagEmission& e, Eigen::Index state, std::mt19937_64& rng, FrameRow x);
void DrawFrame(const GaussianMixtureDiagEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x);
void DrawFrame(const GaussianFullEmission& e, Eigen::Index state, std::mt19937_64& rng, FrameRow x);
void DrawFrame(const GaussianMixtureFullEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x);
void DrawFrame(const CategoricalEmission& e, Eigen::Index state, std::mt19937_64& rng, FrameRow x);
void DrawFrame(const ProductCategoricalEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x);

/// The number of values of one frame: dimensions, or 1 symbol, or one per channel.
Eigen::Index FrameColumns(const GaussianDiagEmission& e);
Eigen::Index FrameColumns(const GaussianMixtureDiagEmission& e);
Eigen::Index FrameColumns(const GaussianFullEmission& e);
Eigen::Index FrameColumns(const GaussianMixtureFullEmission& e);
Eigen::Index FrameColumns(const CategoricalEmission& e);
Eigen::Index FrameColumns(const ProductCategoricalEmission& e);

}  // namespace apprentice::models::internal
