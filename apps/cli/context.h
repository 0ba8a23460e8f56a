// SPDX-License-Identifier: Apache-2.0
#pragma once

// State shared by the CLI's subcommands: the global options and where output goes.

#include <string>

#include <CLI/CLI.hpp>

#include "apprentice/core/distributed.h"
#include "apprentice/io/json.h"
#include "apprentice/io/sharded_input.h"
#include "apprentice/train/sharding.h"
#include "terminal.h"

namespace apprentice::cli {

struct Context {
  bool quiet = false;
  int threads = 0;           ///< 0 = all cores.
  std::string command_line;  ///< For provenance.
  TerminalReporter* reporter = nullptr;
  /// The processes of the run: a LocalCommunicator, or MPI's under mpirun
  /// (main.cc). Only rank 0 prints and writes files.
  Communicator* communicator = nullptr;
  bool writes() const { return communicator == nullptr || communicator->rank() == 0; }
  int processes() const { return communicator == nullptr ? 1 : communicator->size(); }
};

/// Runs `body` (a distributed command's whole work) so that every rank ends
/// alike: in a distributed run every rank throws the lowest failing rank's
/// error (core/distributed.h AgreeOnOutcome); alone it just runs `body`.
template <class Body>
void RunOnEveryRank(Context& context, Body&& body) {
  if (context.processes() == 1) {
    body();
  } else {
    AgreeOnOutcome(*context.communicator, body);
  }
}

/// This rank's files of a sharded read (train/sharding.h ShardOf over the
/// input's file count); empty, every file, when the run has one process.
inline io::ReadRange RankReadRange(const Context& context) {
  if (context.processes() == 1) return {};
  return [communicator = context.communicator](size_t count) {
    const train::Shard shard = train::ShardOf(count, communicator->rank(), communicator->size());
    return std::pair<size_t, size_t>(shard.begin, shard.end);
  };
}

/// Writes `json` to `path` atomically, or to stdout when `path` is "-".
void WriteJsonOutput(const std::string& path, const io::Json& json);

/// Checks a --primitive-states value with recognition::ParsePrimitiveStates
/// at parse time (a usage error naming the option, before any work).
CLI::Validator PrimitiveStatesValidator();

void AddDatasetCommands(CLI::App& app, Context& context);
void AddModelCommands(CLI::App& app, Context& context);
void AddHmmCommands(CLI::App& app, Context& context);
void AddHhmmCommands(CLI::App& app, Context& context);
void AddFeaturesCommands(CLI::App& app, Context& context);
void AddPrimitivesCommands(CLI::App& app, Context& context);
void AddPbdCommands(CLI::App& app, Context& context);
void AddEvalCommands(CLI::App& app, Context& context);
/// `apprentice recognize fit|run` (recognize_commands.cc): the saved seed-001 recogniser.
void AddRecognizeCommands(CLI::App& app, Context& context);
void AddResultsCommands(CLI::App& app, Context& context);
void AddImitateCommands(CLI::App& app, Context& context);
/// `imitate evaluate` (imitate_evaluate_commands.cc), under AddImitateCommands' group.
void AddImitateEvaluate(CLI::App& imitate, Context& context);
/// `apprentice assist simulate` (assist_simulate_commands.cc).
void AddAssistSimulate(CLI::App& assist, Context& context);
/// `apprentice assist` (assist_commands.cc): seed 004's online learning assistant.
void AddAssistCommands(CLI::App& app, Context& context);
/// `assist live` (assist_live.cc), under AddAssistCommands' group.
void AddAssistLive(CLI::App& assist, Context& context);
/// `apprentice serve` (serve_commands.cc): the live recognition server.
void AddServeCommand(CLI::App& app, Context& context);
/// `apprentice stream` (stream_commands.cc): the replay client of `apprentice serve`.
void AddStreamCommand(CLI::App& app, Context& context);

}  // namespace apprentice::cli
