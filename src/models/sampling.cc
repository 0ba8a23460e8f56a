// SPDX-License-Identifier: Apache-2.0
#include "sampling.h"

#include <cmath>
#include <numbers>

namespace apprentice::models::internal {
namespace {

// Box-Muller: one standard normal from two uniforms (the sine half is not
// used, so every normal costs exactly two draws).
double StandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform01(rng), u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// x = mu + L z with z standard normal (D draws): a draw from N(mu, L L^T).
void DrawGaussian(std::mt19937_64& rng, const Eigen::Ref<const Eigen::RowVectorXd>& mean,
                  const Eigen::MatrixXd& cholesky, Eigen::Ref<Eigen::RowVectorXd> out) {
  Eigen::VectorXd z(mean.size());
  for (Eigen::Index d = 0; d < z.size(); ++d) z(d) = StandardNormal(rng);
  out = mean + (cholesky.triangularView<Eigen::Lower>() * z).transpose();
}

}  // namespace

double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

Eigen::Index Draw(std::mt19937_64& rng, const Eigen::Ref<const Eigen::VectorXd>& p) {
  const double r = Uniform01(rng);
  double c = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    c += p(i);
    if (r < c) return i;
  }
  return p.size();
}

Eigen::Index DrawIndex(std::mt19937_64& rng, const Eigen::Ref<const Eigen::VectorXd>& p) {
  Eigen::Index i = Draw(rng, p);
  if (i == p.size()) {
    do {
      i -= 1;
    } while (i > 0 && p(i) <= 0.0);
  }
  return i;
}

// gaussian-diag: one standard normal per dimension, x_d = mu_d + sigma_d z_d.
void DrawFrame(const GaussianDiagEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x) {
  for (Eigen::Index d = 0; d < x.size(); ++d) {
    const double z = StandardNormal(rng);
    x(d) = e.means()(state, d) + std::sqrt(e.variances()(state, d)) * z;
  }
}

// gmm-diag: the component by its weight, then as gaussian-diag.
void DrawFrame(const GaussianMixtureDiagEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x) {
  const Eigen::Index k = DrawIndex(rng, e.weights().row(state).transpose());
  const auto& means = e.means()[static_cast<size_t>(state)];
  const auto& variances = e.variances()[static_cast<size_t>(state)];
  for (Eigen::Index d = 0; d < x.size(); ++d) {
    const double z = StandardNormal(rng);
    x(d) = means(k, d) + std::sqrt(variances(k, d)) * z;
  }
}

void DrawFrame(const GaussianFullEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x) {
  DrawGaussian(rng, e.means().row(state), e.cholesky(state), x);
}

void DrawFrame(const GaussianMixtureFullEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x) {
  const Eigen::Index k = DrawIndex(rng, e.weights().row(state).transpose());
  // Component k of state i is component i*K + k of components().
  const Eigen::Index c = state * e.num_components() + k;
  DrawGaussian(rng, e.components().means().row(c), e.components().cholesky(c), x);
}

void DrawFrame(const CategoricalEmission& e, Eigen::Index state, std::mt19937_64& rng, FrameRow x) {
  x(0) = static_cast<double>(DrawIndex(rng, e.probabilities().row(state).transpose()));
}

void DrawFrame(const ProductCategoricalEmission& e, Eigen::Index state, std::mt19937_64& rng,
               FrameRow x) {
  for (Eigen::Index c = 0; c < x.size(); ++c) {
    x(c) = static_cast<double>(
        DrawIndex(rng, e.probabilities()[static_cast<size_t>(c)].row(state).transpose()));
  }
}

Eigen::Index FrameColumns(const GaussianDiagEmission& e) { return e.num_dimensions(); }
Eigen::Index FrameColumns(const GaussianMixtureDiagEmission& e) { return e.num_dimensions(); }
Eigen::Index FrameColumns(const GaussianFullEmission& e) { return e.num_dimensions(); }
Eigen::Index FrameColumns(const GaussianMixtureFullEmission& e) { return e.num_dimensions(); }
Eigen::Index FrameColumns(const CategoricalEmission&) { return 1; }
Eigen::Index FrameColumns(const ProductCategoricalEmission& e) { return e.num_channels(); }

}  // namespace apprentice::models::internal
