// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

namespace {

// section 3.2.3 does not say when a hand "stays" in an area; 5 cm/s is slower than
// any transport motion of the demonstrator and faster than tracker jitter
// (docs/pbd.md section 4.3, "Locations").
constexpr double kDwellSpeed = 0.05;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// One variable's shares at its distinct times: columns = times, rows = ops.
struct VariableShares {
  std::vector<double> times;
  Eigen::MatrixXd initial;
  Eigen::MatrixXd transition;
};

void CheckSequence(const std::string& name, const SymbolSequence& seq, int32_t vocabulary) {
  if (seq.times.size() != seq.symbols.size()) {
    throw InvalidArgument(
        fmt::format("variable {}: expected as many times as symbols ({}), found {}", name,
                    seq.symbols.size(), seq.times.size()));
  }
  for (size_t i = 0; i < seq.size(); ++i) {
    if (seq.symbols[i] < 0 || seq.symbols[i] >= vocabulary) {
      throw InvalidArgument(fmt::format(
          "variable {}: expected symbol ids in [0, {}) (the model's vocabulary), found {} at "
          "index {}",
          name, vocabulary, seq.symbols[i], i));
    }
    if (!std::isfinite(seq.times[i]) || (i > 0 && seq.times[i] < seq.times[i - 1])) {
      throw InvalidArgument(
          fmt::format("variable {}: expected finite non-decreasing times, found {} at index {}",
                      name, seq.times[i], i));
    }
  }
}

// seed 003 Algorithm 1 lines 11-15 for one variable, with our normalisation over the
// operations (each column sums to 1) and the averaging of symbols that share
// a time.
void ComputeShares(const ObjectModel& model, size_t var, int order, const SymbolSequence& seq,
                   VariableShares& out) {
  const int32_t ops = model.num_operations();
  std::vector<const MarkovModel*> markov(static_cast<size_t>(ops));
  for (int32_t op = 0; op < ops; ++op)
    markov[static_cast<size_t>(op)] = &model.markov(op, var, order);
  const std::span<const int32_t> symbols(seq.symbols);
  // Distinct times.
  out.times.clear();
  for (double t : seq.times) {
    if (out.times.empty() || t != out.times.back()) out.times.push_back(t);
  }
  const auto m = static_cast<Eigen::Index>(out.times.size());
  out.initial.setZero(ops, m);
  out.transition.setZero(ops, m);
  std::vector<double> start(static_cast<size_t>(ops)), transition(static_cast<size_t>(ops));
  Eigen::Index column = -1;
  int run = 0;
  for (size_t s = 0; s < seq.size(); ++s) {
    if (s == 0 || seq.times[s] != seq.times[s - 1]) {
      if (run > 1) {
        out.initial.col(column) /= run;
        out.transition.col(column) /= run;
      }
      ++column;
      run = 0;
    }
    ++run;
    double start_sum = 0, transition_sum = 0;
    for (int32_t op = 0; op < ops; ++op) {
      const MarkovModel& mm = *markov[static_cast<size_t>(op)];
      start[static_cast<size_t>(op)] = mm.StartProbability(symbols, s);
      transition[static_cast<size_t>(op)] = mm.TransitionProbability(symbols, s);
      start_sum += start[static_cast<size_t>(op)];
      transition_sum += transition[static_cast<size_t>(op)];
    }
    // Smoothing alpha > 0 makes every probability positive, so the sums are too.
    APPRENTICE_DEMAND(start_sum > 0 && transition_sum > 0);
    for (int32_t op = 0; op < ops; ++op) {
      out.initial(op, column) += start[static_cast<size_t>(op)] / start_sum;
      out.transition(op, column) += transition[static_cast<size_t>(op)] / transition_sum;
    }
  }
  if (run > 1) {
    out.initial.col(column) /= run;
    out.transition.col(column) /= run;
  }
}

// Lines 19-24: adds weight x (the shares interpolated at every t) to the
// timelines. Linear between a variable's times, constant outside them.
void AddInterpolated(const VariableShares& v, double weight, Timelines& out) {
  const size_t m = v.times.size();
  size_t k = 0;  // v.times[k] <= t < v.times[k + 1] once t passes v.times[0]
  for (size_t i = 0; i < out.times.size(); ++i) {
    const double t = out.times[i];
    const auto col = static_cast<Eigen::Index>(i);
    while (k + 1 < m && v.times[k + 1] <= t) ++k;
    if (t <= v.times.front() || k + 1 >= m) {
      const auto src = static_cast<Eigen::Index>(t <= v.times.front() ? 0 : m - 1);
      out.initial.col(col) += weight * v.initial.col(src);
      out.transition.col(col) += weight * v.transition.col(src);
      continue;
    }
    const double u = (t - v.times[k]) / (v.times[k + 1] - v.times[k]);
    const auto a = static_cast<Eigen::Index>(k);
    out.initial.col(col) += weight * ((1 - u) * v.initial.col(a) + u * v.initial.col(a + 1));
    out.transition.col(col) +=
        weight * ((1 - u) * v.transition.col(a) + u * v.transition.col(a + 1));
  }
}

void CheckOptions(const SegmentOptions& o) {
  if (o.window < 1) {
    throw InvalidArgument(
        fmt::format("segment window: expected an integer >= 1, found {}", o.window));
  }
  if (!std::isfinite(o.threshold)) {
    throw InvalidArgument(
        fmt::format("segment threshold: expected a finite number, found {}", o.threshold));
  }
  if (o.max_order < 0) {
    throw InvalidArgument(
        fmt::format("segment max_order: expected an integer >= 0, found {}", o.max_order));
  }
  if (o.order < 0) {
    throw InvalidArgument(fmt::format(
        "segment order: expected an integer >= 0 (0 = choose by GCV), found {}", o.order));
  }
}

void CheckTimelines(const Timelines& t) {
  const auto n = static_cast<Eigen::Index>(t.times.size());
  if (n == 0) throw InvalidArgument("timelines: expected at least one time, found none");
  if (t.initial.rows() < 1 || t.initial.rows() != t.transition.rows()) {
    throw InvalidArgument(fmt::format(
        "timelines: expected the same number (>= 1) of initial and transition curves, found {} "
        "and {}",
        t.initial.rows(), t.transition.rows()));
  }
  if (t.initial.cols() != n || t.transition.cols() != n) {
    throw InvalidArgument(fmt::format(
        "timelines: expected {} columns (one per time), found {} initial and {} transition", n,
        t.initial.cols(), t.transition.cols()));
  }
  if (!t.initial.allFinite() || !t.transition.allFinite()) {
    throw InvalidArgument("timelines: expected finite probabilities, found NaN or infinity");
  }
}

int MaxSegmentOrder(Eigen::Index n, const SegmentOptions& o) {
  // <= (n - 1)/2 keeps at least half the points as residual degrees of
  // freedom: GCV's denominator (n - p - 1)^2 stays >= (n/2)^2, and the fit
  // cannot chase every point of a short live window.
  const auto cap = static_cast<int>((n - 1) / 2);
  return std::min(o.order > 0 ? o.order : o.max_order, cap);
}

}  // namespace

Timelines ComputeTimelines(const ObjectModel& model, const PrimitiveRecording& recording) {
  const std::vector<std::string>& variables = model.variables();
  const std::vector<VariableSetting>& settings = model.settings();
  const std::vector<double> weights = model.NormalisedWeights();
  const int32_t ops = model.num_operations();
  // The axis: every modelled variable with symbols, whatever its weight.
  std::vector<const SymbolSequence*> sequences(variables.size(), nullptr);
  Timelines out;
  size_t total = 0;
  for (size_t j = 0; j < variables.size(); ++j) {
    const SymbolSequence& seq = recording.variable(variables[j]);
    CheckSequence(variables[j], seq, model.markov(0, j, settings[j].order).vocabulary_size());
    sequences[j] = &seq;
    total += seq.size();
  }
  out.times.reserve(total);
  double used_weight = 0;
  for (size_t j = 0; j < variables.size(); ++j) {
    out.times.insert(out.times.end(), sequences[j]->times.begin(), sequences[j]->times.end());
    if (sequences[j]->size() > 0) used_weight += weights[j];
  }
  std::sort(out.times.begin(), out.times.end());
  out.times.erase(std::unique(out.times.begin(), out.times.end()), out.times.end());
  if (used_weight <= 0) {
    throw InvalidArgument(fmt::format(
        "recording {}: expected symbols in at least one modelled variable with a non-zero weight "
        "({}), found none",
        QuoteFound(recording.id), JoinNames(variables)));
  }
  const auto n = static_cast<Eigen::Index>(out.times.size());
  out.initial.setZero(ops, n);
  out.transition.setZero(ops, n);
  VariableShares shares;
  for (size_t j = 0; j < variables.size(); ++j) {
    if (sequences[j]->size() == 0 || weights[j] <= 0) continue;
    ComputeShares(model, j, settings[j].order, *sequences[j], shares);
    // Renormalised over the variables that contribute, so that every column
    // of the timelines still sums to 1.
    AddInterpolated(shares, weights[j] / used_weight, out);
  }
  return out;
}

void FindCurveMaxima(const Eigen::Ref<const Eigen::RowVectorXd>& curve,
                     std::vector<Eigen::Index>& maxima) {
  // Line 31: runs of equal values, each compared with its outer neighbours.
  maxima.clear();
  const Eigen::Index n = curve.size();
  Eigen::Index i = 0;
  while (i < n) {
    Eigen::Index j = i;
    while (j + 1 < n && curve(j + 1) == curve(i)) ++j;
    const bool left = i == 0 || curve(i - 1) < curve(i);
    const bool right = j == n - 1 || curve(j + 1) < curve(i);
    const bool has_neighbour = i > 0 || j < n - 1;
    if (left && right && has_neighbour) maxima.push_back(i);
    i = j + 1;
  }
}

PolynomialFit MakeSegmentFit(std::span<const double> times, const SegmentOptions& options) {
  CheckOptions(options);
  const auto n = static_cast<Eigen::Index>(times.size());
  if (n == 0) throw InvalidArgument("timelines: expected at least one time, found none");
  return PolynomialFit(times, MaxSegmentOrder(n, options));
}

Segmentation Segment(const Timelines& timelines, double end_s, const SegmentOptions& options) {
  CheckTimelines(timelines);
  return Segment(timelines, MakeSegmentFit(timelines.times, options), end_s, options);
}

Segmentation Segment(const Timelines& timelines, const PolynomialFit& fit, double end_s,
                     const SegmentOptions& options) {
  CheckOptions(options);
  CheckTimelines(timelines);
  const auto n = static_cast<Eigen::Index>(timelines.times.size());
  if (fit.num_points() != n || fit.t_min() != timelines.times.front() ||
      fit.t_max() != timelines.times.back()) {
    throw InvalidArgument(fmt::format(
        "segment: expected a polynomial fit of the timelines' axis ({} times in [{}, {}]), found "
        "one of {} times in [{}, {}]",
        n, timelines.times.front(), timelines.times.back(), fit.num_points(), fit.t_min(),
        fit.t_max()));
  }
  if (!std::isfinite(end_s) || end_s < timelines.times.back()) {
    throw InvalidArgument(
        fmt::format("segment end: expected a finite time >= the last time {}, found {}",
                    timelines.times.back(), end_s));
  }
  const Eigen::Index ops = timelines.initial.rows();
  // Lines 27-30: one order for all 2 x ops curves, so initial and transition
  // curves are smoothed alike and stay comparable across operations.
  Eigen::MatrixXd curves(2 * ops, n);
  curves.topRows(ops) = timelines.initial;
  curves.bottomRows(ops) = timelines.transition;
  // A fixed order is capped like MakeSegmentFit's; the GCV scan covers the
  // orders `fit` was made for.
  const PolynomialFitResult r = fit.Fit(
      curves, options.order > 0 ? std::min(MaxSegmentOrder(n, options), fit.max_order()) : -1);
  Segmentation out;
  out.order = r.order;
  out.initial_fit = r.fitted.topRows(ops);
  out.transition_fit = r.fitted.bottomRows(ops);
  // Lines 31-37, all buffers allocated once.
  std::vector<Eigen::Index> maxima;
  maxima.reserve(static_cast<size_t>(n));
  Eigen::VectorXd means(ops);
  for (Eigen::Index op = 0; op < ops; ++op) {
    FindCurveMaxima(out.initial_fit.row(op), maxima);
    for (const Eigen::Index i : maxima) {
      const Eigen::Index first = i + 1;
      const Eigen::Index last = std::min(i + options.window, n - 1);
      if (first > last) continue;  // a maximum at the last point: no window
      const auto count = static_cast<double>(last - first + 1);
      for (Eigen::Index o = 0; o < ops; ++o) {
        double s = 0;
        for (Eigen::Index k = first; k <= last; ++k) s += out.transition_fit(o, k);
        means(o) = s / count;
      }
      const double own = means(op);
      if (own >= means.maxCoeff() && own > options.threshold) {
        out.operations.push_back(
            SegmentedOperation{.operation = static_cast<int32_t>(op),
                               .start_s = timelines.times[static_cast<size_t>(i)],
                               .score = own});
      }
    }
  }
  // Line 38; stable, so simultaneous starts keep the operation order.
  std::stable_sort(out.operations.begin(), out.operations.end(),
                   [](const SegmentedOperation& a, const SegmentedOperation& b) {
                     return a.start_s < b.start_s;
                   });
  for (size_t k = 0; k < out.operations.size(); ++k) {
    out.operations[k].end_s = k + 1 < out.operations.size() ? out.operations[k + 1].start_s : end_s;
  }
  return out;
}

namespace {

void CheckHand(const PrimitiveRecording& r) {
  if (r.hand_times.size() != r.hand_positions.size()) {
    throw InvalidArgument(
        fmt::format("recording {}: expected as many hand times as hand positions ({}), found {}",
                    QuoteFound(r.id), r.hand_positions.size(), r.hand_times.size()));
  }
}

// The latest hand step at or before t (the first step when t is earlier).
size_t StepAt(const PrimitiveRecording& r, double t) {
  const auto it = std::upper_bound(r.hand_times.begin(), r.hand_times.end(), t);
  return it == r.hand_times.begin() ? 0 : static_cast<size_t>(it - r.hand_times.begin()) - 1;
}

Eigen::Vector3d Actuation(const Eigen::Vector3d& hand, const OperationSpec& op, double length_m) {
  return hand + op.calibration * length_m;
}

double HandSpeed(const PrimitiveRecording& r, size_t s) {
  const size_t n = r.hand_times.size();
  if (n < 2) return 0;
  const size_t a = s == 0 ? 0 : s - 1;
  const size_t b = s == 0 ? 1 : s;
  const double dt = r.hand_times[b] - r.hand_times[a];
  if (!(dt > 0)) return std::numeric_limits<double>::infinity();
  return (r.hand_positions[b] - r.hand_positions[a]).norm() / dt;
}

// kDwell for one operation over steps [first, last): the most visited area,
// slow steps first; "" when no step lies in an area.
std::string DwellArea(const PrimitiveRecording& r, size_t first, size_t last,
                      const OperationSpec& op, double length_m, const Workbench& bench) {
  const size_t areas = bench.areas.size();
  std::vector<int> slow(areas, 0), any(areas, 0);
  std::vector<size_t> first_seen(areas, SIZE_MAX);
  for (size_t s = first; s < last; ++s) {
    const auto where = bench.Locate(Actuation(r.hand_positions[s], op, length_m));
    if (!where) continue;
    size_t a = 0;
    while (bench.areas[a].name != *where) ++a;
    ++any[a];
    if (HandSpeed(r, s) < kDwellSpeed) ++slow[a];
    first_seen[a] = std::min(first_seen[a], s);
  }
  const std::vector<int>& counts =
      std::any_of(slow.begin(), slow.end(), [](int c) { return c > 0; }) ? slow : any;
  size_t best = SIZE_MAX;
  for (size_t a = 0; a < areas; ++a) {
    if (counts[a] == 0) continue;
    if (best == SIZE_MAX || counts[a] > counts[best] ||
        (counts[a] == counts[best] && first_seen[a] < first_seen[best])) {
      best = a;
    }
  }
  return best == SIZE_MAX ? std::string() : bench.areas[best].name;
}

}  // namespace

double ActuationLength(const ObjectSpec& object, const PrimitiveRecording& recording) {
  try {
    return object.LengthFor(recording.variant);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("recording {}: {}", QuoteFound(recording.id), e.what()));
  }
}

std::optional<Eigen::Vector3d> ActuationPointAt(const PrimitiveRecording& recording, double time_s,
                                                const OperationSpec& operation, double length_m) {
  CheckHand(recording);
  if (recording.hand_times.empty()) return std::nullopt;
  return Actuation(recording.hand_positions[StepAt(recording, time_s)], operation, length_m);
}

void AssignLocations(Segmentation& segmentation, const PrimitiveRecording& recording,
                     const ObjectModel& model, const ObjectSpec& object, const Workbench& workbench,
                     SegmentOptions::LocationRule rule) {
  CheckHand(recording);
  const double length_m = ActuationLength(object, recording);
  for (SegmentedOperation& s : segmentation.operations) {
    if (s.operation < 0 || s.operation >= model.num_operations()) {
      throw InvalidArgument(fmt::format(
          "segmented operation: expected an index in [0, {}) (the model's operations), found {}",
          model.num_operations(), s.operation));
    }
    const OperationSpec& op =
        object.operation(model.operations()[static_cast<size_t>(s.operation)]);
    s.location.clear();
    if (recording.hand_times.empty()) continue;
    const auto& times = recording.hand_times;
    const auto first = static_cast<size_t>(std::lower_bound(times.begin(), times.end(), s.start_s) -
                                           times.begin());
    const auto last =
        static_cast<size_t>(std::lower_bound(times.begin(), times.end(), s.end_s) - times.begin());
    if (rule == SegmentOptions::LocationRule::kDwell && first < last) {
      s.location = DwellArea(recording, first, last, op, length_m, workbench);
      continue;
    }
    // Lines 35-36: the coordinates at t[i].
    const Eigen::Vector3d point =
        Actuation(recording.hand_positions[StepAt(recording, s.start_s)], op, length_m);
    s.location = workbench.Locate(point).value_or("");
  }
}

Segmentation SegmentProcess(const ObjectModel& model, const PrimitiveRecording& recording,
                            const ObjectSpec& object, const Workbench& workbench,
                            const SegmentOptions& options) {
  const Timelines timelines = ComputeTimelines(model, recording);
  Segmentation s = Segment(timelines, std::max(recording.end_s, timelines.times.back()), options);
  AssignLocations(s, recording, model, object, workbench, options.location_rule);
  return s;
}

}  // namespace apprentice::pbd
