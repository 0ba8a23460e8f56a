// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/process.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

namespace {

void CheckOptions(const ClassifyOptions& o) {
  if (!std::isfinite(o.threshold)) {
    throw InvalidArgument(
        fmt::format("classify threshold: expected a finite number, found {}", o.threshold));
  }
  if (o.max_skip < 0) {
    throw InvalidArgument(
        fmt::format("classify max_skip: expected an integer >= 0, found {}", o.max_skip));
  }
  if (o.max_padding < 0) {
    throw InvalidArgument(
        fmt::format("classify max_padding: expected an integer >= 0, found {}", o.max_padding));
  }
}

int32_t CodeIndex(const ObjectSpec& object, size_t process, const std::string& code) {
  for (size_t i = 0; i < object.operations.size(); ++i) {
    if (object.operations[i].code == code) return static_cast<int32_t>(i);
  }
  throw InvalidArgument(
      fmt::format("object {}, process {}: expected operation codes of the object, found {}",
                  object.name, process, QuoteFound(code)));
}

// The enumeration of seed 003 Algorithm 2 line 5 for one process, depth first in
// lexicographic order of the virtual positions v (-P ... -1 = padding before
// the segmentation, 0 ... m - 1 = segmented operations, m ... m + P - 1 =
// padding after it), with line 20's strict ">" so the first best choice in
// that order is kept.
class Search {
 public:
  Search(const Eigen::MatrixXd& ratio, std::span<const int32_t> segmented,
         std::span<const int32_t> process, const ClassifyOptions& o)
      : ratio_(ratio),
        segmented_(segmented),
        process_(process),
        m_(static_cast<int>(segmented.size())),
        padding_(o.max_padding),
        step_(o.max_skip + 1),
        current_(process.size()) {}

  // Best similarity and its virtual positions (empty when no choice exists).
  std::pair<double, std::vector<int>> Run() {
    for (int v = -padding_; v < m_ + padding_; ++v) Visit(0, v, 0.0, 0);
    return {best_, best_positions_};
  }

 private:
  void Visit(size_t i, int v, double sum, int real) {
    current_[i] = v;
    if (v >= 0 && v < m_) {
      // Line 15: conf[proc[i]][segm[idx[i]]] / max(conf[proc[i]]).
      sum += ratio_(process_[i], segmented_[static_cast<size_t>(v)]);
      ++real;
    }
    // Lines 8-11: padding adds a 0 (nothing to the sum).
    if (i + 1 == process_.size()) {
      // Lines 16-19: one 0 per segmented operation left out.
      const double similarity =
          sum / static_cast<double>(static_cast<int>(process_.size()) + m_ - real);
      if (best_positions_.empty() || similarity > best_) {
        best_ = similarity;
        best_positions_ = current_;
      }
      return;
    }
    const int last = std::min(v + step_, m_ + padding_ - 1);
    for (int next = v + 1; next <= last; ++next) Visit(i + 1, next, sum, real);
  }

  const Eigen::MatrixXd& ratio_;
  std::span<const int32_t> segmented_;
  std::span<const int32_t> process_;
  int m_;
  int padding_;
  int step_;
  std::vector<int> current_;
  double best_ = 0;
  std::vector<int> best_positions_;
};

}  // namespace

ProcessClassification ClassifyProcess(std::span<const int32_t> segmented,
                                      std::span<const std::string> locations,
                                      const ObjectSpec& object, const Eigen::MatrixXd& confusion,
                                      const ClassifyOptions& options) {
  CheckOptions(options);
  const auto ops = static_cast<Eigen::Index>(object.operations.size());
  if (confusion.rows() != ops || confusion.cols() != ops) {
    throw InvalidArgument(
        fmt::format("confusion matrix: expected {0} × {0} (the operations of {1}), found {2} × {3}",
                    ops, object.name, confusion.rows(), confusion.cols()));
  }
  if (!confusion.allFinite() || (confusion.array() < 0).any()) {
    throw InvalidArgument(
        "confusion matrix: expected finite entries >= 0, found a negative or "
        "non-finite entry");
  }
  for (size_t k = 0; k < segmented.size(); ++k) {
    if (segmented[k] < 0 || segmented[k] >= ops) {
      throw InvalidArgument(fmt::format(
          "segmented operation {}: expected an index in [0, {}) (the operations of {}), found {}",
          k, ops, object.name, segmented[k]));
    }
  }
  if (!locations.empty() && locations.size() != segmented.size()) {
    throw InvalidArgument(fmt::format(
        "segmentation locations: expected one per segmented operation ({}) or none, found {}",
        segmented.size(), locations.size()));
  }
  // Line 15's normalisation, once: each row divided by its maximum (a row of
  // zeros, an operation never recognised as anything, stays 0).
  Eigen::MatrixXd ratio = confusion;
  for (Eigen::Index i = 0; i < ops; ++i) {
    const double max = ratio.row(i).maxCoeff();
    if (max > 0) ratio.row(i) /= max;
  }
  const auto m = static_cast<int32_t>(segmented.size());
  ProcessClassification out;
  std::vector<int32_t> codes;
  for (size_t p = 0; p < object.processes.size(); ++p) {
    const auto& process = object.processes[p];
    if (process.empty()) {
      throw InvalidArgument(fmt::format(
          "object {}, process {}: expected at least one operation, found none", object.name, p));
    }
    codes.clear();
    for (const auto& code : process) codes.push_back(CodeIndex(object, p, code));
    auto [similarity, virtual_positions] = Search(ratio, segmented, codes, options).Run();
    ProcessMatch match;
    match.process = static_cast<int32_t>(p);
    match.similarity = similarity;
    for (const int v : virtual_positions) {
      const int32_t position = v < 0 ? -1 : std::min<int32_t>(v, m);
      match.positions.push_back(position);
      const bool real = position >= 0 && position < m;
      match.locations.push_back(real && !locations.empty() ? locations[static_cast<size_t>(v)]
                                                           : std::string());
    }
    out.matches.push_back(std::move(match));
  }
  // Line 23: the best process, the first on ties; line 24: none below the
  // threshold.
  int32_t best = -1;
  for (const ProcessMatch& match : out.matches) {
    if (best < 0 || match.similarity > out.matches[static_cast<size_t>(best)].similarity) {
      best = match.process;
    }
  }
  if (best >= 0) {
    out.confidence = out.matches[static_cast<size_t>(best)].similarity;
    out.best = out.confidence < options.threshold ? -1 : best;
  }
  return out;
}

ProcessClassification ClassifyProcessDemonstrations(std::span<const ProcessClassification> each,
                                                    const ClassifyOptions& options) {
  CheckOptions(options);
  if (each.empty()) {
    throw InvalidArgument(
        "process demonstrations: expected at least one classification, found none");
  }
  const size_t processes = each[0].matches.size();
  for (size_t d = 0; d < each.size(); ++d) {
    if (each[d].matches.size() != processes) {
      throw InvalidArgument(
          fmt::format("process demonstration {}: expected matches of {} processes (as "
                      "demonstration 0), found {}",
                      d, processes, each[d].matches.size()));
    }
  }
  ProcessClassification out;
  for (size_t p = 0; p < processes; ++p) {
    ProcessMatch match;
    match.process = static_cast<int32_t>(p);
    double sum = 0;
    size_t steps = 0;
    for (const auto& c : each) {
      sum += c.matches[p].similarity;
      steps = std::max(steps, c.matches[p].locations.size());
    }
    match.similarity = sum / static_cast<double>(each.size());
    // section 3.2.4 "also applied for the locations": per step the location most
    // demonstrations' best matches give; padding and unlocated steps ("") do
    // not vote; ties go to the location voted first in demonstration order.
    for (size_t i = 0; i < steps; ++i) {
      std::vector<std::pair<std::string, int>> votes;
      for (const auto& c : each) {
        const auto& locs = c.matches[p].locations;
        if (i >= locs.size() || locs[i].empty()) continue;
        auto it = std::find_if(votes.begin(), votes.end(),
                               [&](const auto& v) { return v.first == locs[i]; });
        if (it == votes.end()) {
          votes.emplace_back(locs[i], 1);
        } else {
          ++it->second;
        }
      }
      std::string winner;
      int most = 0;
      for (const auto& [location, count] : votes) {
        if (count > most) {
          winner = location;
          most = count;
        }
      }
      match.locations.push_back(std::move(winner));
    }
    out.matches.push_back(std::move(match));
  }
  int32_t best = -1;
  for (const ProcessMatch& match : out.matches) {
    if (best < 0 || match.similarity > out.matches[static_cast<size_t>(best)].similarity) {
      best = match.process;
    }
  }
  if (best >= 0) {
    out.confidence = out.matches[static_cast<size_t>(best)].similarity;
    out.best = out.confidence < options.threshold ? -1 : best;
  }
  return out;
}

}  // namespace apprentice::pbd
