// SPDX-License-Identifier: Apache-2.0
// Fuzzes the file reader every reader starts with (io::ReadInputFile): plain
// or gzip content, checked chunk by chunk for NUL bytes, over-long lines and
// the size limit. Any file must be read or refused with
// apprentice::InputError, within the limits given (1 MiB, lines of 4 KiB:
// small, so that the fuzzer reaches them and a gzip bomb stops early).

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const int fd = ::memfd_create("fuzz-input", 0);
  if (fd < 0) __builtin_trap();
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
    __builtin_trap();
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  const apprentice::io::ReadLimits limits{.max_bytes = 1 << 20, .max_line_bytes = 4096};
  try {
    const std::string content = apprentice::io::ReadInputFile(path, limits);
    if (content.size() > limits.max_bytes) __builtin_trap();
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
