// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/pca.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "apprentice/core/chunk_exchange.h"
#include "apprentice/core/error.h"
#include "window.h"

namespace apprentice::signal {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kOrthonormalTolerance = 1e-8;
constexpr double kRatioSumTolerance = 1e-9;

using Problem = MemberProblem;

std::optional<Problem> Check(const Pca& p) {
  const Eigen::Index d = p.mean.size(), k = p.components.rows();
  if (d < 1) return Problem{"mean", {}, "expected at least 1 channel, found 0"};
  for (Eigen::Index c = 0; c < d; ++c) {
    if (!std::isfinite(p.mean(c))) {
      return Problem{"mean", c, fmt::format("expected a finite number, found {}", p.mean(c))};
    }
  }
  if (k < 1 || k > d || p.components.cols() != d) {
    return Problem{"components",
                   {},
                   fmt::format("expected 1 to {} rows of {} numbers, found {} × {}", d, d, k,
                               p.components.cols())};
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    for (Eigen::Index c = 0; c < d; ++c) {
      if (!std::isfinite(p.components(i, c))) {
        return Problem{
            "components", i,
            fmt::format("expected finite numbers, found {} in column {}", p.components(i, c), c)};
      }
    }
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) {
      const double dot = p.components.row(i).dot(p.components.row(j));
      const double target = i == j ? 1.0 : 0.0;
      if (!(std::abs(dot - target) <= kOrthonormalTolerance)) {
        return Problem{"components", i,
                       i == j ? fmt::format("expected a unit row (within {}), found a norm² {}",
                                            kOrthonormalTolerance, dot)
                              : fmt::format("expected rows orthonormal within {}, found a dot "
                                            "product {} with row {}",
                                            kOrthonormalTolerance, dot, j)};
      }
    }
  }
  if (p.explained_variance.size() != k) {
    return Problem{"explained_variance",
                   {},
                   fmt::format("expected {} values (one per component), found {}", k,
                               p.explained_variance.size())};
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    const double v = p.explained_variance(i);
    if (!(std::isfinite(v) && v >= 0)) {
      return Problem{"explained_variance", i,
                     fmt::format("expected a finite number ≥ 0, found {}", v)};
    }
    if (i > 0 && v > p.explained_variance(i - 1)) {
      return Problem{"explained_variance", i,
                     fmt::format("expected at most the previous component's {}, found {}",
                                 p.explained_variance(i - 1), v)};
    }
  }
  if (p.explained_variance_ratio.size() != k) {
    return Problem{"explained_variance_ratio",
                   {},
                   fmt::format("expected {} values (one per component), found {}", k,
                               p.explained_variance_ratio.size())};
  }
  double sum = 0.0;
  for (Eigen::Index i = 0; i < k; ++i) {
    const double r = p.explained_variance_ratio(i);
    if (!(r >= 0 && r <= 1)) {
      return Problem{"explained_variance_ratio", i,
                     fmt::format("expected a number in [0, 1], found {}", r)};
    }
    sum += r;
  }
  if (!(sum <= 1.0 + kRatioSumTolerance)) {
    return Problem{"explained_variance_ratio",
                   {},
                   fmt::format("expected ratios summing to at most 1, found a sum {}", sum)};
  }
  return std::nullopt;
}

void CheckSize(std::string_view what, size_t found, Eigen::Index expected) {
  if (static_cast<Eigen::Index>(found) != expected) {
    throw InvalidArgument(fmt::format("{}: expected {} values, found {}", what, expected, found));
  }
}

// The divisor of component i's score: its standard deviation when whitening,
// except that a component of zero variance stays unscaled (no infinity).
double WhitenScale(const Pca& pca, Eigen::Index i) {
  if (!pca.whiten) return 1.0;
  const double v = pca.explained_variance(i);
  return v > 0 ? std::sqrt(v) : 1.0;
}

// The per-frame kernels shared by the batch and the streaming forms, so both
// give bit-identical results (the module is built with -ffp-contract=off).
void ProjectFrame(const Pca& pca, const double* x, double* y) {
  const Eigen::Index d = pca.num_channels(), k = pca.num_components();
  for (Eigen::Index i = 0; i < k; ++i) {
    double s = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) s += pca.components(i, c) * (x[c] - pca.mean(c));
    y[i] = s / WhitenScale(pca, i);
  }
}

void ReprojectFrame(const Pca& pca, const double* y, double* x) {
  const Eigen::Index d = pca.num_channels(), k = pca.num_components();
  for (Eigen::Index c = 0; c < d; ++c) x[c] = 0.0;
  for (Eigen::Index i = 0; i < k; ++i) {
    const double score = y[i] * WhitenScale(pca, i);
    for (Eigen::Index c = 0; c < d; ++c) x[c] += score * pca.components(i, c);
  }
  for (Eigen::Index c = 0; c < d; ++c) x[c] += pca.mean(c);
}

std::string SequenceLabel(std::string_view name, int64_t index) {
  return name.empty() ? fmt::format("sequence {}", index) : std::string(name);
}

}  // namespace

void Validate(const PcaOptions& options) {
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1)) {
    throw InvalidArgument(fmt::format(
        "PCA variance fraction: expected a number in (0, 1], found {}", options.variance_fraction));
  }
  if (options.components < 0) {
    throw InvalidArgument(
        fmt::format("PCA components: expected ≥ 0 (0 = by the variance fraction), found {}",
                    options.components));
  }
}

std::optional<MemberProblem> FindProblem(const Pca& pca) { return Check(pca); }

void Validate(const Pca& pca) {
  if (auto problem = Check(pca)) {
    const std::string where =
        problem->index ? fmt::format("{} {}", problem->member, *problem->index) : problem->member;
    throw InvalidArgument(fmt::format("PCA {}: {}", where, problem->message));
  }
}

PcaFitter::PcaFitter(Eigen::Index num_channels) {
  if (num_channels < 1) {
    throw InvalidArgument(
        fmt::format("PCA fit: expected at least 1 channel, found {}", num_channels));
  }
  mean_ = Eigen::VectorXd::Zero(num_channels);
  scatter_ = Eigen::MatrixXd::Zero(num_channels, num_channels);
}

void PcaFitter::Add(const Eigen::Ref<const FrameMatrix>& sequence, std::string_view name) {
  const Eigen::Index d = num_channels(), n = sequence.rows();
  if (sequence.cols() != d) {
    throw InvalidArgument(fmt::format("PCA fit: {} has {} channels, expected {}",
                                      SequenceLabel(name, sequences_), sequence.cols(), d));
  }
  for (Eigen::Index t = 0; t < n; ++t) {
    for (Eigen::Index c = 0; c < d; ++c) {
      if (!std::isfinite(sequence(t, c))) {
        throw InvalidArgument(fmt::format(
            "PCA fit: {} frame {} channel {}: expected a finite value (PCA needs complete "
            "frames; fill or drop missing values first), found {}",
            SequenceLabel(name, sequences_), t, c, sequence(t, c)));
      }
    }
  }
  ++sequences_;
  if (n == 0) return;
  // This sequence's mean and scatter in two passes (the centred pass keeps the
  // scatter accurate when the mean is large compared with the spread) ...
  const Eigen::VectorXd mb = sequence.colwise().sum().transpose() / static_cast<double>(n);
  const Eigen::MatrixXd centred = sequence.rowwise() - mb.transpose();
  const Eigen::MatrixXd mb_scatter = centred.transpose() * centred;
  // ... merged with Chan, Golub & LeVeque's pairwise update:
  // M = M_a + M_b + deltadelta^T*n_a*n_b / n, mean = mean_a + delta*n_b / n, delta = mean_b -
  // mean_a.
  const double na = static_cast<double>(count_), nb = static_cast<double>(n);
  const double total = na + nb;
  const Eigen::VectorXd delta = mb - mean_;
  mean_ += delta * (nb / total);
  scatter_ += mb_scatter + (delta * delta.transpose()) * (na * nb / total);
  count_ += n;
}

void PcaFitter::Merge(const PcaFitter& other) {
  if (other.num_channels() != num_channels()) {
    throw InvalidArgument(fmt::format("PCA fit: cannot merge {} channels into {}",
                                      other.num_channels(), num_channels()));
  }
  sequences_ += other.sequences_;
  if (other.count_ == 0) return;
  const double na = static_cast<double>(count_), nb = static_cast<double>(other.count_);
  const double total = na + nb;
  const Eigen::VectorXd delta = other.mean_ - mean_;
  mean_ += delta * (nb / total);
  scatter_ += other.scatter_ + (delta * delta.transpose()) * (na * nb / total);
  count_ += other.count_;
}

std::string PcaFitter::ToBytes() const {
  std::string out;
  PutInt(out, count_);
  PutInt(out, sequences_);
  PutInt(out, mean_.size());
  PutArray(out, mean_.data(), mean_.size());
  PutArray(out, scatter_.data(), scatter_.size());
  return out;
}

PcaFitter PcaFitter::FromBytes(std::string_view bytes) {
  ChunkReader in(bytes);
  const int64_t count = in.Int(), sequences = in.Int(), d = in.Int();
  if (count < 0 || sequences < 0 || d < 1 || d > (int64_t{1} << 16)) ChunkReader::Mismatch();
  PcaFitter f(static_cast<Eigen::Index>(d));
  f.count_ = count;
  f.sequences_ = sequences;
  in.Array(f.mean_.data(), f.mean_.size());
  in.Array(f.scatter_.data(), f.scatter_.size());
  in.End();
  return f;
}

Eigen::MatrixXd PcaFitter::Covariance() const {
  if (count_ < 2) {
    throw InvalidArgument(fmt::format(
        "PCA fit: expected at least 2 frames (the covariance divides by N − 1), found {}", count_));
  }
  return scatter_ / static_cast<double>(count_ - 1);
}

Pca PcaFitter::Finish(const PcaOptions& options) const {
  Validate(options);
  const Eigen::MatrixXd covariance = Covariance();
  const Eigen::Index d = num_channels();
  const Eigen::Index max_components = std::min<Eigen::Index>(d, count_);
  if (options.components > max_components) {
    throw InvalidArgument(
        fmt::format("PCA fit: {} components requested, expected at most min(frames, channels) = {}",
                    options.components, max_components));
  }
  // Seed 002 section 3.1: the eigenvectors and eigenvalues of the covariance of the
  // mean-free data. Eigen returns them by increasing eigenvalue.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
  APPRENTICE_DEMAND(solver.info() == Eigen::Success);
  Eigen::VectorXd values = solver.eigenvalues().reverse();
  Eigen::MatrixXd vectors = solver.eigenvectors().rowwise().reverse().transpose();  // rows
  // Round-off leaves eigenvalues of order epsilon*lambda_max (negative ones too) where the
  // true value is 0 (rank-deficient or constant data), and variances of order
  // (epsilon*|mean|)^2 from the centring itself: those are set to exactly 0.
  const double lambda_max = std::max(values(0), 0.0);
  const double mean_scale = mean_.cwiseAbs().maxCoeff();
  const double zero = static_cast<double>(d) * kEps * lambda_max +
                      std::pow(4.0 * static_cast<double>(d) * kEps * mean_scale, 2);
  for (Eigen::Index i = 0; i < d; ++i) {
    if (values(i) <= zero) values(i) = 0.0;
  }
  // Deterministic signs: the entry of largest magnitude of each component is
  // positive (sklearn's svd_flip with u_based_decision=False).
  for (Eigen::Index i = 0; i < d; ++i) {
    Eigen::Index arg = 0;
    for (Eigen::Index c = 1; c < d; ++c) {
      if (std::abs(vectors(i, c)) > std::abs(vectors(i, arg))) arg = c;
    }
    if (vectors(i, arg) < 0) vectors.row(i) *= -1.0;
  }
  double total = 0.0;
  for (Eigen::Index i = 0; i < d; ++i) total += values(i);
  Eigen::VectorXd ratio = Eigen::VectorXd::Zero(d);
  if (total > 0) ratio = values / total;

  Eigen::Index k = options.components;
  if (k == 0) {
    if (total == 0) {
      k = 1;  // Constant data: nothing to explain, keep one (zero-variance) direction.
    } else if (options.variance_fraction >= 1.0) {
      k = max_components;
    } else {
      // sklearn: numpy.searchsorted(cumsum(ratio), fraction, side="right") + 1,
      // i.e. one more than the number of cumulative ratios <= the fraction.
      double cumulative = 0.0;
      k = 1;
      for (Eigen::Index i = 0; i < d; ++i) {
        cumulative += ratio(i);
        if (cumulative <= options.variance_fraction) k = i + 2;
      }
      k = std::min(k, max_components);
    }
  }
  Pca pca;
  pca.mean = mean_;
  pca.components = vectors.topRows(k);
  pca.explained_variance = values.head(k);
  pca.explained_variance_ratio = ratio.head(k);
  pca.whiten = options.whiten;
  Validate(pca);
  return pca;
}

Pca FitPca(std::span<const TimeSeries> sequences, const PcaOptions& options) {
  if (sequences.empty()) {
    throw InvalidArgument("PCA fit: expected at least one training sequence, found none");
  }
  PcaFitter fitter(sequences.front().num_channels());
  for (size_t i = 0; i < sequences.size(); ++i) {
    if (sequences[i].num_channels() != fitter.num_channels()) {
      throw InvalidArgument(
          fmt::format("PCA fit: sequence {} has {} channels, expected {} (as sequence 0)", i,
                      sequences[i].num_channels(), fitter.num_channels()));
    }
    fitter.Add(sequences[i].frames());
  }
  return fitter.Finish(options);
}

Pca FitPca(const Eigen::Ref<const FrameMatrix>& frames, const PcaOptions& options) {
  PcaFitter fitter(frames.cols());
  fitter.Add(frames);
  return fitter.Finish(options);
}

void Project(const Pca& pca, std::span<const double> frame, std::span<double> scores) {
  CheckSize("PCA projection input", frame.size(), pca.num_channels());
  CheckSize("PCA projection output", scores.size(), pca.num_components());
  ProjectFrame(pca, frame.data(), scores.data());
}

void Reproject(const Pca& pca, std::span<const double> scores, std::span<double> frame) {
  CheckSize("PCA reprojection input", scores.size(), pca.num_components());
  CheckSize("PCA reprojection output", frame.size(), pca.num_channels());
  ReprojectFrame(pca, scores.data(), frame.data());
}

FrameMatrix Project(const Pca& pca, const Eigen::Ref<const FrameMatrix>& frames) {
  Validate(pca);
  if (frames.cols() != pca.num_channels()) {
    throw InvalidArgument(fmt::format("PCA projection: expected {} channels, found {}",
                                      pca.num_channels(), frames.cols()));
  }
  FrameMatrix out(frames.rows(), pca.num_components());
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    ProjectFrame(pca, frames.row(t).data(), out.row(t).data());
  }
  return out;
}

TimeSeries Project(const Pca& pca, const TimeSeries& series, std::string_view prefix) {
  FrameMatrix scores = Project(pca, series.frames());
  std::vector<Channel> channels;
  for (Eigen::Index i = 0; i < pca.num_components(); ++i) {
    channels.push_back({fmt::format("{}{}", prefix, i), ""});
  }
  return internal::WithFrames(series, std::move(scores), std::move(channels));
}

FrameMatrix Reproject(const Pca& pca, const Eigen::Ref<const FrameMatrix>& scores) {
  Validate(pca);
  if (scores.cols() != pca.num_components()) {
    throw InvalidArgument(fmt::format("PCA reprojection: expected {} components, found {}",
                                      pca.num_components(), scores.cols()));
  }
  FrameMatrix out(scores.rows(), pca.num_channels());
  for (Eigen::Index t = 0; t < scores.rows(); ++t) {
    ReprojectFrame(pca, scores.row(t).data(), out.row(t).data());
  }
  return out;
}

}  // namespace apprentice::signal
