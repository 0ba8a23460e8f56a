// SPDX-License-Identifier: Apache-2.0
#include "apprentice/models/online_viterbi.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "forward_step.h"

namespace apprentice::models {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

void CheckFrame(const StateChain& chain, const Eigen::Ref<const Eigen::VectorXd>& l,
                int64_t frame) {
  const Eigen::Index n = chain.num_states();
  if (l.size() != n) {
    throw InvalidArgument(
        fmt::format("frame has {} log-likelihoods, expected {} (states)", l.size(), n));
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (std::isnan(l(j)) || l(j) == std::numeric_limits<double>::infinity()) {
      throw InvalidArgument(fmt::format(
          "frame {}, state {}: log-likelihood {}, expected a number < +inf", frame, j, l(j)));
    }
  }
}

// log A as the batch Viterbi takes it (hmm.cc): std::log per entry in the
// fixed-size kernels, Eigen's array log in the general dense loop, so the
// deltas are bit-identical to the batch ones. Empty for sparse chains (they
// use the chain's col_log_values, as ViterbiSparse does).
LogLikelihoodMatrix LogTransitions(const StateChain& chain) {
  if (chain.uses_sparse_kernels()) return {};
  if (internal::UsesFixedKernels(chain))
    return chain.transitions().unaryExpr([](double a) { return std::log(a); });
  // Into the same row-major type as there: a column-major copy took another
  // path through Eigen's log and differed in last bits (the windowed test).
  return chain.transitions().array().log();
}

// delta_t(j) = max_i delta_{t-1}(i) + log A_ij + L_tj (Rabiner eq. 33, in logs),
// predecessors ascending with a strict '>': ties to the lowest predecessor and
// the same maximum as every batch kernel (hmm.cc ViterbiDense, ViterbiKernel,
// ViterbiSparse). Returns false when no state is reachable.
bool ViterbiStep(const StateChain& chain, const LogLikelihoodMatrix& log_a,
                 const Eigen::VectorXd& prev, const double* l, Eigen::VectorXd& next,
                 int32_t* back) {
  const Eigen::Index n = chain.num_states();
  bool reachable = false;
  if (chain.uses_sparse_kernels()) {
    const SparseTransitions& s = chain.sparse_transitions();
    for (Eigen::Index j = 0; j < n; ++j) {
      double b = kNegInf;
      int32_t from = 0;
      for (int32_t k = s.col_offsets[j]; k < s.col_offsets[j + 1]; ++k) {
        const double c = prev(s.col_sources[k]) + s.col_log_values[k];
        if (c > b) {
          b = c;
          from = s.col_sources[k];
        }
      }
      back[j] = from;
      next(j) = b + l[j];
      reachable = reachable || next(j) > kNegInf;
    }
    return reachable;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    double b = kNegInf;
    int32_t from = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = prev(i) + log_a(i, j);
      if (c > b) {
        b = c;
        from = static_cast<int32_t>(i);
      }
    }
    back[j] = from;
    next(j) = b + l[j];
    reachable = reachable || next(j) > kNegInf;
  }
  return reachable;
}

// The first frame's delta from a prior (log prior + L_0, as the batch Viterbi).
Eigen::VectorXd FirstDelta(const Eigen::VectorXd& prior,
                           const Eigen::Ref<const Eigen::VectorXd>& l) {
  return prior.array().log() + l.array();
}

}  // namespace

FixedLagViterbi::FixedLagViterbi(const StateChain& chain, int64_t lag)
    : chain_(&chain), lag_(lag), log_transitions_(LogTransitions(chain)) {
  if (lag < 0) throw InvalidArgument(fmt::format("lag {}, expected ≥ 0", lag));
  Reset();
}

void FixedLagViterbi::Reset() {
  delta_.resize(num_states());
  next_.resize(num_states());
  next_back_.assign(static_cast<size_t>(num_states()), 0);
  back_.clear();
  frames_ = 0;
}

const int32_t* FixedLagViterbi::BackRow(int64_t t) const {
  return back_.data() + ((t - 1) % lag_) * num_states();
}

int32_t FixedLagViterbi::Backtrack(int32_t state, int64_t to) const {
  for (int64_t t = frames_ - 1; t > to; --t) state = BackRow(t)[state];
  return state;
}

std::optional<int32_t> FixedLagViterbi::Push(
    const Eigen::Ref<const Eigen::VectorXd>& frame_loglik) {
  CheckFrame(*chain_, frame_loglik, frames_);
  const int64_t t = frames_;
  if (t == 0) {
    next_ = FirstDelta(chain_->initial(), frame_loglik);
    if (!(next_.maxCoeff() > kNegInf)) {
      throw InvalidArgument("frame 0 has probability 0 under the model");
    }
  } else {
    const Eigen::VectorXd l = frame_loglik;  // Contiguous copy (a Ref may be strided).
    if (!ViterbiStep(*chain_, log_transitions_, delta_, l.data(), next_, next_back_.data())) {
      throw InvalidArgument(fmt::format("frame {} has probability 0 under the model", t));
    }
    // Keep frame t's backpointers when a backtrack will need them: the ring
    // holds frames t - lag + 1 .. t, grown until it has lag rows.
    if (lag_ > 0) {
      const auto n = static_cast<size_t>(num_states());
      if (t - 1 < lag_) {
        back_.insert(back_.end(), next_back_.begin(), next_back_.end());
      } else {
        std::copy(next_back_.begin(), next_back_.end(),
                  back_.begin() + static_cast<std::ptrdiff_t>(((t - 1) % lag_) * n));
      }
    }
  }
  delta_.swap(next_);
  frames_ += 1;
  if (t < lag_) return std::nullopt;
  Eigen::Index best = 0;
  delta_.maxCoeff(&best);  // Eigen's maxCoeff keeps the first maximum: ties to the lowest state.
  return Backtrack(static_cast<int32_t>(best), t - lag_);
}

double FixedLagViterbi::log_probability() const {
  return frames_ == 0 ? kNegInf : delta_.maxCoeff();
}

std::vector<int32_t> FixedLagViterbi::BestPath() const {
  if (frames_ == 0) throw InvalidArgument("no frame to decode, expected at least one");
  Eigen::VectorXd final_delta = delta_;
  if (chain_->exit()) final_delta.array() += chain_->exit()->array().log();
  Eigen::Index last = 0;
  if (!(final_delta.maxCoeff(&last) > kNegInf)) {
    throw InvalidArgument(fmt::format(
        "no path ends at frame {}: every reachable state has exit probability 0", frames_ - 1));
  }
  const int64_t first = std::max<int64_t>(0, frames_ - lag_);
  std::vector<int32_t> out(static_cast<size_t>(frames_ - first));
  auto state = static_cast<int32_t>(last);
  for (int64_t t = frames_ - 1; t >= first; --t) {
    out[static_cast<size_t>(t - first)] = state;
    if (t > first) state = BackRow(t)[state];
  }
  return out;
}

std::vector<int32_t> FixedLagViterbi::Finish() {
  std::vector<int32_t> out = BestPath();
  Reset();
  return out;
}

WindowedViterbi::WindowedViterbi(const StateChain& chain, int64_t window)
    : chain_(&chain), window_(window), before_(chain) {
  if (window < 1) throw InvalidArgument(fmt::format("window {}, expected ≥ 1", window));
  // The chain Push rebuilds while the window has not slid: the prior is then
  // the initial distribution.
  prefix_chain_ = std::make_shared<const StateChain>(chain.initial(), chain.transitions(),
                                                     std::nullopt, chain.kernel());
  Reset();
}

void WindowedViterbi::Reset() {
  before_.Reset();
  frames_buffer_.resize(0, chain_->num_states());
  prior_ = chain_->initial();
  prefix_.emplace(*prefix_chain_, window_);
  path_ = ViterbiPath{};
  frames_ = 0;
}

const ViterbiPath& WindowedViterbi::Push(const Eigen::Ref<const Eigen::VectorXd>& frame_loglik) {
  CheckFrame(*chain_, frame_loglik, frames_);
  const Eigen::Index n = chain_->num_states();
  const int64_t t = frames_;
  // The window after this frame: s..t.
  const int64_t start = std::max<int64_t>(0, t - window_ + 1);
  const auto impossible = [&] {
    return InvalidArgument(
        fmt::format("frame {} has probability 0 under the model (window from frame {})", t, start));
  };
  if (start == 0) {
    // The window is the prefix 0..t and its run the same decoder for every
    // t: push only the new frame (a failed Push leaves the decoder unchanged).
    try {
      prefix_->Push(frame_loglik);
    } catch (const InvalidArgument&) {
      throw impossible();
    }
    // No exits and a reachable frame: BestPath cannot throw.
    path_.states = prefix_->BestPath();
    path_.log_probability = prefix_->log_probability();
    frames_buffer_.conservativeResize(t + 1, n);
    frames_buffer_.row(t) = frame_loglik.transpose();
    frames_ += 1;
    return path_;
  }
  prefix_.reset();  // The window slides from now on (until Reset).
  ForwardFilter before = before_;
  // When it slides, the frame leaving it (s - 1) joins the filter, whose
  // one-step prediction is the new prior.
  before.Push(frames_buffer_.row((start - 1) % window_).transpose());
  // P(state at s | x_0..s-1) = alpha^_{s-1} A, renormalised so that rounding
  // keeps it a distribution.
  Eigen::VectorXd prior = chain_->transitions().transpose() * before.state_probabilities();
  prior /= prior.sum();
  // Rebuild the window's run: a chain with the prior as its initial
  // distribution, then one full backtrack (lag = window).
  const StateChain window_chain(prior, chain_->transitions(), std::nullopt, chain_->kernel());
  FixedLagViterbi decoder(window_chain, window_);
  const auto row = [&](int64_t k) -> Eigen::VectorXd {
    return k == t ? Eigen::VectorXd(frame_loglik) : frames_buffer_.row(k % window_).transpose();
  };
  for (int64_t k = start; k < t; ++k) decoder.Push(row(k));
  // The window's earlier frames are reachable from the prior (its support is
  // every state the history allows), so only the new frame can fail.
  try {
    decoder.Push(row(t));
  } catch (const InvalidArgument&) {
    throw impossible();
  }
  ViterbiPath path;
  path.log_probability = decoder.log_probability();
  path.states = decoder.Finish();
  // Commit.
  if (frames_buffer_.rows() < std::min<int64_t>(window_, t + 1)) {
    frames_buffer_.conservativeResize(frames_buffer_.rows() + 1, n);
  }
  frames_buffer_.row(t % window_) = frame_loglik.transpose();
  before_ = std::move(before);
  prior_ = std::move(prior);
  path_ = std::move(path);
  frames_ += 1;
  return path_;
}

}  // namespace apprentice::models
