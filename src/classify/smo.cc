// SPDX-License-Identifier: Apache-2.0
#include "smo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "apprentice/core/error.h"

namespace apprentice::classify::smo {

KernelRows::KernelRows(FrameMatrix x, double gamma, double cache_mb) : x_(x), gamma_(gamma) {
  const Eigen::Index l = x_.rows();
  norms_ = x_.rowwise().squaredNorm();
  const double row_bytes = static_cast<double>(std::max<Eigen::Index>(l, 1)) * sizeof(float);
  const double fit = std::floor(std::max(cache_mb, 0.0) * 1024.0 * 1024.0 / row_bytes);
  capacity_ = std::min<Eigen::Index>(
      l, std::max<Eigen::Index>(2, static_cast<Eigen::Index>(std::min(fit, 1e12))));
  data_.resize(static_cast<size_t>(capacity_));
  slot_of_row_.assign(static_cast<size_t>(l), -1);
  row_of_slot_.assign(static_cast<size_t>(capacity_), -1);
  prev_.assign(static_cast<size_t>(capacity_), -1);
  next_.assign(static_cast<size_t>(capacity_), -1);
  scratch_.resize(l);
  xi_.resize(x_.cols());
}

void KernelRows::Touch(Eigen::Index slot) {
  if (head_ == slot) return;
  // Unlink (if linked), then push to the front.
  const Eigen::Index p = prev_[slot], n = next_[slot];
  if (p != -1) next_[p] = n;
  if (n != -1) prev_[n] = p;
  if (tail_ == slot) tail_ = p;
  prev_[slot] = -1;
  next_[slot] = head_;
  if (head_ != -1) prev_[head_] = slot;
  head_ = slot;
  if (tail_ == -1) tail_ = slot;
}

const float* KernelRows::Row(Eigen::Index i) {
  const Eigen::Index l = x_.rows();
  Eigen::Index slot = slot_of_row_[i];
  if (slot == -1) {
    if (used_ < capacity_) {
      slot = used_++;
      data_[static_cast<size_t>(slot)] =
          std::make_unique_for_overwrite<float[]>(static_cast<size_t>(l));
    } else {
      slot = tail_;  // least recently used
      slot_of_row_[row_of_slot_[slot]] = -1;
    }
    row_of_slot_[slot] = i;
    slot_of_row_[i] = slot;
    // ||x_i - x_j||^2 = |x_i|^2 + |x_j|^2 - 2 x_i.x_j, clamped at 0 (cancellation).
    xi_ = x_.row(i).transpose();
    scratch_.noalias() = x_ * xi_;
    scratch_ = ((norms_.array() + norms_[i] - 2.0 * scratch_.array()).max(0.0) * -gamma_).exp();
    float* row = data_[static_cast<size_t>(slot)].get();
    for (Eigen::Index j = 0; j < l; ++j) row[j] = static_cast<float>(scratch_[j]);
    ++computed_;
  }
  Touch(slot);
  return data_[static_cast<size_t>(slot)].get();
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTau = 1e-12;  // libsvm's TAU
enum Status : int8_t { kLower = 0, kUpper = 1, kFree = 2 };

// libsvm's Solver for C-SVC (Cp = Cn = C, p = -e), with the active set as an
// index list instead of libsvm's physical swaps (our rows are full length and
// shared across the C path, so they are never permuted). Internally the
// gradient is kept as yg_t = y_t G_t (and G_bar likewise): every test of
// libsvm's WSS and shrinking reads y_t G_t, and the update becomes
// yg_t += y_i da_i K_it + y_j da_j K_jt. The search for i of the next step
// (the maximal -yg over I_up) runs inside that update loop, in the same
// index order, so it selects what libsvm's separate pass would.
class Solver {
 public:
  Solver(KernelRows& k, const std::vector<int8_t>& y, double c, double eps, bool shrinking)
      : k_(k), l_(k.size()), c_(c), eps_(eps), shrinking_(shrinking) {
    y_.resize(l_);
    for (Eigen::Index i = 0; i < l_; ++i) y_[i] = y[static_cast<size_t>(i)] > 0 ? 1.0 : -1.0;
    status_.resize(static_cast<size_t>(l_));
    up_.resize(static_cast<size_t>(l_));
    low_.resize(static_cast<size_t>(l_));
    active_.resize(static_cast<size_t>(l_));
    for (Eigen::Index i = 0; i < l_; ++i) active_[static_cast<size_t>(i)] = i;
    in_active_.assign(static_cast<size_t>(l_), 1);
  }

  void Start(const Solution* start) {
    if (start == nullptr) {
      alpha_ = Eigen::VectorXd::Zero(l_);
      yg_ = -y_;
      yg_bar_ = Eigen::VectorXd::Zero(l_);
    } else {
      APPRENTICE_DEMAND(start->alpha.size() == l_ && start->c > 0);
      const double r = c_ / start->c;
      alpha_.resize(l_);
      for (Eigen::Index i = 0; i < l_; ++i) {
        const double a = start->alpha[i];
        alpha_[i] = a >= start->c ? c_ : (a <= 0 ? 0.0 : r * a);
      }
      // G = Q (r alpha) - e = r (G0 + e) - e; G_bar = sum_{upper} C Q_i scales by r.
      yg_ = (r * start->gradient.array() + (r - 1.0)).matrix().cwiseProduct(y_);
      yg_bar_ = r * start->g_bar.cwiseProduct(y_);
    }
    for (Eigen::Index i = 0; i < l_; ++i) UpdateStatus(i);
  }

  Solution Run() {
    const int64_t max_iter = std::max<int64_t>(10000000, 100 * static_cast<int64_t>(l_));
    int64_t counter = std::min<int64_t>(l_, 1000) + 1;
    int64_t iter = 0;
    while (iter < max_iter) {
      if (--counter == 0) {
        counter = std::min<int64_t>(l_, 1000);
        if (shrinking_) Shrink();
      }
      Eigen::Index i = -1, j = -1;
      if (SelectWorkingSet(i, j)) {
        ReconstructGradient();
        ActivateAll();
        if (SelectWorkingSet(i, j)) break;
        counter = 1;  // shrink at the next iteration
      }
      ++iter;
      Step(i, j);
    }
    if (static_cast<Eigen::Index>(active_.size()) < l_) {
      ReconstructGradient();
      ActivateAll();
    }
    Solution s;
    s.rho = Rho();
    s.alpha = std::move(alpha_);
    s.gradient = yg_.cwiseProduct(y_);
    s.g_bar = yg_bar_.cwiseProduct(y_);
    s.c = c_;
    s.iterations = iter;
    return s;
  }

 private:
  KernelRows& k_;
  Eigen::Index l_;
  double c_, eps_;
  bool shrinking_, unshrink_ = false;
  Eigen::VectorXd y_, alpha_, yg_, yg_bar_;
  std::vector<int8_t> status_;
  std::vector<int8_t> up_, low_;  // t in I_up (alpha_t may move up along y_t), I_low
  std::vector<Eigen::Index> active_;
  std::vector<int8_t> in_active_;
  // The i of the next step, found during the last update (valid = over the
  // current active set).
  bool next_valid_ = false;
  double next_gmax_ = -kInf;
  Eigen::Index next_i_ = -1;

  bool Upper(Eigen::Index i) const { return status_[static_cast<size_t>(i)] == kUpper; }
  bool Lower(Eigen::Index i) const { return status_[static_cast<size_t>(i)] == kLower; }
  bool Free(Eigen::Index i) const { return status_[static_cast<size_t>(i)] == kFree; }
  void UpdateStatus(Eigen::Index i) {
    const auto u = static_cast<size_t>(i);
    status_[u] = alpha_[i] >= c_ ? kUpper : (alpha_[i] <= 0 ? kLower : kFree);
    // I_up = {y = +1, not upper} u {y = -1, not lower}; I_low the converse.
    up_[u] = y_[i] > 0 ? !Upper(i) : !Lower(i);
    low_[u] = y_[i] > 0 ? !Lower(i) : !Upper(i);
  }
  bool AllActive() const { return static_cast<Eigen::Index>(active_.size()) == l_; }

  void ActivateAll() {
    if (AllActive()) return;
    active_.resize(static_cast<size_t>(l_));
    for (Eigen::Index i = 0; i < l_; ++i) active_[static_cast<size_t>(i)] = i;
    std::fill(in_active_.begin(), in_active_.end(), 1);
    next_valid_ = false;
  }

  // libsvm's select_working_set (WSS 3 of Fan, Chen & Lin 2005). Returns
  // true when the maximal violation is below eps (optimal).
  bool SelectWorkingSet(Eigen::Index& out_i, Eigen::Index& out_j) {
    double gmax = -kInf, gmax2 = -kInf;
    Eigen::Index gmax_idx = -1, gmin_idx = -1;
    // The best -(grad_diff^2) / quad so far as the fraction -num / den
    // (den > 0), compared by cross-multiplication: no division per candidate.
    double best_num = -1.0, best_den = 1.0;  // best_num < 0: no candidate yet
    if (next_valid_) {
      gmax = next_gmax_;
      gmax_idx = next_i_;
    } else {
      for (Eigen::Index t : active_) {
        if (up_[static_cast<size_t>(t)] && -yg_[t] >= gmax) {
          gmax = -yg_[t];
          gmax_idx = t;
        }
      }
    }
    next_valid_ = false;
    const float* ki = gmax_idx != -1 ? k_.Row(gmax_idx) : nullptr;
    for (Eigen::Index j : active_) {
      if (!low_[static_cast<size_t>(j)]) continue;
      const double grad_diff = gmax + yg_[j];
      if (yg_[j] >= gmax2) gmax2 = yg_[j];
      if (grad_diff > 0) {
        // QD_i + QD_j - 2 y_i Q_ij = 2 - 2 K_ij for both signs (K_ii = 1).
        double quad = 2.0 - 2.0 * static_cast<double>(ki[j]);
        if (!(quad > 0)) quad = kTau;
        const double num = grad_diff * grad_diff;
        // libsvm's obj_diff <= obj_diff_min, i.e. num / quad >= best_num / best_den.
        if (best_num < 0 || num * best_den >= best_num * quad) {
          gmin_idx = j;
          best_num = num;
          best_den = quad;
        }
      }
    }
    if (gmax + gmax2 < eps_ || gmin_idx == -1) return true;
    out_i = gmax_idx;
    out_j = gmin_idx;
    return false;
  }

  // libsvm's two-variable update with its clipping to the box.
  void Step(Eigen::Index i, Eigen::Index j) {
    const float* ki = k_.Row(i);
    const float* kj = k_.Row(j);  // capacity >= 2: row i stays cached
    const double old_i = alpha_[i], old_j = alpha_[j];
    const double c = c_;
    double quad = 2.0 - 2.0 * static_cast<double>(ki[j]);
    if (quad <= 0) quad = kTau;
    double& ai = alpha_[i];
    double& aj = alpha_[j];
    const double gi = yg_[i] * y_[i], gj = yg_[j] * y_[j];
    if (y_[i] != y_[j]) {
      const double delta = (-gi - gj) / quad;
      const double diff = ai - aj;
      ai += delta;
      aj += delta;
      if (diff > 0) {
        if (aj < 0) {
          aj = 0;
          ai = diff;
        }
      } else if (ai < 0) {
        ai = 0;
        aj = -diff;
      }
      if (diff > 0) {  // diff > C_i - C_j with C_i = C_j
        if (ai > c) {
          ai = c;
          aj = c - diff;
        }
      } else if (aj > c) {
        aj = c;
        ai = c + diff;
      }
    } else {
      const double delta = (gi - gj) / quad;
      const double sum = ai + aj;
      ai -= delta;
      aj += delta;
      // libsvm clips a_i, then a_j, keeping a_i + a_j = sum.
      auto clip = [&](double& first, double& second) {
        if (sum > c) {
          if (first > c) {
            first = c;
            second = sum - c;
          }
        } else if (second < 0) {
          second = 0;
          first = sum;
        }
      };
      clip(ai, aj);
      clip(aj, ai);
    }
    const double di = y_[i] * (ai - old_i), dj = y_[j] * (aj - old_j);
    // The new status of i and j first: the fused search below reads I_up.
    const bool i_was_upper = Upper(i), j_was_upper = Upper(j);
    UpdateStatus(i);
    UpdateStatus(j);
    double gmax = -kInf;
    Eigen::Index gmax_idx = -1;
    auto update = [&](Eigen::Index t) {
      yg_[t] += di * static_cast<double>(ki[t]) + dj * static_cast<double>(kj[t]);
      if (up_[static_cast<size_t>(t)] && -yg_[t] >= gmax) {
        gmax = -yg_[t];
        gmax_idx = t;
      }
    };
    if (AllActive()) {
      for (Eigen::Index t = 0; t < l_; ++t) update(t);
    } else {
      for (Eigen::Index t : active_) update(t);
    }
    next_valid_ = true;
    next_gmax_ = gmax;
    next_i_ = gmax_idx;
    UpdateGBar(i, i_was_upper, ki);
    UpdateGBar(j, j_was_upper, kj);
  }

  void UpdateGBar(Eigen::Index i, bool was_upper, const float* ki) {
    if (was_upper == Upper(i)) return;
    // G_bar_t += +-C Q_it, i.e. yG_bar_t += +-C y_i K_it.
    const double w = (was_upper ? -c_ : c_) * y_[i];
    for (Eigen::Index t = 0; t < l_; ++t) yg_bar_[t] += w * static_cast<double>(ki[t]);
  }

  // libsvm's reconstruct_gradient: G of the inactive indices from G_bar and
  // the free alphas.
  void ReconstructGradient() {
    if (AllActive()) return;
    std::vector<Eigen::Index> inactive;
    for (Eigen::Index t = 0; t < l_; ++t) {
      if (!in_active_[static_cast<size_t>(t)]) inactive.push_back(t);
    }
    for (Eigen::Index t : inactive) yg_[t] = yg_bar_[t] - y_[t];
    std::vector<Eigen::Index> free;
    for (Eigen::Index t : active_) {
      if (Free(t)) free.push_back(t);
    }
    // Rows of the inactive indices or of the free active ones, whichever are fewer.
    if (inactive.size() < free.size()) {
      for (Eigen::Index i : inactive) {
        const float* ki = k_.Row(i);
        double sum = 0;
        for (Eigen::Index j : free) sum += alpha_[j] * y_[j] * static_cast<double>(ki[j]);
        yg_[i] += sum;
      }
    } else {
      for (Eigen::Index i : free) {
        const float* ki = k_.Row(i);
        const double w = alpha_[i] * y_[i];
        for (Eigen::Index j : inactive) yg_[j] += w * static_cast<double>(ki[j]);
      }
    }
  }

  // libsvm's do_shrinking, in terms of yg: gmax1 = max over I_up of -yg,
  // gmax2 = max over I_low of yg; an index outside I_up (at its bound for
  // moving up) goes when -yg > gmax1, one outside I_low when yg > gmax2.
  void Shrink() {
    next_valid_ = false;
    double gmax1 = -kInf, gmax2 = -kInf;
    for (Eigen::Index i : active_) {
      if (up_[static_cast<size_t>(i)]) gmax1 = std::max(gmax1, -yg_[i]);
      if (low_[static_cast<size_t>(i)]) gmax2 = std::max(gmax2, yg_[i]);
    }
    if (!unshrink_ && gmax1 + gmax2 <= eps_ * 10) {
      unshrink_ = true;
      ReconstructGradient();
      ActivateAll();
    }
    std::vector<Eigen::Index> kept;
    kept.reserve(active_.size());
    for (Eigen::Index i : active_) {
      const auto u = static_cast<size_t>(i);
      const bool shrunk = (!up_[u] && -yg_[i] > gmax1) || (!low_[u] && yg_[i] > gmax2);
      if (shrunk) {
        in_active_[u] = 0;
      } else {
        kept.push_back(i);
      }
    }
    active_ = std::move(kept);
  }

  // libsvm's calculate_rho (all indices active).
  double Rho() const {
    int64_t nr_free = 0;
    double ub = kInf, lb = -kInf, sum_free = 0;
    for (Eigen::Index i = 0; i < l_; ++i) {
      const double yg = yg_[i];
      if (Upper(i)) {
        if (y_[i] < 0) {
          ub = std::min(ub, yg);
        } else {
          lb = std::max(lb, yg);
        }
      } else if (Lower(i)) {
        if (y_[i] > 0) {
          ub = std::min(ub, yg);
        } else {
          lb = std::max(lb, yg);
        }
      } else {
        ++nr_free;
        sum_free += yg;
      }
    }
    return nr_free > 0 ? sum_free / static_cast<double>(nr_free) : (ub + lb) / 2;
  }
};

}  // namespace

Solution Solve(KernelRows& kernel, const std::vector<int8_t>& y, double c, double eps,
               bool shrinking, const Solution* start) {
  APPRENTICE_DEMAND(static_cast<Eigen::Index>(y.size()) == kernel.size() && c > 0);
  Solver solver(kernel, y, c, eps, shrinking);
  solver.Start(start);
  return solver.Run();
}

double DualObjective(KernelRows& kernel, const std::vector<int8_t>& y,
                     const Eigen::VectorXd& alpha) {
  const Eigen::Index l = kernel.size();
  double quad = 0, lin = 0;
  for (Eigen::Index i = 0; i < l; ++i) {
    if (alpha[i] == 0) continue;
    const float* ki = kernel.Row(i);
    const double yi = y[static_cast<size_t>(i)] > 0 ? 1.0 : -1.0;
    for (Eigen::Index j = 0; j < l; ++j) {
      const double yj = y[static_cast<size_t>(j)] > 0 ? 1.0 : -1.0;
      quad += alpha[i] * alpha[j] * yi * yj * static_cast<double>(ki[j]);
    }
    lin += alpha[i];
  }
  return 0.5 * quad - lin;
}

}  // namespace apprentice::classify::smo
