// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// `apprentice pbd generate`: the built-in demonstrator's recordings written
/// as a seed 003 information system (pbd/information_system.h), with the
/// generator's configuration and options recorded in
/// information-system.json so the data can be regenerated and audited.

#include <cstdint>
#include <string>

#include "apprentice/core/reporter.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/generator.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/primitives/calibration.h"

namespace apprentice::demonstrator {

/// What was written.
struct GeneratedSummary {
  int64_t objects = 0;
  int64_t operation_demonstrations = 0;
  int64_t processes = 0;
  int64_t frames = 0;  ///< Glove frames over every recording.
};

/// Generates every recording of `options` and writes the information system
/// at `root` (which must not exist or be an empty folder; nothing is visible
/// under `root` until everything is written). Objects one after another, so
/// memory holds one object's recordings at a time.
/// @throws InvalidArgument as Generate and InformationSystemWriter::Create;
///   IoError when a write fails.
GeneratedSummary GenerateInformationSystem(const std::string& root,
                                           const DemonstratorConfig& config,
                                           const pbd::Catalogue& catalogue,
                                           const GenerateOptions& options,
                                           const primitives::PrimitiveConfig& primitives = {},
                                           Reporter* reporter = nullptr);

}  // namespace apprentice::demonstrator
