// SPDX-License-Identifier: Apache-2.0
// The apprentice command-line tool: a thin front-end over the library. It
// parses options, calls the library, and maps errors to exit codes:
//   0 success, 1 runtime failure, 2 usage error, 3 invalid input data.

#include <omp.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/version.h"
#include "context.h"

namespace apprentice::cli {

void WriteJsonOutput(const std::string& path, const io::Json& json) {
  if (path == "-") {
    std::string text = io::DumpJson(json);
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
  } else {
    io::WriteFileAtomically(path, io::DumpJson(json));
  }
}

namespace {

constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInvalidInput = 3;

void PrintError(const std::string& message) { fmt::print(stderr, "error: {}\n", message); }

// The deepest command given must be a runnable one: `apprentice` and
// `apprentice dataset` alone are usage errors naming what may follow.
void RequireCommand(const CLI::App& app) {
  const CLI::App* at = &app;
  for (;;) {
    auto given = at->get_subcommands();
    if (given.empty()) break;
    at = given.front();
  }
  auto choices = at->get_subcommands([](const CLI::App*) { return true; });
  if (choices.empty()) return;
  std::string names;
  for (const CLI::App* c : choices) names += (names.empty() ? "" : ", ") + c->get_name();
  throw CLI::ParseError(
      fmt::format("expected a command after '{}': {}",
                  at->get_parent() == nullptr ? "apprentice" : at->get_name(), names),
      CLI::ExitCodes::RequiredError);
}

// The command given, as typed ("hmm fit").
std::string CommandName(const CLI::App& app) {
  std::string name;
  for (auto given = app.get_subcommands(); !given.empty(); given = given.front()->get_subcommands())
    name += (name.empty() ? "" : " ") + given.front()->get_name();
  return name.empty() ? "apprentice" : name;
}

std::string OutOfMemory(const CLI::App& app) {
  return fmt::format(
      "out of memory while running '{}' (a parameter or an input larger than this machine can "
      "hold)",
      CommandName(app));
}

int Run(int argc, char** argv) {
  Context context;
  for (int i = 0; i < argc; ++i) context.command_line += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"apprentice: learn manipulation tasks from human demonstrations", "apprentice"};
  app.footer(R"(Exit codes: 0 success, 1 runtime failure, 2 usage error, 3 invalid input data.

Environment (reader limits, whole MiB; docs/formats.md section 9.1):
  APPRENTICE_MAX_INPUT_MIB  largest input file, after gzip decompression (default 1024)
  APPRENTICE_MAX_JSON_MIB   largest JSON document (default 256)
  APPRENTICE_MAX_LINE_MIB   longest line of any input file (default 4)

Examples:
  apprentice dataset init recordings/ --pattern '{subject}_{trial}.csv'
  apprentice dataset check recordings/
  apprentice model check model.json
  apprentice hmm fit recordings/ --states 5 --topology left-right -o model.json
  apprentice pbd generate --out pbd-data && apprentice pbd train pbd-data
  apprentice eval kt --method svm-hmm --protocol louo --json kt.json --report kt.html
  apprentice results table kt.json
Run 'apprentice COMMAND --help' for a command's options and examples.)");
  app.set_version_flag(
      "--version", fmt::format("apprentice {} ({})", APPRENTICE_VERSION, APPRENTICE_GIT_COMMIT));
  // Global options may follow the command (`dataset check d/ -q`): subcommands
  // created after this inherit fallthrough. Which command is missing is checked
  // after parsing, so that an unknown option or word is reported as such rather
  // than as "a subcommand is required".
  app.fallthrough();
  app.add_flag("-q,--quiet", context.quiet, "No progress display and no informational messages");
  app.add_option("--threads", context.threads, "Threads to use (default: all cores)")
      ->check(CLI::Range(1, 1024));
  TerminalReporter reporter(context.quiet);
  context.reporter = &reporter;
  app.parse_complete_callback([&context, &reporter] {
    if (context.threads > 0) omp_set_num_threads(context.threads);
    // A malformed reader limit is a usage error of the whole command, found
    // before any file is read (where a reader would report it per file).
    (void)io::JsonReadLimits();
    reporter.set_quiet(context.quiet);
  });
  AddDatasetCommands(app, context);
  AddModelCommands(app, context);
  AddHmmCommands(app, context);
  AddHhmmCommands(app, context);
  AddFeaturesCommands(app, context);
  AddPrimitivesCommands(app, context);
  AddPbdCommands(app, context);
  AddEvalCommands(app, context);
  AddImitateCommands(app, context);
  AddAssistCommands(app, context);
  AddResultsCommands(app, context);
  AddServeCommand(app, context);
  AddStreamCommand(app, context);

  try {
    app.parse(argc, argv);
    RequireCommand(app);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // Help goes to stdout with exit code 0.
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    PrintError(e.what());
    fmt::print(stderr, "Run with --help for more information.\n");
    return kExitUsage;
  } catch (const InputError& e) {
    for (const auto& d : e.diagnostics()) PrintError(d.ToString());
    return kExitInvalidInput;
  } catch (const InvalidArgument& e) {
    PrintError(e.what());
    return kExitUsage;
  } catch (const Error& e) {
    PrintError(e.what());
    return kExitRuntime;
  } catch (const std::bad_alloc&) {
    // Where a stage is known the command rethrows with it (an Error naming
    // the stage, above); here only the command is known. The allocation that
    // failed never happened, so there is memory for the message.
    PrintError(OutOfMemory(app));
    return kExitRuntime;
  } catch (const std::length_error&) {  // A container asked for more than max_size().
    PrintError(OutOfMemory(app));
    return kExitRuntime;
  } catch (const std::exception& e) {
    PrintError(fmt::format("unexpected failure: {}", e.what()));
    return kExitRuntime;
  }
  return 0;
}

}  // namespace
}  // namespace apprentice::cli

int main(int argc, char** argv) { return apprentice::cli::Run(argc, argv); }
