// SPDX-License-Identifier: Apache-2.0
#pragma once

// `--anchor model|observed|blend` of `assist learn`, `predict`, `simulate` and
// `live` (assist::PredictOptions::anchor; docs/assist.md, "Prediction"), so
// that the four parse it alike.

#include <string>

#include <CLI/CLI.hpp>

#include "apprentice/assist/prediction.h"

namespace apprentice::cli {

/// Registers --anchor into `name`; an empty `name` after parsing means the
/// option was not given. A name other than those of
/// assist::kPredictionAnchorNames is a usage error (exit 2).
CLI::Option* AddAnchorOption(CLI::App* cmd, std::string& name, const std::string& help);

/// The anchor of a name AddAnchorOption accepted.
/// @throws InvalidArgument for another name.
assist::PredictionAnchor AnchorNamed(const std::string& name);

}  // namespace apprentice::cli
