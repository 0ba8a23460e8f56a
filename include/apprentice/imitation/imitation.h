// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Imitation from several modalities (seed 002, Calinon and Billard, sections
/// 3-5; docs/imitation.md): each demonstration's modalities (named channel
/// groups, e.g. a hand path and joint angles recorded at other rates) are
/// time-normalised to a common number of frames, which synchronises them,
/// shifted so that their first frames coincide, and projected by a PCA per
/// modality and gesture; one HMM per gesture with diagonal Gaussian states
/// over the I + J PCA scores is chosen by BIC. The model is seed 002
/// section 5's {v^x, v^theta, x-bar, theta-bar, pi, A, mu^theta, mu^x,
/// sigma^theta, sigma^x} per gesture. Recognition (section 3.3) and the cost
/// J (section 3.5, eqs. 2-6) work from any subset of the modalities, by
/// marginalising the diagonal Gaussians (dropping the other dimensions).
///
/// @code
///   auto specs = imitation::ParseModalities("hand=hand_*,joints=joint_*");
///   imitation::FitResult fit = imitation::Fit(dataset, specs, {.frames = 100});
///   imitation::Recognition r = imitation::Recognize(fit.model, dataset[0],
///       imitation::SubsetOf(fit.model, {"hand"}));
///   imitation::Cost j = imitation::ComputeCost(fit.model, dataset[0], r.best, r.subset);
/// @endcode

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/dataset.h"
#include "apprentice/core/member_problem.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions.h"
#include "apprentice/models/hmm.h"
#include "apprentice/models/hmm_parameters.h"
#include "apprentice/signal/pca.h"
#include "apprentice/train/restarts.h"
#include "apprentice/train/selection.h"

namespace apprentice::imitation {

// --- modalities ------------------------------------------------------------------

/// At most this many modalities (thresholds are kept for each of the
/// 2^M - 1 non-empty subsets, docs/imitation.md section 5).
inline constexpr size_t kMaxModalities = 8;

/// One `NAME=GLOB` of --modalities.
struct ModalitySpec {
  std::string name;
  std::string pattern;  ///< Shell glob over channel names (core/glob.h).
};

/// Parses "hand=hand_*,joints=joint_*" (a pattern may be quoted with ' or ";
/// several patterns of one modality are joined by '|': "arm=joint_1|joint_2").
/// Names are [A-Za-z0-9_.-]+ and unique. An empty text gives no specs (the
/// default modality, ResolveModalities).
/// @throws InvalidArgument naming the entry and what was expected.
std::vector<ModalitySpec> ParseModalities(std::string_view text);

/// A modality resolved against a dataset: its channels, all of one stream,
/// and the bounds of the weight function f of seed 002 Fig. 7.
struct Modality {
  std::string name;
  std::string pattern;  ///< As given (the default modality: its channels joined by '|').
  std::string stream;   ///< The stream all its channels come from.
  std::vector<std::string> channels;  ///< In the stream's order.
  /// f(sigma) = 1 below sigma_min (the sensors' accuracy) and 0 above
  /// sigma_max (docs/imitation.md section 6), in the channels' unit.
  double sigma_min = 0;
  double sigma_max = 1;
};

/// The modalities of `specs` over `streams` (every stream's channels are
/// searched); no specs = one modality named after the primary (first) stream
/// holding all its channels. Each glob (each '|' alternative) must match at
/// least one channel, all
/// of a modality's channels must come from one stream, and no channel may be
/// in two modalities. sigma_min and sigma_max are left 0 (Fit sets them).
/// @throws InvalidArgument naming the modality, the pattern and the channels.
std::vector<Modality> ResolveModalities(std::span<const StreamDefinition> streams,
                                        std::span<const ModalitySpec> specs);

// --- options ---------------------------------------------------------------------

/// Which rule accepts or rejects a recognised gesture (docs/imitation.md
/// section 5).
enum class RejectionRule {
  /// Seed 002 section 3.3 as read here: the best model's per-frame
  /// log-likelihood against its threshold, and its margin over the second
  /// best model against its margin threshold.
  kMargin,
  /// The best model's per-frame log-likelihood against its threshold only.
  kLikelihood,
};

/// "margin", "likelihood".
std::string_view ToString(RejectionRule rule);
/// @throws InvalidArgument naming the expected names.
RejectionRule ParseRejectionRule(std::string_view name);

/// A per-modality override of sigma_min or sigma_max.
struct ModalityValue {
  std::string modality;
  double value = 0;
};

/// Options of Fit (docs/imitation.md lists the defaults and why).
struct FitOptions {
  std::string label_key = "class";  ///< The metadata key naming each demonstration's gesture.
  Eigen::Index frames = 100;        ///< Common length after time normalisation, >= 2.
  bool shift_start = true;          ///< Subtract each demonstration's first frame per modality.
  double pca_variance = 0.8;        ///< Keep the smallest K with cumulative ratio > this.
  Eigen::Index min_states = 1;      ///< BIC over [min_states, max_states] (seed: 1..20).
  Eigen::Index max_states = 20;
  /// Left-to-right by default: one gesture is one course of events.
  train::Topology topology = train::Topology::kLeftToRight;
  int max_jump = 1;  ///< Of the left-to-right topology.
  int restarts = 1;
  uint64_t seed = 0;
  /// Variance floor of every state: this fraction (in (0, 1)) of the
  /// smallest of the modalities' mean kept PCA variances, per gesture (one
  /// floor for the whole HMM; PCA scores carry the data's unit).
  double relative_variance_floor = 1e-4;
  RejectionRule rule = RejectionRule::kMargin;
  /// Thresholds are this quantile of the leave-one-out values, in [0, 1).
  double reject_quantile = 0.1;
  /// sigma_min per modality; unset = 0.05 * sigma_max.
  std::vector<ModalityValue> sigma_min;
  /// sigma_max per modality; unset = the largest standard deviation of the
  /// modality's normalised, shifted channels over all training frames.
  std::vector<ModalityValue> sigma_max;
  int threads = 0;  ///< For the gestures' fits (<= 0 = OpenMP's default).
  Reporter* reporter = nullptr;
};

/// @throws InvalidArgument for a value out of its range.
void Validate(const FitOptions& options);
/// The same, and every sigma override names one of `modalities`.
void Validate(const FitOptions& options, std::span<const Modality> modalities);

// --- the model -------------------------------------------------------------------

/// A subset of the modalities as a bit mask (bit m = modality m), non-zero.
using Subset = uint32_t;

/// Rejection thresholds of one gesture for one subset of observed modalities,
/// learned from its training demonstrations by leave-one-out.
struct Threshold {
  Subset subset = 0;
  double log_likelihood = 0;  ///< tau: per-frame log-likelihood threshold.
  double margin = 0;          ///< delta >= 0: per-frame margin threshold.
};

/// One gesture's model.
struct GestureModel {
  std::string name;              ///< The label value.
  int demonstrations = 0;        ///< Training demonstrations.
  std::vector<signal::Pca> pca;  ///< One per modality: v and the mean (x-bar, theta-bar).
  /// pi, A and gaussian-diag states over the PCA scores of every modality,
  /// modality by modality (the first pca[0].num_components() dimensions are
  /// modality 0's, and so on): mu and sigma^2 of section 5.
  models::HmmParameters hmm;
  /// frames x dimensions: the mean training trajectory in PCA scores, the
  /// reference of e' (seed 002 eq. 4).
  Eigen::MatrixXd mean_scores;
  /// The mean first frame of the training demonstrations, every modality's
  /// channels in modality order (their sum long), in the channels' unit: with
  /// shift_start, where a modality that was not observed starts when it is
  /// reproduced (reproduce.h).
  Eigen::VectorXd start;
  /// Per state: the mean and variance of the normalised time (frame/(frames
  /// - 1) in [0, 1]) at which the training demonstrations occupy it, weighted
  /// by the state posteriors (generate::EstimateTimeStatistics): the time
  /// statistics of GMR over time (seed 004 section III-C, reproduce.h
  /// Generate). Variances >= generate's default floor 1e-6.
  Eigen::VectorXd time_means, time_variances;
  /// One per non-empty subset, in increasing Subset order (1 ... 2^M - 1).
  std::vector<Threshold> thresholds;
};

/// The whole model file's content.
struct ImitationModel {
  std::string label_key;
  Eigen::Index frames = 100;
  bool shift_start = true;
  RejectionRule rule = RejectionRule::kMargin;
  double reject_quantile = 0.1;
  std::vector<Modality> modalities;
  std::vector<GestureModel> gestures;
};

/// Shapes and values: every PCA valid and over its modality's channels, the
/// HMM gaussian-diag with as many dimensions as the modalities' components,
/// mean_scores frames x dimensions, thresholds one per subset in order,
/// sigma_min < sigma_max, unique names.
/// @throws InvalidArgument naming the gesture, modality or member.
void Validate(const ImitationModel& model);
/// The first problem Validate would report, or nullopt: the member
/// ("modalities", "gestures", "frames", ...), its element, and the message.
std::optional<MemberProblem> FindProblem(const ImitationModel& model);

/// The first dimension of modality m in gesture g's HMM, and its count.
Eigen::Index DimensionOffset(const GestureModel& g, size_t m);
/// All modalities.
Subset FullSubset(const ImitationModel& model);
/// The subset of the named modalities; empty = all.
/// @throws InvalidArgument naming an unknown modality and the known ones.
Subset SubsetOf(const ImitationModel& model, std::span<const std::string> names);
/// "hand+joints".
std::string SubsetName(const ImitationModel& model, Subset subset);

/// Gesture g's HMM over the dimensions of `subset` only: a diagonal Gaussian
/// marginalised over the other modalities is the same Gaussian with their
/// dimensions dropped, and the chain is unchanged (seed 002 section 4: the
/// test set is recognised "with only the hand path").
models::Hmm<models::GaussianDiagEmission> MarginalHmm(const GestureModel& g, Subset subset);

// --- pre-processing ----------------------------------------------------------------

/// A demonstration prepared for a model: per modality, frames x channels,
/// time-normalised and (with shift_start) shifted.
struct Observation {
  std::vector<FrameMatrix> modalities;
  /// Per modality, its first frame after time normalisation and before the
  /// shift (the raw first frame): what the shift subtracted.
  std::vector<Eigen::RowVectorXd> first;
};

/// @throws InvalidArgument naming the demonstration when a stream has fewer
///   than 2 frames, a value is not finite, or a channel is missing.
Observation Prepare(const ImitationModel& model, const Demonstration& demo);
/// The same for the modalities of `subset` only: the others need not be in
/// the demonstration and are left empty (0 x 0, and an empty first frame).
Observation Prepare(const ImitationModel& model, const Demonstration& demo, Subset subset);

/// frames x dimensions of `subset`: each modality of it projected by gesture
/// g's PCA, side by side in modality order.
FrameMatrix Scores(const ImitationModel& model, size_t g, const Observation& observation,
                   Subset subset);

/// The residual variance of the discarded PCA directions is never below this
/// fraction of the modality's mean variance per channel (data that lie
/// exactly in the kept components would give a zero variance).
inline constexpr double kResidualVarianceFloor = 1e-4;

/// The log-density of T x D frames in the D - K directions the PCA
/// discarded: probabilistic PCA (Tipping and Bishop 1999), an isotropic
/// Gaussian N(0, sigma^2 I) of the residual with sigma^2 the mean discarded
/// eigenvalue (floored as above); 0 when K = D. Added to the HMM's density of
/// the K scores, it makes models that keep different numbers of components
/// comparable on the same D-dimensional data (docs/imitation.md section 5).
double ResidualLogLikelihood(const signal::Pca& pca, const FrameMatrix& frames);

/// log p(X_S | gesture g): the marginal HMM's forward log-likelihood of the
/// subset's PCA scores plus each observed modality's ResidualLogLikelihood.
double LogLikelihood(const ImitationModel& model, size_t g, const Observation& observation,
                     Subset subset);

// --- fitting ---------------------------------------------------------------------

/// One gesture's fit, for the CLI's table.
struct GestureFit {
  std::string name;
  std::vector<train::SelectionRow> rows;  ///< BIC over the state range.
  size_t best = 0;                        ///< Row chosen.
};

struct FitResult {
  ImitationModel model;
  std::vector<GestureFit> gestures;  ///< In model.gestures' order.
};

/// One model per distinct value of metadata `label_key` (sorted by name):
/// pre-processing, PCA per modality, BIC over the state range by
/// train::SelectStates, then the rejection thresholds by leave-one-out
/// (docs/imitation.md section 5). Deterministic for a seed and any thread count.
/// @throws InvalidArgument for invalid options, an unknown sigma override,
///   and from ResolveModalities; InvalidArgument naming the demonstration
///   lacking the label key.
FitResult Fit(const Dataset& dataset, std::span<const ModalitySpec> modalities,
              const FitOptions& options = {});

// --- recognition -----------------------------------------------------------------

/// What Recognize says of one demonstration.
struct Recognition {
  Subset subset = 0;
  std::vector<double> log_likelihoods;  ///< Per gesture, LogLikelihood(model, g, X, S).
  std::vector<double> per_frame;        ///< The same divided by the frame count.
  size_t best = 0;                      ///< Highest log-likelihood (ties to the first).
  double margin = 0;                    ///< per_frame[best] - the second best (inf with 1 model).
  /// Higher = more confidently a known gesture; accepted exactly when >= 0
  /// (docs/imitation.md section 5 gives the formula of each rule).
  double score = 0;
  bool accepted = false;
};

/// Forward log-likelihood of the observed `subset` under every gesture model
/// and the model's rejection rule.
Recognition Recognize(const ImitationModel& model, const Observation& observation, Subset subset);
Recognition Recognize(const ImitationModel& model, const Demonstration& demo, Subset subset);

// --- the cost J ------------------------------------------------------------------

/// Seed 002 Fig. 7: f(sigma) = 1 for sigma <= lo, 0 for sigma >= hi, and
/// (1 + cos(pi (sigma - lo) / (hi - lo))) / 2 between (docs/imitation.md
/// section 6). @pre lo < hi.
double Weight(double sigma, double lo, double hi);

/// The cost of one demonstration under one gesture model.
struct Cost {
  size_t gesture = 0;
  Subset subset = 0;
  /// Per HMM dimension of the subset (in order): its modality, e (eq. 3),
  /// J = 1 - f(e) (eq. 2), e' (eq. 4), J' = 1 - f(e'), and w (eq. 6).
  std::vector<size_t> modality;
  std::vector<double> e, j, e_rescaled, j_rescaled, w;
  std::vector<double> modality_j_tot;  ///< Per modality of the subset: eq. 5 over its dims.
  double j_tot = 0;                    ///< Eq. 5 over every dimension of the subset.
  double j_tot_rescaled = 0;           ///< Eq. 5 with J' (Fig. 9's comparison).
};

/// Viterbi on gesture g's marginal HMM, then eqs. 2-6 per dimension with the
/// modality's sigma_min and sigma_max.
Cost ComputeCost(const ImitationModel& model, const Observation& observation, size_t g,
                 Subset subset);
Cost ComputeCost(const ImitationModel& model, const Demonstration& demo, size_t g, Subset subset);

}  // namespace apprentice::imitation
