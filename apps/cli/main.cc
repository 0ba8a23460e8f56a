// SPDX-License-Identifier: Apache-2.0
// The apprentice command-line tool: a thin front-end over the library. It
// parses options, calls the library, and maps errors to exit codes:
//   0 success, 1 runtime failure, 2 usage error, 3 invalid input data.

#include <omp.h>
#include <unistd.h>
#if defined(__GLIBC__)  // <unistd.h> includes <features.h>, which defines it
#include <malloc.h>
#endif

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apprentice/core/distributed.h"
#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#ifdef APPRENTICE_WITH_MPI
#include "apprentice/mpi/mpi_communicator.h"
#endif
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

// Only rank 0 of a distributed run prints errors (every rank has the same one).
bool g_prints_errors = true;

void PrintError(const std::string& message) {
  if (g_prints_errors) fmt::print(stderr, "error: {}\n", message);
}

// The commands that run spread over the processes of `mpirun -np N`
// (docs/distributed.md); any other refuses a distributed run.
constexpr std::string_view kDistributedCommands[] = {"hmm fit", "hhmm fit", "features fit", "eval"};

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

int Run(int argc, char** argv, Communicator& communicator) {
  Context context;
  context.communicator = &communicator;
  g_prints_errors = communicator.rank() == 0;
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
  app.parse_complete_callback([&app, &context, &reporter] {
    if (context.processes() > 1) {
      const std::string command = CommandName(app);
      if (std::find(std::begin(kDistributedCommands), std::end(kDistributedCommands), command) ==
          std::end(kDistributedCommands)) {
        throw InvalidArgument(fmt::format(
            "'{}' does not run distributed ({} processes): run it without mpirun (hmm fit, "
            "hhmm fit, features fit and eval run distributed; docs/distributed.md)",
            command, context.processes()));
      }
      context.quiet = context.quiet || !context.writes();
    }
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
  AddRecognizeCommands(app, context);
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

// APPRENTICE_MPI_TIMES=1 (bench/mpi.sh): rank 0 of a distributed run prints
// its communication totals on standard error.
void PrintTimes(const Communicator& c) {
  const char* times = std::getenv("APPRENTICE_MPI_TIMES");
  if (c.size() == 1 || c.rank() != 0 || times == nullptr || std::string_view(times) != "1") return;
  fmt::print(stderr, "mpi: exchanges {} exchange_s {:.6f} merge_s {:.6f} bytes {}\n", c.exchanges(),
             c.exchange_seconds(), c.reduction_seconds(), c.exchanged_bytes());
}

// A rank's own error after it took part in an exchange, which the other
// ranks did not agree on: they may be waiting in a collective for this one,
// so the whole job ends (MPI_Abort) rather than this rank alone.
int EndRun(int code, Communicator& communicator) {
  if (code != 0 && communicator.size() > 1 && communicator.exchanges() > 0 &&
      !communicator.failure_agreed()) {
    fmt::print(stderr, "error: rank {} of {} failed alone (above); ending the job\n",
               communicator.rank(), communicator.size());
#ifdef APPRENTICE_WITH_MPI
    static_cast<mpi::MpiCommunicator&>(communicator).Abort(code);
#endif
  }
  return code;
}

// The communicator of this run: MPI's when a launcher started the process
// (never an MPI singleton otherwise), else the one local process.
std::unique_ptr<Communicator> StartCommunicator(int* argc, char*** argv) {
  if (StartedByLauncher()) {
#ifdef APPRENTICE_WITH_MPI
    return std::make_unique<mpi::MpiCommunicator>(argc, argv);
#else
    if (LaunchedProcesses() > 1) {
      throw InvalidArgument(
          fmt::format("started as one of {} processes, but this build has no MPI (configure with "
                      "APPRENTICE_WITH_MPI=ON and libopenmpi-dev; docs/distributed.md)",
                      LaunchedProcesses()));
    }
#endif
  }
  (void)argc, (void)argv;
  return std::make_unique<LocalCommunicator>();
}

}  // namespace
}  // namespace apprentice::cli

namespace {

// glibc's allocator gives blocks above its mmap threshold (128 KB at first,
// adapting up to 32 MB) their own mapping and returns a heap's free top to the
// system above the trim threshold, so the SVM training's short-lived buffers
// (kernel rows of each sub-problem, 256-frame RBF blocks of up to 16 MB) were
// mapped, zero-filled by page faults and unmapped again for every job: 4-9 %
// of a LOUO run's CPU, most of it system time (docs/results.md, issue 22's
// fifth lever). Kept in the heap instead; the peak RSS grows by 5-10 %.
void KeepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  using namespace apprentice;
  KeepFreedMemory();
  std::unique_ptr<Communicator> communicator;
  try {
    communicator = cli::StartCommunicator(&argc, &argv);
  } catch (const InvalidArgument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return cli::kExitUsage;
  } catch (const Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return cli::kExitRuntime;
  }
  // Rank 0 alone prints: the other ranks' standard output (tables, JSON to
  // "-") goes nowhere, whatever a command prints.
  if (communicator->rank() != 0 && std::freopen("/dev/null", "w", stdout) == nullptr) {
    fmt::print(stderr, "error: rank {}: cannot silence standard output\n", communicator->rank());
    return cli::kExitRuntime;
  }
  const int code = cli::Run(argc, argv, *communicator);
  cli::PrintTimes(*communicator);
  return cli::EndRun(code, *communicator);
}
