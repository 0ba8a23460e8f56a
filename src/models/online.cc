// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/online.h"

#include <cmath>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "forward_step.h"
#include "sampling.h"

namespace apprentice::models {

ForwardFilter::ForwardFilter(const StateChain& chain) : chain_(&chain) { Reset(); }

void ForwardFilter::Reset() {
  const Eigen::Index n = chain_->num_states();
  filtered_ = chain_->initial();
  pred_.resize(n);
  scratch_.resize(n);
  next_.resize(n);
  log_scale_sum_ = 0.0;
  log_scale_product_ = 1.0;
  lane_state_.setZero(internal::kMaxFixedStates);
  lane_inverse_ = 1.0;
  frames_ = 0;
}

double ForwardFilter::Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik) {
  const Eigen::Index n = chain_->num_states();
  if (frame_loglik.size() != n) {
    throw InvalidArgument(
        fmt::format("frame has {} log-likelihoods, expected {} (states)", frame_loglik.size(), n));
  }
  // The same step as the batch forward pass (forward_step.h): pi for the first
  // frame, alpha^_{t-1} A afterwards.
  const Eigen::VectorXd l = frame_loglik;  // Contiguous copy (a Ref may be strided).
  const internal::FrameScale c = internal::ForwardStep(
      *chain_, frames_ == 0 ? nullptr : filtered_.data(), l.data(), next_.data(), scratch_.data(),
      pred_.data(), lane_state_.data(), &lane_inverse_);
  if (c.offset == internal::kNegInf) {
    throw InvalidArgument(fmt::format("frame {} has probability 0 under the model", frames_));
  }
  filtered_.swap(next_);
  // Summed exactly as the batch pass sums (internal::LogScaleSum), so the
  // totals are identical.
  log_scale_sum_ += c.offset;
  log_scale_product_ *= c.factor;
  if (log_scale_product_ < 1e-20 || log_scale_product_ > 1e20) {
    log_scale_sum_ += std::log(log_scale_product_);
    log_scale_product_ = 1.0;
  }
  frames_ += 1;
  return c.offset + std::log(c.factor);
}

FixedLagSmoother::FixedLagSmoother(const StateChain& chain, int64_t lag)
    : chain_(&chain), lag_(lag), filter_(chain) {
  if (lag < 0) throw InvalidArgument(fmt::format("lag {}, expected ≥ 0", lag));
}

std::optional<Eigen::VectorXd> FixedLagSmoother::Push(
    const Eigen::Ref<const Eigen::VectorXd>& frame_loglik) {
  const double log_scale = filter_.Push(frame_loglik);  // log c_t
  alpha_.push_back(filter_.state_probabilities());
  // e_t = exp(L_t) / c_t, clipped as in the batch backward pass.
  Eigen::VectorXd e = frame_loglik;
  for (Eigen::Index j = 0; j < e.size(); ++j)
    e(j) = std::exp(std::min(e(j) - log_scale, internal::kMaxLogScaled));
  scaled_.push_back(std::move(e));
  if (static_cast<int64_t>(alpha_.size()) <= lag_) return std::nullopt;
  Eigen::VectorXd out = Smoothed(0);
  alpha_.pop_front();
  scaled_.pop_front();
  return out;
}

std::vector<Eigen::VectorXd> FixedLagSmoother::Flush() {
  std::vector<Eigen::VectorXd> out;
  for (size_t k = 0; k < alpha_.size(); ++k) out.push_back(Smoothed(k));
  alpha_.clear();
  scaled_.clear();
  return out;
}

Eigen::VectorXd FixedLagSmoother::Smoothed(size_t index) const {
  // beta^ over the window, from the newest frame (beta^ = 1) back to `index`, as the
  // batch backward pass computes it (Rabiner eq. 25, scaled).
  const Eigen::Index n = chain_->num_states();
  Eigen::VectorXd beta = Eigen::VectorXd::Ones(n), w(n);
  for (size_t k = alpha_.size() - 1; k > index; --k) {
    w = scaled_[k].array() * beta.array();
    internal::Backward(*chain_, w.data(), beta.data());
    for (Eigen::Index i = 0; i < n; ++i) {
      if (alpha_[k - 1](i) == 0.0) beta(i) = 0.0;
    }
  }
  return alpha_[index].array() * beta.array();
}

std::vector<int32_t> PosteriorDecode(const Posteriors& posteriors) {
  std::vector<int32_t> out(static_cast<size_t>(posteriors.gamma.rows()));
  for (Eigen::Index t = 0; t < posteriors.gamma.rows(); ++t) {
    Eigen::Index best = 0;
    posteriors.gamma.row(t).maxCoeff(&best);
    out[static_cast<size_t>(t)] = static_cast<int32_t>(best);
  }
  return out;
}

namespace {

using internal::Draw;
using internal::DrawIndex;

// The state path shared by every emission: the initial state, then per frame
// the frame's draws (`emit(rng, state, frame)`, frame a row of `columns`
// values) followed by the transition draw. This order of the draws is what
// makes a seed's output reproducible, so it must not change. With exit
// probabilities the sequence ends when the chain exits; without, a draw
// beyond a row's rounded sum keeps the state.
template <class Emit>
SampledSequence SamplePath(const StateChain& chain, int64_t frames, Eigen::Index columns,
                           uint64_t seed, Emit&& emit) {
  if (frames < 1) throw InvalidArgument(fmt::format("{} frames, expected at least 1", frames));
  std::mt19937_64 rng(seed);
  SampledSequence out;
  out.frames.resize(frames, columns);
  Eigen::Index state = DrawIndex(rng, chain.initial());
  for (int64_t t = 0; t < frames; ++t) {
    out.states.push_back(static_cast<int32_t>(state));
    emit(rng, state, out.frames.row(t));
    if (t + 1 == frames) break;
    const Eigen::Index next = Draw(rng, chain.transitions().row(state).transpose());
    if (next == chain.num_states()) {
      if (chain.exit()) break;  // The chain exits: the sequence ends here.
      continue;                 // Rounding of a row sum < 1: stay.
    }
    state = next;
  }
  out.frames.conservativeResize(static_cast<Eigen::Index>(out.states.size()), columns);
  return out;
}

// Every emission samples the same way: the shared path, each frame's values
// drawn by internal::DrawFrame.
template <class E>
SampledSequence SampleHmm(const Hmm<E>& hmm, int64_t frames, uint64_t seed) {
  const E& e = hmm.emission();
  return SamplePath(hmm.chain(), frames, internal::FrameColumns(e), seed,
                    [&e](std::mt19937_64& rng, Eigen::Index state, internal::FrameRow x) {
                      internal::DrawFrame(e, state, rng, x);
                    });
}

}  // namespace

SampledSequence Sample(const Hmm<GaussianDiagEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}
SampledSequence Sample(const Hmm<GaussianMixtureDiagEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}
SampledSequence Sample(const Hmm<GaussianFullEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}
SampledSequence Sample(const Hmm<GaussianMixtureFullEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}
SampledSequence Sample(const Hmm<CategoricalEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}
SampledSequence Sample(const Hmm<ProductCategoricalEmission>& hmm, int64_t frames, uint64_t seed) {
  return SampleHmm(hmm, frames, seed);
}

}  // namespace apprentice::models
