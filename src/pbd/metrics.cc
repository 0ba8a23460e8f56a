// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/metrics.h"

#include <algorithm>
#include <iterator>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"

namespace apprentice::pbd {

namespace {

std::vector<std::string> Codes(const std::vector<ProcessStep>& steps) {
  std::vector<std::string> out;
  out.reserve(steps.size());
  for (const auto& s : steps) out.push_back(s.operation);
  return out;
}

std::vector<std::string> Locations(const std::vector<ProcessStep>& steps) {
  std::vector<std::string> out;
  out.reserve(steps.size());
  for (const auto& s : steps) out.push_back(s.location);
  return out;
}

// |a  and  b| as multisets.
size_t Intersection(std::vector<std::string> a, std::vector<std::string> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::vector<std::string> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  return common.size();
}

// count / total; no cases (total 0) is undefined, not 0 (issue 21 item 6:
// a 0.0 there read like a measured failure).
std::optional<double> Fraction(int64_t count, int64_t total) {
  if (total <= 0) return std::nullopt;
  return static_cast<double>(count) / static_cast<double>(total);
}

void CheckTruth(const ProcessOutcome& o, size_t index, const char* input) {
  if (o.truth.empty()) {
    throw InvalidArgument(
        fmt::format("{} outcome {} (process {}): expected at least one truth step, found none",
                    input, index, QuoteFound(o.process)));
  }
}

}  // namespace

double Performance(double op_perfect, double op_100, double op_50, double wrong_op) {
  return (3 * op_perfect + 2 * op_100 + op_50 - 2 * wrong_op) / 6;
}

ProcessMetrics ComputeMetrics(std::span<const ProcessOutcome> single,
                              std::span<const ProcessOutcome> groups_of_five) {
  int64_t op_perfect = 0, op_100 = 0, op_50 = 0, loc_perfect = 0, loc_100 = 0;
  int64_t classified = 0, perfect = 0, wrong = 0, segmented = 0, located = 0;
  for (size_t k = 0; k < single.size(); ++k) {
    const ProcessOutcome& o = single[k];
    CheckTruth(o, k, "single");
    const std::vector<std::string> truth = Codes(o.truth), found = Codes(o.segmented);
    const size_t common = Intersection(truth, found);
    op_perfect += found == truth;
    op_100 += common == truth.size();
    // "at least a 50% of its operations": 2*| and | >= |truth| in integers.
    op_50 += 2 * common >= truth.size();
    wrong += static_cast<int64_t>(found.size() - common);
    segmented += static_cast<int64_t>(found.size());
    const bool right = o.classified == o.process;
    classified += right;
    // Unknown locations (no position sensor) are no location case: a 0
    // there would read like a measured failure.
    if (!o.located) continue;
    ++located;
    const std::vector<std::string> truth_loc = Locations(o.truth),
                                   found_loc = Locations(o.segmented);
    loc_perfect += found_loc == truth_loc;
    loc_100 += Intersection(truth_loc, found_loc) == truth_loc.size();
    perfect += right && o.classified_locations ==
                            (o.intended_locations.empty() ? truth_loc : o.intended_locations);
  }
  int64_t classified5 = 0, perfect5 = 0, located5 = 0;
  for (size_t k = 0; k < groups_of_five.size(); ++k) {
    const ProcessOutcome& o = groups_of_five[k];
    CheckTruth(o, k, "group");
    const bool right = o.classified == o.process;
    classified5 += right;
    if (!o.located) continue;
    ++located5;
    perfect5 +=
        right && o.classified_locations ==
                     (o.intended_locations.empty() ? Locations(o.truth) : o.intended_locations);
  }
  ProcessMetrics m;
  m.processes = static_cast<int64_t>(single.size());
  m.groups = static_cast<int64_t>(groups_of_five.size());
  m.segmented = segmented;
  m.op_perfect = Fraction(op_perfect, m.processes);
  m.op_100 = Fraction(op_100, m.processes);
  m.op_50 = Fraction(op_50, m.processes);
  m.wrong_op = Fraction(wrong, segmented);
  m.loc_perfect = Fraction(loc_perfect, located);
  m.loc_100 = Fraction(loc_100, located);
  m.proc_classification = Fraction(classified, m.processes);
  m.proc_perfect = Fraction(perfect, located);
  m.proc_classification5 = Fraction(classified5, m.groups);
  m.proc_perfect5 = Fraction(perfect5, located5);
  if (m.processes > 0) {
    // Nothing segmented: no detection is wrong, so the penalty term is 0 (P
    // stays defined, and the optimiser's objective is what it always was).
    m.performance = Performance(*m.op_perfect, *m.op_100, *m.op_50, m.wrong_op.value_or(0.0));
  }
  return m;
}

std::map<std::string, ProcessMetrics> ComputeMetricsByProcess(
    std::span<const ProcessOutcome> single, std::span<const ProcessOutcome> groups_of_five) {
  std::map<std::string, std::pair<std::vector<ProcessOutcome>, std::vector<ProcessOutcome>>> by;
  for (const auto& o : single) by[o.process].first.push_back(o);
  for (const auto& o : groups_of_five) by[o.process].second.push_back(o);
  std::map<std::string, ProcessMetrics> out;
  for (const auto& [name, lists] : by) out[name] = ComputeMetrics(lists.first, lists.second);
  return out;
}

nlohmann::ordered_json ToJson(const ProcessMetrics& m) {
  nlohmann::ordered_json j;
  j["processes"] = m.processes;
  j["groups"] = m.groups;
  j["segmented"] = m.segmented;
  const auto put = [&j](const char* key, const std::optional<double>& v) {
    j[key] = v ? io::FiniteNumber(*v, key) : io::Json();  // null: no cases
  };
  put("op_perfect", m.op_perfect);
  put("op_100", m.op_100);
  put("op_50", m.op_50);
  put("wrong_op", m.wrong_op);
  put("loc_perfect", m.loc_perfect);
  put("loc_100", m.loc_100);
  put("proc_classification", m.proc_classification);
  put("proc_perfect", m.proc_perfect);
  put("proc_classification5", m.proc_classification5);
  put("proc_perfect5", m.proc_perfect5);
  put("performance", m.performance);
  return j;
}

}  // namespace apprentice::pbd
