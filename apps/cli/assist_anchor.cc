// SPDX-License-Identifier: Apache-2.0
#include "assist_anchor.h"

#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::cli {

CLI::Option* AddAnchorOption(CLI::App* cmd, std::string& name, const std::string& help) {
  std::vector<std::string> names;
  for (const auto& [n, anchor] : assist::kPredictionAnchorNames) names.emplace_back(n);
  return cmd->add_option("--anchor", name, help)->check(CLI::IsMember(names));
}

assist::PredictionAnchor AnchorNamed(const std::string& name) {
  for (const auto& [n, anchor] : assist::kPredictionAnchorNames) {
    if (n == name) return anchor;
  }
  throw InvalidArgument(
      fmt::format("--anchor: expected model, observed or blend, found \"{}\"", name));
}

}  // namespace apprentice::cli
