// SPDX-License-Identifier: Apache-2.0
// Test tool of the hostile-input suite (tests/hostile/, issue 15): runs one
// command, waits for it and reports its exit status and its peak resident set
// size, as the kernel counts it for the child (getrusage through wait4). A shell
// cannot measure one child's peak memory without GNU time, which is not in the
// README's set-up, hence this little runner.
//
//   run_bounded RSS_FILE -- COMMAND [ARGS...]
//
// Writes the child's peak RSS in KiB to RSS_FILE and exits with the child's exit
// code (128 + N when the child died of signal N, as a shell reports it).
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

int main(int argc, char** argv) {
  if (argc < 4 || std::strcmp(argv[2], "--") != 0) {
    std::fprintf(stderr, "usage: run_bounded RSS_FILE -- COMMAND [ARGS...]\n");
    return 125;
  }
  const pid_t child = fork();
  if (child < 0) {
    std::fprintf(stderr, "run_bounded: fork failed: %s\n", std::strerror(errno));
    return 125;
  }
  if (child == 0) {
    execvp(argv[3], argv + 3);
    std::fprintf(stderr, "run_bounded: cannot run %s: %s\n", argv[3], std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  while (wait4(child, &status, 0, &usage) < 0) {
    if (errno != EINTR) {
      std::fprintf(stderr, "run_bounded: wait4 failed: %s\n", std::strerror(errno));
      return 125;
    }
  }
  std::ofstream(argv[1]) << usage.ru_maxrss << '\n';  // KiB on Linux
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 125;
}
