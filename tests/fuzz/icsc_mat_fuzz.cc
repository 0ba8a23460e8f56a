// SPDX-License-Identifier: Apache-2.0
// Fuzzes the ICSC-HMM MAT importer (io/import_icsc.cc): the bytes go to a
// temporary .mat file, which ImportIcsc must either import or refuse with
// apprentice::InputError -- never crash, hang, print or allocate past its
// documented limit (kIcscMaxElements).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "apprentice/core/error.h"
#include "apprentice/io/importers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = apprentice::io;
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("icsc_mat_fuzz_" + std::to_string(getpid()) + ".mat"))
                                      .string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  for (io::IcscKind kind : {io::IcscKind::kAuto, io::IcscKind::kWiping}) {
    try {
      (void)io::ImportIcsc(path, {.kind = kind});
    } catch (const apprentice::InputError&) {
    }
  }
  std::remove(path.c_str());
  return 0;
}
