// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/optimise.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

namespace {

void Validate(const OptimiseOptions& o) {
  if (!std::isfinite(o.step) || !(o.step > 0)) {
    throw InvalidArgument(fmt::format("step: expected a finite number > 0, found {}", o.step));
  }
  if (o.max_moves < 1) {
    throw InvalidArgument(
        fmt::format("max_moves: expected an integer >= 1, found {}", o.max_moves));
  }
  if (o.sweeps < 1) {
    throw InvalidArgument(fmt::format("sweeps: expected an integer >= 1, found {}", o.sweeps));
  }
}

class Search {
 public:
  Search(const ObjectModel& start, const std::function<double(const ObjectModel&)>& performance,
         const OptimiseOptions& options)
      : start_(start), performance_(performance), options_(options) {}

  OptimiseResult Run() {
    OptimiseResult r;
    r.settings = start_.settings();
    r.performance = Evaluate(r.settings);
    r.trace.push_back({.iteration = 0, .performance = r.performance, .accepted = true});
    const size_t nv = r.settings.size();
    for (int sweep = 0; sweep < options_.sweeps; ++sweep) {
      bool changed = false;
      for (size_t j = 0; j < nv; ++j) {
        if (options_.tune_orders) changed = TuneOrder(r, j) || changed;
        changed = TuneWeight(r, j) || changed;
        ProgressTo(options_.reporter, "weight search",
                   static_cast<int64_t>(static_cast<size_t>(sweep) * nv + j + 1),
                   static_cast<int64_t>(static_cast<size_t>(options_.sweeps) * nv));
      }
      // A sweep without change would repeat itself exactly.
      if (!changed) break;
    }
    return r;
  }

 private:
  double Evaluate(const std::vector<VariableSetting>& settings) {
    const double p = performance_(start_.WithSettings(settings));
    if (!std::isfinite(p)) {
      throw InvalidArgument(
          fmt::format("performance function: expected a finite number, found {}", p));
    }
    return p;
  }

  // Evaluates `candidate` (variable j changed) and accepts it on a strict
  // improvement.
  bool Try(OptimiseResult& r, size_t j, std::vector<VariableSetting> candidate) {
    const double p = Evaluate(candidate);
    const bool accepted = p > r.performance;
    r.trace.push_back({.iteration = static_cast<int>(r.trace.size()),
                       .variable = candidate[j].variable,
                       .order = candidate[j].order,
                       .weight = candidate[j].weight,
                       .performance = p,
                       .accepted = accepted});
    if (accepted) {
      LogTo(options_.reporter, LogLevel::kInfo,
            fmt::format("weight search: {} order {} weight {:g}: performance {:.6g} -> {:.6g}",
                        candidate[j].variable, candidate[j].order, candidate[j].weight,
                        r.performance, p));
      r.settings = std::move(candidate);
      r.performance = p;
    }
    return accepted;
  }

  // section 3.2.1: "the order of each variable's model is tuned experimentally".
  bool TuneOrder(OptimiseResult& r, size_t j) {
    const int current = r.settings[j].order;
    bool changed = false;
    for (int order = 1; order <= 3; ++order) {
      if (order == current) continue;
      std::vector<VariableSetting> candidate = r.settings;
      candidate[j].order = order;
      changed = Try(r, j, std::move(candidate)) || changed;
    }
    return changed;
  }

  // section 3.2.2: move one direction while P improves, else the opposite one.
  bool TuneWeight(OptimiseResult& r, size_t j) {
    double others = 0;
    for (size_t k = 0; k < r.settings.size(); ++k) {
      if (k != j) others += r.settings[k].weight;
    }
    for (double direction : {+1.0, -1.0}) {
      int moves = 0;
      while (moves < options_.max_moves) {
        const double current = r.settings[j].weight;
        const double next = std::max(0.0, current + direction * options_.step);
        // At 0 going down there is nowhere to go, and all-zero weights are
        // not a model.
        if (next == current || (next == 0 && others == 0)) break;
        std::vector<VariableSetting> candidate = r.settings;
        candidate[j].weight = next;
        if (!Try(r, j, std::move(candidate))) break;
        ++moves;
      }
      if (moves > 0) return true;
    }
    return false;
  }

  const ObjectModel& start_;
  const std::function<double(const ObjectModel&)>& performance_;
  const OptimiseOptions& options_;
};

nlohmann::ordered_json SettingToJson(const VariableSetting& s) {
  nlohmann::ordered_json j;
  j["variable"] = s.variable;
  j["order"] = s.order;
  j["weight"] = io::FiniteNumber(s.weight, "variable weight");
  return j;
}

}  // namespace

OptimiseResult OptimiseSettings(const ObjectModel& start,
                                const std::function<double(const ObjectModel&)>& performance,
                                const OptimiseOptions& options) {
  Validate(options);
  if (!performance) throw InvalidArgument("performance function: expected a callable, found none");
  return Search(start, performance, options).Run();
}

nlohmann::ordered_json ToJson(const OptimiseResult& result) {
  nlohmann::ordered_json j;
  j["performance"] = io::FiniteNumber(result.performance, "performance");
  nlohmann::ordered_json settings = nlohmann::ordered_json::array();
  for (const auto& s : result.settings) settings.push_back(SettingToJson(s));
  j["settings"] = std::move(settings);
  nlohmann::ordered_json trace = nlohmann::ordered_json::array();
  for (const auto& e : result.trace) {
    nlohmann::ordered_json t;
    t["iteration"] = e.iteration;
    t["variable"] = e.variable;
    t["order"] = e.order;
    t["weight"] = io::FiniteNumber(e.weight, "trace weight");
    t["performance"] = io::FiniteNumber(e.performance, "trace performance");
    t["accepted"] = e.accepted;
    trace.push_back(std::move(t));
  }
  j["trace"] = std::move(trace);
  return j;
}

OptimiseResult OptimiseResultFromJson(const nlohmann::json& json, const std::string& file) {
  const io::Json ordered(json);
  return OptimiseResultFromJson(
      io::JsonValue(&ordered, std::make_shared<const std::string>(file), ""));
}

OptimiseResult OptimiseResultFromJson(const io::JsonValue& json) {
  json.CheckKeys({"performance", "settings", "trace"});
  OptimiseResult r;
  r.performance = json.At("performance").Number();
  const io::JsonValue settings = json.At("settings");
  const size_t ns = settings.ArraySize();
  for (size_t k = 0; k < ns; ++k) {
    const io::JsonValue s = settings.At(k);
    s.CheckKeys({"variable", "order", "weight"});
    VariableSetting v;
    v.variable = s.At("variable").Name();
    v.order = static_cast<int>(s.At("order").Int(1, 3));
    v.weight = s.At("weight").Number();
    if (v.weight < 0)
      s.At("weight").Fail(fmt::format("expected a weight >= 0, found {}", v.weight));
    r.settings.push_back(std::move(v));
  }
  const io::JsonValue trace = json.At("trace");
  const size_t nt = trace.ArraySize();
  for (size_t k = 0; k < nt; ++k) {
    const io::JsonValue t = trace.At(k);
    t.CheckKeys({"iteration", "variable", "order", "weight", "performance", "accepted"});
    OptimiseTraceEntry e;
    // Entries are numbered in evaluation order; a gap means a damaged file.
    e.iteration =
        static_cast<int>(t.At("iteration").Int(static_cast<int64_t>(k), static_cast<int64_t>(k)));
    e.variable = t.At("variable").String();
    e.order = static_cast<int>(t.At("order").Int(k == 0 ? 0 : 1, 3));
    e.weight = t.At("weight").Number();
    e.performance = t.At("performance").Number();
    e.accepted = t.At("accepted").Bool();
    r.trace.push_back(std::move(e));
  }
  return r;
}

}  // namespace apprentice::pbd
