// SPDX-License-Identifier: Apache-2.0
// `apprentice assist`: seed 004's online learning assistant (docs/assist.md).
// The group; each command lives in its own file and registers itself here.

#include <CLI/CLI.hpp>

#include "context.h"

namespace apprentice::cli {

void AddAssistCommands(CLI::App& app, Context& context) {
  CLI::App* assist = app.add_subcommand(
      "assist", "Online learning assistant (seed 004): learn, predict, simulate, live");
  AddAssistLive(*assist, context);
  (void)assist;
  (void)context;
}

}  // namespace apprentice::cli
