// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/model_files.h"

#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"

namespace apprentice::serve {

void ScanModelFiles(const std::string& root, std::string_view kind,
                    const std::function<void(const std::string&, const std::string&)>& load,
                    std::map<std::string, std::string, std::less<>>& errors) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::directory_iterator it(root, ec);
  if (ec) throw IoError(fmt::format("{}: cannot list: {}", root, ec.message()));
  for (const fs::directory_entry& entry : it) {
    const fs::path& path = entry.path();
    if (!entry.is_regular_file(ec) || path.extension() != ".json") continue;
    const std::string file = path.string();
    const std::string name = path.stem().string();
    try {
      // Only a model file of the registry's kind is one of its models; any
      // other JSON file of DIR (the information system's own) is not.
      std::string found;
      try {
        found = io::PeekModelKind(io::ReadJsonFile(file).root());
      } catch (const InputError&) {
        continue;
      }
      if (found != kind) continue;
      load(name, file);
    } catch (const Error& e) {
      errors[name] = e.what();
    }
  }
}

void ThrowNotServed(std::string_view what, std::string_view kind, std::string_view name,
                    const std::map<std::string, std::string, std::less<>>& errors,
                    const std::vector<std::string>& served) {
  if (const auto it = errors.find(name); it != errors.end()) {
    throw InvalidArgument(fmt::format("{} \"{}\" is not served: {}", what, name, it->second));
  }
  throw InvalidArgument(fmt::format("no {} {}, expected {}", what, QuoteFound(name),
                                    served.empty()
                                        ? fmt::format("none (no {} file)", kind)
                                        : fmt::format("one of {}", fmt::join(served, ", "))));
}

}  // namespace apprentice::serve
