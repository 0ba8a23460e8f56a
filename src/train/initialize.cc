// SPDX-License-Identifier: Apache-2.0
#include "apprentice/train/initialize.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::train {
namespace {

// Uniform double in [0, 1) from the engine's raw bits, identical across
// standard libraries (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

bool Complete(const double* frame, Eigen::Index dims) {
  for (Eigen::Index d = 0; d < dims; ++d) {
    if (std::isnan(frame[d])) return false;
  }
  return true;
}

Eigen::Index Dimensions(std::span<const ConstFramesView> sequences) {
  if (sequences.empty()) throw InvalidArgument("no sequences, expected at least one");
  const Eigen::Index dims = sequences.front().cols();
  for (size_t k = 0; k < sequences.size(); ++k) {
    if (sequences[k].cols() != dims) {
      throw InvalidArgument(
          fmt::format("sequence {} has {} dimensions, expected {}", k, sequences[k].cols(), dims));
    }
  }
  return dims;
}

// Mean and variance (floored) per group from weighted sums.
models::GaussianDiagEmission FromSums(const Eigen::MatrixXd& count, const Eigen::MatrixXd& sum,
                                      const Eigen::MatrixXd& sum_squares, double floor) {
  Eigen::MatrixXd mean = sum.array() / count.array();
  Eigen::MatrixXd var = (sum_squares.array() / count.array() - mean.array().square()).max(floor);
  return models::GaussianDiagEmission(std::move(mean), std::move(var));
}

}  // namespace

models::StateChain ErgodicChain(Eigen::Index n, double stay) {
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  if (!(stay >= 0.0 && stay <= 1.0))
    throw InvalidArgument(fmt::format("stay probability {}, expected [0, 1]", stay));
  if (n == 1) return models::StateChain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1));
  Eigen::MatrixXd a = Eigen::MatrixXd::Constant(n, n, (1.0 - stay) / static_cast<double>(n - 1));
  a.diagonal().setConstant(stay);
  return models::StateChain(Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n)),
                            std::move(a));
}

models::StateChain LeftToRightChain(Eigen::Index n, int max_jump, double stay) {
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  if (max_jump < 1)
    throw InvalidArgument(fmt::format("maximum jump {}, expected at least 1", max_jump));
  if (!(stay > 0.0 && stay < 1.0))
    throw InvalidArgument(fmt::format("stay probability {}, expected (0, 1)", stay));
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index reach = std::min<Eigen::Index>(max_jump, n - 1 - i);
    if (reach == 0) {
      a(i, i) = 1.0;  // The last state is absorbing.
      continue;
    }
    a(i, i) = stay;
    for (Eigen::Index k = 1; k <= reach; ++k)
      a(i, i + k) = (1.0 - stay) / static_cast<double>(reach);
  }
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(n);
  initial(0) = 1.0;
  return models::StateChain(std::move(initial), std::move(a));
}

models::StateChain ConstrainChain(const models::StateChain& chain, const Eigen::MatrixXd& mask,
                                  std::span<const Eigen::Index> initial_states) {
  const Eigen::Index n = chain.num_states();
  Eigen::MatrixXd allowed = Eigen::MatrixXd::Ones(n, n);
  if (mask.size() > 0) {
    if (mask.rows() != n || mask.cols() != n) {
      throw InvalidArgument(fmt::format("transition mask is {}×{}, expected {}×{} (the states)",
                                        mask.rows(), mask.cols(), n, n));
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        if (mask(i, j) != 0.0 && mask(i, j) != 1.0) {
          throw InvalidArgument(
              fmt::format("transition mask ({}, {}) is {}, expected 0 or 1", i, j, mask(i, j)));
        }
      }
    }
    allowed = mask;
  }
  Eigen::MatrixXd a = chain.transitions().cwiseProduct(allowed);
  std::optional<Eigen::VectorXd> exit = chain.exit();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ends = exit ? (*exit)(i) : 0.0;
    double total = a.row(i).sum() + ends;
    if (!(total > 0.0)) {
      // Nothing of the old row survives: spread evenly over the allowed successors.
      const double count = allowed.row(i).sum();
      if (count == 0.0) {
        throw InvalidArgument(
            fmt::format("the transition mask leaves state {} no successor{}, expected at least one",
                        i, exit ? " and its exit probability is 0" : ""));
      }
      a.row(i) = allowed.row(i) / count;
      continue;
    }
    a.row(i) /= total;
    if (exit) (*exit)(i) = ends / total;
  }
  Eigen::VectorXd initial = chain.initial();
  if (!initial_states.empty()) {
    Eigen::VectorXd keep = Eigen::VectorXd::Zero(n);
    for (Eigen::Index s : initial_states) {
      if (s < 0 || s >= n) {
        throw InvalidArgument(fmt::format("initial state {}, expected a state in [0, {})", s, n));
      }
      keep(s) = 1.0;
    }
    initial = initial.cwiseProduct(keep);
    initial = initial.sum() > 0.0 ? Eigen::VectorXd(initial / initial.sum())
                                  : Eigen::VectorXd(keep / keep.sum());
  }
  return models::StateChain(std::move(initial), std::move(a), std::move(exit), chain.kernel());
}

models::GaussianDiagEmission UniformSegmentationGaussian(std::span<const ConstFramesView> sequences,
                                                         Eigen::Index n,
                                                         const EmissionInitOptions& options) {
  const Eigen::Index dims = Dimensions(sequences);
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  Eigen::MatrixXd count = Eigen::MatrixXd::Zero(n, dims), sum = count, sum_squares = count;
  for (const auto& x : sequences) {
    const Eigen::Index frames = x.rows();
    for (Eigen::Index t = 0; t < frames; ++t) {
      const Eigen::Index state = t * n / std::max<Eigen::Index>(frames, 1);  // Part t*n/T.
      for (Eigen::Index d = 0; d < dims; ++d) {
        const double v = x(t, d);
        if (std::isnan(v)) continue;
        count(state, d) += 1.0;
        sum(state, d) += v;
        sum_squares(state, d) += v * v;
      }
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (count.row(i).minCoeff() == 0.0) {
      throw InvalidArgument(
          fmt::format("state {} receives no observed value from uniform segmentation, expected "
                      "sequences of at least {} frames",
                      i, n));
    }
  }
  return FromSums(count, sum, sum_squares, options.variance_floor);
}

models::GaussianDiagEmission KMeansGaussian(std::span<const ConstFramesView> sequences,
                                            Eigen::Index n, const EmissionInitOptions& options) {
  const Eigen::Index dims = Dimensions(sequences);
  if (n < 1) throw InvalidArgument(fmt::format("{} states, expected at least 1", n));
  std::vector<const double*> frames;
  for (const auto& x : sequences) {
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (Complete(x.row(t).data(), dims)) frames.push_back(x.row(t).data());
    }
  }
  const auto m = static_cast<Eigen::Index>(frames.size());
  if (m < n)
    throw InvalidArgument(
        fmt::format("{} complete frames for {} states, expected at least as many", m, n));
  auto dist2 = [&](const double* a, const double* b) {
    double s = 0.0;
    for (Eigen::Index d = 0; d < dims; ++d) s += (a[d] - b[d]) * (a[d] - b[d]);
    return s;
  };
  // k-means++ seeding (Arthur & Vassilvitskii 2007): the next centre is a frame
  // drawn with probability proportional to its squared distance to the nearest centre.
  std::mt19937_64 rng(options.seed);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> centres(n, dims);
  std::vector<double> nearest(static_cast<size_t>(m), std::numeric_limits<double>::infinity());
  Eigen::Index first = static_cast<Eigen::Index>(Uniform01(rng) * static_cast<double>(m));
  centres.row(0) = Eigen::Map<const Eigen::RowVectorXd>(frames[static_cast<size_t>(first)], dims);
  for (Eigen::Index c = 1; c < n; ++c) {
    double total = 0.0;
    for (Eigen::Index f = 0; f < m; ++f) {
      auto& near = nearest[static_cast<size_t>(f)];
      near = std::min(near, dist2(frames[static_cast<size_t>(f)], centres.row(c - 1).data()));
      total += near;
    }
    Eigen::Index pick = m - 1;
    if (total > 0.0) {
      double r = Uniform01(rng) * total;
      for (Eigen::Index f = 0; f < m; ++f) {
        r -= nearest[static_cast<size_t>(f)];
        if (r < 0.0) {
          pick = f;
          break;
        }
      }
    } else {
      pick = static_cast<Eigen::Index>(Uniform01(rng) * static_cast<double>(m));
    }
    centres.row(c) = Eigen::Map<const Eigen::RowVectorXd>(frames[static_cast<size_t>(pick)], dims);
  }
  // Lloyd iterations; ties go to the lowest centre. An empty cluster keeps its centre.
  std::vector<Eigen::Index> assign(static_cast<size_t>(m), 0);
  for (int it = 0; it <= options.kmeans_iterations; ++it) {
    for (Eigen::Index f = 0; f < m; ++f) {
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index c = 0; c < n; ++c) {
        const double d = dist2(frames[static_cast<size_t>(f)], centres.row(c).data());
        if (d < best) {
          best = d;
          assign[static_cast<size_t>(f)] = c;
        }
      }
    }
    if (it == options.kmeans_iterations) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, dims);
    Eigen::VectorXd count = Eigen::VectorXd::Zero(n);
    for (Eigen::Index f = 0; f < m; ++f) {
      const Eigen::Index c = assign[static_cast<size_t>(f)];
      sum.row(c) += Eigen::Map<const Eigen::RowVectorXd>(frames[static_cast<size_t>(f)], dims);
      count(c) += 1.0;
    }
    for (Eigen::Index c = 0; c < n; ++c) {
      if (count(c) > 0.0) centres.row(c) = sum.row(c) / count(c);
    }
  }
  Eigen::MatrixXd count = Eigen::MatrixXd::Zero(n, dims), sum = count, sum_squares = count;
  for (Eigen::Index f = 0; f < m; ++f) {
    const Eigen::Index c = assign[static_cast<size_t>(f)];
    Eigen::Map<const Eigen::RowVectorXd> x(frames[static_cast<size_t>(f)], dims);
    count.row(c).array() += 1.0;
    sum.row(c) += x;
    sum_squares.row(c) += x.array().square().matrix();
  }
  // A cluster that ended empty (duplicate frames) takes its centre and the floor.
  for (Eigen::Index c = 0; c < n; ++c) {
    if (count(c, 0) == 0.0) {
      count.row(c).setOnes();
      sum.row(c) = centres.row(c);
      sum_squares.row(c) = centres.row(c).array().square().matrix();
    }
  }
  return FromSums(count, sum, sum_squares, options.variance_floor);
}

std::optional<Overflow> FindOverflow(std::span<const ConstFramesView> sequences) {
  std::vector<double> sum;
  for (size_t k = 0; k < sequences.size(); ++k) {
    const ConstFramesView& x = sequences[k];
    sum.resize(static_cast<size_t>(std::max<Eigen::Index>(x.cols(), 0)), 0.0);
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      for (Eigen::Index c = 0; c < x.cols(); ++c) {
        const double v = x(t, c);
        if (std::isnan(v)) continue;
        double& s = sum[static_cast<size_t>(c)];
        s += v * v;
        if (!(s <= kMaxSumOfSquares)) {
          return Overflow{.sequence = k, .frame = t, .channel = c, .value = v};
        }
      }
    }
  }
  return std::nullopt;
}

void CheckNoOverflow(std::span<const ConstFramesView> sequences) {
  if (const auto o = FindOverflow(sequences)) {
    throw InvalidArgument(fmt::format(
        "sequence {}, frame {}, channel {}: the sum of squares of the channel overflows at {} "
        "(expected values a Gaussian can be fitted to, |x| well below 1e153)",
        o->sequence, o->frame, o->channel, o->value));
  }
}

}  // namespace apprentice::train
