// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Principal component analysis of frames, fitted on training sequences and
/// applied unchanged to new data, as seed 002 section 3.1 does per modality: the
/// mean is subtracted, the eigenvectors of the covariance are found, and the
/// first K components covering at least 80 % of the variance are kept; a
/// generated trajectory is mapped back with the same eigenvectors (seed 002
/// section 3.4, "reprojecting onto the original space of the data").
///
/// The result matches sklearn.decomposition.PCA (svd_solver="full"):
/// - covariance with ddof = 1 (divided by N - 1), eigenvalues =
///   `explained_variance_`, ratio = eigenvalue / sum of all D eigenvalues;
/// - with `components == 0`, K is sklearn's choice for a float n_components:
///   the smallest K whose cumulative ratio exceeds `variance_fraction`
///   (numpy.searchsorted(cumsum, fraction, side="right") + 1), capped at
///   min(N, D); a fraction of 1 keeps min(N, D) components;
/// - signs: each component's entry of largest magnitude (the first such on
///   ties) is positive. That is sklearn >= 1.5's svd_flip(u_based_decision=False);
///   older sklearn decides from U, which needs the training frames themselves
///   and so cannot be reproduced from the streamed moments;
/// - scores = (x - mean)*components^T, divided by sqrt(explained_variance)
///   when whitening; the reprojection is the transpose map plus the mean.
///
/// Numerically zero eigenvalues (below D*epsilon*lambda_max, or below the round-off of
/// the mean's magnitude) are set to exactly 0, negative round-off included.
/// Constant data (total variance 0) keeps one component (or the requested
/// number) with explained variance 0 and ratio 0. Whitening leaves a component
/// of zero variance unscaled (divides by 1), so no infinity appears.
///
/// The JSON form, for model files (io/signal_file.h):
/// @code{.json}
///   {"mean": [0.5, 1.0, -2.0], "components": [[0.8, 0.6, 0.0]],
///    "explained_variance": [3.2], "explained_variance_ratio": [0.91], "whiten": false}
/// @endcode

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "apprentice/core/member_problem.h"
#include "apprentice/core/time_series.h"

namespace apprentice::signal {

/// How many components to keep, and whether to whiten.
struct PcaOptions {
  /// Seed 002 section 3.1: keep the first K components covering more than this
  /// fraction of the variance. In (0, 1]; ignored when `components` > 0.
  double variance_fraction = 0.8;
  /// > 0: keep exactly this many components (<= min(N, D)); 0: use the fraction.
  Eigen::Index components = 0;
  /// Divide each score by the standard deviation of its component.
  bool whiten = false;
};

/// @throws InvalidArgument for a fraction outside (0, 1] or negative components.
void Validate(const PcaOptions& options);

/// A fitted PCA: K components of D channels.
struct Pca {
  Eigen::VectorXd mean;                      ///< D channel means, subtracted first.
  Eigen::MatrixXd components;                ///< K x D, rows orthonormal, by decreasing variance.
  Eigen::VectorXd explained_variance;        ///< K eigenvalues (ddof = 1), >= 0, non-increasing.
  Eigen::VectorXd explained_variance_ratio;  ///< K eigenvalue / total variance, in [0, 1].
  bool whiten = false;                       ///< Scores divided by sqrt(explained_variance).

  Eigen::Index num_channels() const { return mean.size(); }
  Eigen::Index num_components() const { return components.rows(); }
};

/// @throws InvalidArgument for D = 0, K outside [1, D], inconsistent sizes,
///   non-finite values, rows that are not orthonormal (within 1e-8), negative
///   or increasing variances, or ratios outside [0, 1] summing above 1.
void Validate(const Pca& pca);

/// Accumulates the count, mean and scatter matrix Sigma(x - mean)(x - mean)^T of
/// training sequences one at a time: each sequence is reduced in two passes,
/// then merged with Chan, Golub & LeVeque's pairwise update, so the result is
/// numerically stable and deterministic for a fixed order of Add and Merge.
/// @code
///   signal::PcaFitter fitter(3);
///   for (const auto& demo : train) fitter.Add(demo.streams[0].frames(), demo.id);
///   signal::Pca pca = fitter.Finish({.variance_fraction = 0.8});
/// @endcode
class PcaFitter {
 public:
  /// @throws InvalidArgument for fewer than 1 channel.
  explicit PcaFitter(Eigen::Index num_channels);

  /// Adds one sequence (any number of frames, including 0). `name` labels it
  /// in errors verbatim (e.g. a demonstration id or "sequence 3"); empty =
  /// "sequence <index>", the count of sequences added before.
  /// @throws InvalidArgument for a wrong channel count or a non-finite value,
  ///   naming the sequence, frame and channel (PCA needs complete frames).
  void Add(const Eigen::Ref<const FrameMatrix>& sequence, std::string_view name = {});
  /// Adds the statistics of another fitter (Chan et al.'s merge).
  /// @throws InvalidArgument for a different channel count.
  void Merge(const PcaFitter& other);
  /// The count, mean and scatter as bytes (core/chunk_exchange.h), and back.
  /// @throws Error (FromBytes) for bytes that are not a fitter's.
  std::string ToBytes() const;
  static PcaFitter FromBytes(std::string_view bytes);

  /// The fitted PCA.
  /// @throws InvalidArgument for invalid options, fewer than 2 frames, or
  ///   more components requested than min(N, D).
  Pca Finish(const PcaOptions& options = {}) const;

  Eigen::Index num_channels() const { return mean_.size(); }
  int64_t num_frames() const { return count_; }
  int64_t num_sequences() const { return sequences_; }
  /// The mean of all frames added (zeros before any).
  const Eigen::VectorXd& mean() const { return mean_; }
  /// The covariance with ddof = 1. @throws InvalidArgument for fewer than 2 frames.
  Eigen::MatrixXd Covariance() const;

 private:
  int64_t count_ = 0;
  int64_t sequences_ = 0;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd scatter_;
};

/// Fits on all frames of `sequences` (same channel count), in order.
/// @throws InvalidArgument for no sequences, differing channel counts, and as
///   PcaFitter::Add and Finish.
Pca FitPca(std::span<const TimeSeries> sequences, const PcaOptions& options = {});
/// Fits on the rows of one frame matrix.
Pca FitPca(const Eigen::Ref<const FrameMatrix>& frames, const PcaOptions& options = {});

/// T x K scores of T x D frames. A NaN value gives NaN scores in its frame.
/// @throws InvalidArgument for an invalid PCA or a channel-count mismatch.
FrameMatrix Project(const Pca& pca, const Eigen::Ref<const FrameMatrix>& frames);
/// The same on a series: channels named `prefix` + "0", "1", ... (no unit), same
/// time axis.
TimeSeries Project(const Pca& pca, const TimeSeries& series, std::string_view prefix = "pc");
/// T x D frames from T x K scores: scores*components (whitened scores are
/// multiplied back by sqrt(explained_variance)) + mean.
/// @throws InvalidArgument for an invalid PCA or a component-count mismatch.
FrameMatrix Reproject(const Pca& pca, const Eigen::Ref<const FrameMatrix>& scores);

/// One frame (D values) to K scores, the streaming form: no allocation,
/// bit-identical to a row of the batch Project. For speed the PCA is not
/// validated again here: call Validate once (fitted and parsed ones already are).
/// @throws InvalidArgument for wrong span sizes.
void Project(const Pca& pca, std::span<const double> frame, std::span<double> scores);
/// K scores to one frame (D values); bit-identical to a row of the batch Reproject.
/// @throws InvalidArgument for wrong span sizes.
void Reproject(const Pca& pca, std::span<const double> scores, std::span<double> frame);

/// The first problem Validate would report, or nullopt: the member to blame
/// ("mean", "components", "explained_variance" or "explained_variance_ratio"),
/// the element (row) of it when one is, and the expected-versus-found message.
std::optional<MemberProblem> FindProblem(const Pca& pca);

/// The members of the JSON form, once, for any archive `a` of io/archive.h:
/// "mean" (at least one channel), "components" (1 to D rows of D), the K
/// "explained_variance" and "explained_variance_ratio", and "whiten"; then
/// the checks of Validate, each at its member (and row).
template <class A>
void Describe(A& a, Pca& p) {
  a.Vector("mean", p.mean, {.what = "PCA mean"});
  a.Check([&]() -> std::optional<MemberProblem> {
    if (p.mean.size() >= 1) return std::nullopt;
    return MemberProblem{"mean", {}, "expected at least 1 channel, found an empty array"};
  });
  a.Matrix("components", p.components,
           {.what = "PCA components",
            .cols = p.mean.size(),
            .min_rows = 1,
            .max_rows = p.mean.size(),
            .row_text = "components"});
  a.Vector("explained_variance", p.explained_variance,
           {.what = "PCA explained variance", .size = p.components.rows()});
  a.Vector("explained_variance_ratio", p.explained_variance_ratio,
           {.what = "PCA explained variance ratio", .size = p.components.rows()});
  a.Flag("whiten", p.whiten);
  a.Check([&] { return FindProblem(p); });
}

}  // namespace apprentice::signal
