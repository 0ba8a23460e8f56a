// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/edge_mode.h"

#include <array>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::signal {
namespace {

constexpr std::array<std::pair<EdgeMode, std::string_view>, 6> kModes{{
    {EdgeMode::kReflect, "reflect"},
    {EdgeMode::kNearest, "nearest"},
    {EdgeMode::kMirror, "mirror"},
    {EdgeMode::kConstant, "constant"},
    {EdgeMode::kWrap, "wrap"},
    {EdgeMode::kInterp, "interp"},
}};

}  // namespace

std::string_view ToString(EdgeMode mode) {
  for (const auto& [m, name] : kModes) {
    if (m == mode) return name;
  }
  return "unknown";
}

std::string_view ToString(NanPolicy policy) {
  return policy == NanPolicy::kIgnore ? "ignore" : "propagate";
}

EdgeMode ParseEdgeMode(std::string_view name) {
  for (const auto& [m, n] : kModes) {
    if (n == name) return m;
  }
  throw InvalidArgument(fmt::format(
      "edge mode: expected one of reflect, nearest, mirror, constant, wrap, interp, found {}",
      QuoteFound(name)));
}

NanPolicy ParseNanPolicy(std::string_view name) {
  if (name == "ignore") return NanPolicy::kIgnore;
  if (name == "propagate") return NanPolicy::kPropagate;
  throw InvalidArgument(
      fmt::format("NaN policy: expected ignore or propagate, found {}", QuoteFound(name)));
}

}  // namespace apprentice::signal
