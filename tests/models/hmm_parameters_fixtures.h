// SPDX-License-Identifier: Apache-2.0
#pragma once

// Valid HMM parameter sets of every emission kind, a provenance, and a
// bit-exact comparison: shared by the tests of models/hmm_parameters,
// models/any_hmm and io/hmm_file.

#include <bit>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apprentice/core/provenance.h"
#include "apprentice/models/hmm_parameters.h"

namespace apprentice::models::fixtures {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v(i++) = x;
  return v;
}

inline Eigen::MatrixXd Mat(std::initializer_list<std::initializer_list<double>> rows) {
  const auto r = static_cast<Eigen::Index>(rows.size());
  const auto c = static_cast<Eigen::Index>(rows.begin()->size());
  Eigen::MatrixXd m(r, c);
  Eigen::Index i = 0;
  for (const auto& row : rows) {
    Eigen::Index j = 0;
    for (double x : row) m(i, j++) = x;
    ++i;
  }
  return m;
}

// Three states, four symbols, no exit. All probabilities are binary fractions,
// so every row sums to 1 exactly.
inline HmmParameters GoodCategorical() {
  HmmParameters h;
  h.initial = Vec({0.5, 0.25, 0.25});
  h.transitions = Mat({{0.5, 0.25, 0.25}, {0.125, 0.75, 0.125}, {0.0, 0.0, 1.0}});
  h.emission = CategoricalEmissionParameters{
      Mat({{0.25, 0.25, 0.25, 0.25}, {1.0, 0.0, 0.0, 0.0}, {0.0, 0.5, 0.0, 0.5}})};
  h.state_names = {"reach", "grasp", "lift"};
  return h;
}

// Three states, two dimensions, with exit probabilities: row i of
// [transitions | exit] sums to 1 (0.875 + 0.125, 0.75 + 0.25, 0.5 + 0.5).
inline HmmParameters GoodGaussianWithExit() {
  HmmParameters h;
  h.initial = Vec({1.0, 0.0, 0.0});
  h.transitions = Mat({{0.5, 0.375, 0.0}, {0.0, 0.5, 0.25}, {0.0, 0.0, 0.5}});
  h.exit = Vec({0.125, 0.25, 0.5});
  h.emission = GaussianDiagEmissionParameters{Mat({{0.0, -1.5}, {12.25, 3.0}, {-7.125, 0.0625}}),
                                              Mat({{1.0, 0.5}, {2.25, 0.125}, {4.0, 0.03125}})};
  return h;
}

// Values whose shortest decimal forms are long, plus the extremes of double:
// a writer that prints 15 or 17 significant digits carelessly, drops the sign
// of -0, or flushes subnormals would change them.
inline HmmParameters AwkwardGaussian() {
  HmmParameters h;
  const double third = 1.0 / 3.0;
  h.initial = Vec({third, third, 1.0 - 2.0 * third});
  h.transitions = Mat({{0.1, 0.2, 1.0 - 0.1 - 0.2}, {third, third, third}, {0.7, 0.2, 0.1}});
  h.emission = GaussianDiagEmissionParameters{
      Mat({{std::numbers::pi, -0.0, std::numeric_limits<double>::denorm_min()},
           {std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), 1e-300},
           {123456789.123456789, -2.0 / 3.0, 6.02214076e23}}),
      Mat({{std::numeric_limits<double>::min(), 1e308, std::numbers::e},
           {0.1, 1.0 / 7.0, 5e-324},
           {2.5e-17, 3.0, 1.0 + std::numeric_limits<double>::epsilon()}})};
  h.state_names = {"a", "b/c", "d~e \"quoted\""};
  return h;
}

// Two states without exit, for the emission kinds added after the first
// release. All values are binary fractions or short decimals.
inline HmmParameters TwoStates() {
  HmmParameters h;
  h.initial = Vec({0.75, 0.25});
  h.transitions = Mat({{0.5, 0.5}, {0.25, 0.75}});
  return h;
}

inline HmmParameters GoodGaussianFull() {
  HmmParameters h = TwoStates();
  h.emission = GaussianFullEmissionParameters{
      Mat({{0.0, 1.0}, {2.5, -1.0}}),
      {Mat({{1.0, 0.5}, {0.5, 2.0}}), Mat({{0.25, -0.125}, {-0.125, 0.5}})}};
  h.state_names = {"a", "b"};
  return h;
}

inline HmmParameters GoodGmmDiag() {
  HmmParameters h = TwoStates();
  h.emission = GaussianMixtureDiagEmissionParameters{
      Mat({{0.25, 0.75}, {0.5, 0.5}}),
      {Mat({{0.0, 0.0}, {1.0, 1.0}}), Mat({{2.0, 2.0}, {3.0, -3.0}})},
      {Mat({{1.0, 2.0}, {0.5, 0.25}}), Mat({{1.0, 1.0}, {2.0, 1e-6}})}};
  return h;
}

inline HmmParameters GoodGmmFull() {
  HmmParameters h = TwoStates();
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(2, 2);
  h.emission = GaussianMixtureFullEmissionParameters{
      Mat({{0.25, 0.75}, {1.0, 0.0}}),
      {Mat({{0.0, 0.0}, {1.0, 1.0}}), Mat({{2.0, 2.0}, {3.0, -3.0}})},
      {{Mat({{1.0, 0.5}, {0.5, 1.0}}), id}, {id, Mat({{2.0, -1.0}, {-1.0, 2.0}})}}};
  return h;
}

inline HmmParameters GoodProductCategorical() {
  HmmParameters h = TwoStates();
  h.emission = ProductCategoricalEmissionParameters{
      {Mat({{0.5, 0.5}, {0.25, 0.75}}), Mat({{1.0, 0.0, 0.0}, {0.25, 0.25, 0.5}})}};
  return h;
}

inline HmmParameters GoodClassifierPosterior() {
  HmmParameters h = TwoStates();
  h.emission = ClassifierPosteriorEmissionParameters{Mat({{0.75, 0.25}, {0.125, 0.875}}), true};
  return h;
}

// Three classes, the two states standing for classes 2 and 0 (class 1 has no
// state: a classifier may know more classes than the model uses).
inline HmmParameters GoodScaledPosterior() {
  HmmParameters h = TwoStates();
  h.emission = ScaledPosteriorEmissionParameters{{2, 0}, Vec({0.5, 0.25, 0.25}), 0.75, 0.0625};
  h.state_names = {"grasp", "lift"};
  return h;
}

inline std::vector<HmmParameters> NewKinds() {
  return {GoodGaussianFull(),        GoodGmmDiag(),        GoodGmmFull(), GoodProductCategorical(),
          GoodClassifierPosterior(), GoodScaledPosterior()};
}

inline Provenance TestProvenance() {
  Provenance p;
  p.apprentice_version = "0.1.0";
  p.git_commit = "0123456789ab";
  p.command_line = "apprentice train hmm --seed 18446744073709551615 \"my data/\"";
  p.seed = std::numeric_limits<uint64_t>::max();
  p.threads = 4;
  p.cpu = "Test CPU @ 3.00GHz";
  p.build_flags = "GNU 12.2.0 Debug -g";
  return p;
}

// Bit patterns, so that -0 != 0 and NaN payloads would count.
inline std::vector<uint64_t> Bits(const Eigen::MatrixXd& m) {
  std::vector<uint64_t> out;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out.push_back(std::bit_cast<uint64_t>(m(r, c)));
  }
  return out;
}

inline void Append(std::vector<uint64_t>& out, const Eigen::MatrixXd& m) {
  // The shape first, so that differently shaped matrices never compare equal.
  out.push_back(static_cast<uint64_t>(m.rows()));
  out.push_back(static_cast<uint64_t>(m.cols()));
  const std::vector<uint64_t> bits = Bits(m);
  out.insert(out.end(), bits.begin(), bits.end());
}
inline void Append(std::vector<uint64_t>& out, const std::vector<Eigen::MatrixXd>& list) {
  out.push_back(list.size());
  for (const auto& m : list) Append(out, m);
}

// Every number of an emission (and its flags), in a fixed order.
inline std::vector<uint64_t> EmissionBits(const EmissionParameters& emission) {
  std::vector<uint64_t> out;
  if (const auto* c = std::get_if<CategoricalEmissionParameters>(&emission)) {
    Append(out, c->probabilities);
  } else if (const auto* g = std::get_if<GaussianDiagEmissionParameters>(&emission)) {
    Append(out, g->means);
    Append(out, g->variances);
  } else if (const auto* f = std::get_if<GaussianFullEmissionParameters>(&emission)) {
    Append(out, f->means);
    Append(out, f->covariances);
  } else if (const auto* md = std::get_if<GaussianMixtureDiagEmissionParameters>(&emission)) {
    Append(out, md->weights);
    Append(out, md->means);
    Append(out, md->variances);
  } else if (const auto* mf = std::get_if<GaussianMixtureFullEmissionParameters>(&emission)) {
    Append(out, mf->weights);
    Append(out, mf->means);
    for (const auto& list : mf->covariances) Append(out, list);
  } else if (const auto* pc = std::get_if<ProductCategoricalEmissionParameters>(&emission)) {
    Append(out, pc->probabilities);
  } else if (const auto* cp = std::get_if<ClassifierPosteriorEmissionParameters>(&emission)) {
    Append(out, cp->confusion);
    out.push_back(cp->trainable ? 1 : 0);
  } else {
    const auto& sp = std::get<ScaledPosteriorEmissionParameters>(emission);
    out.push_back(sp.state_classes.size());
    for (const int k : sp.state_classes) out.push_back(static_cast<uint64_t>(k));
    Append(out, sp.priors);
    out.push_back(std::bit_cast<uint64_t>(sp.weight));
    out.push_back(std::bit_cast<uint64_t>(sp.floor));
  }
  return out;
}

inline void ExpectBitIdentical(const HmmParameters& a, const HmmParameters& b) {
  EXPECT_EQ(Bits(a.initial), Bits(b.initial));
  EXPECT_EQ(Bits(a.transitions), Bits(b.transitions));
  ASSERT_EQ(a.exit.has_value(), b.exit.has_value());
  if (a.exit) {
    EXPECT_EQ(Bits(*a.exit), Bits(*b.exit));
  }
  ASSERT_EQ(a.emission.index(), b.emission.index());
  EXPECT_EQ(EmissionBits(a.emission), EmissionBits(b.emission));
  EXPECT_EQ(a.state_names, b.state_names);
}

}  // namespace apprentice::models::fixtures
