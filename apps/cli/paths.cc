// SPDX-License-Identifier: Apache-2.0
#include "paths.h"

#include <algorithm>
#include <iterator>
#include <system_error>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"

namespace apprentice::cli {

namespace fs = std::filesystem;

bool IsInside(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const auto a = fs::weakly_canonical(inner, ec);
  const auto b = fs::weakly_canonical(outer, ec);
  auto [end_b, end_a] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
  if (end_b == b.end()) return true;
  // A trailing "" element (path ends in '/') of the outer path does not count.
  return std::next(end_b) == b.end() && end_b->empty();
}

namespace {

// The same file or folder: equivalent() sees hard links and symbolic links
// when both exist; otherwise the resolved paths are compared (an output that
// does not exist yet is never an existing input, but two outputs may clash).
bool SamePath(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

bool IsNone(const std::string& path) { return path.empty() || path == "-"; }

}  // namespace

std::vector<std::string> InputFiles(const std::string& input) {
  std::vector<std::string> files{input};
  std::error_code ec;
  if (!fs::is_directory(input, ec)) return files;
  const fs::path index = fs::path(input) / io::kDatasetIndexFile;
  if (fs::exists(index, ec)) {
    files.push_back(index.string());
    try {
      for (const auto& e : io::ReadDatasetIndex(input).demonstrations) {
        for (const auto& [name, sf] : e.streams)
          files.push_back((fs::path(input) / sf.file).string());
        for (const auto& [level, lf] : e.labels)
          files.push_back((fs::path(input) / lf.file).string());
      }
    } catch (const Error&) {
      // The command's own load reports a bad index (exit 3), after this check.
    }
    return files;
  }
  for (fs::directory_iterator it(input, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.ends_with(".csv") || name.ends_with(".csv.gz")) files.push_back(it->path().string());
  }
  return files;
}

std::vector<std::string> TreeFiles(const std::string& root) {
  std::vector<std::string> files{root};
  std::error_code ec;
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_directory(type_ec)) files.push_back(it->path().string());
  }
  return files;
}

void RefuseInputsAsOutputs(const std::vector<Output>& outputs,
                           const std::vector<std::string>& inputs) {
  for (size_t k = 0; k < outputs.size(); ++k) {
    const Output& out = outputs[k];
    if (IsNone(out.path)) continue;
    for (const std::string& input : inputs) {
      if (SamePath(out.path, input)) {
        throw InvalidArgument(fmt::format(
            "{} {}: is also an input of the command ({}), expected an output path that is "
            "not one of its inputs",
            out.option, out.path, input));
      }
      if (out.replaces_folder && IsInside(input, out.path)) {
        throw InvalidArgument(
            fmt::format("{} {}: holds an input of the command ({}), expected an output folder that "
                        "does not contain its inputs",
                        out.option, out.path, input));
      }
      // An output folder written inside a folder the command reads as a
      // whole (an information system, an importer's source) would become
      // part of that input: `pbd export IS --out IS/x` left IS unopenable.
      std::error_code ec;
      if (out.replaces_folder && fs::is_directory(input, ec) && IsInside(out.path, input)) {
        throw InvalidArgument(
            fmt::format("{} {}: lies inside an input folder of the command ({}), expected an "
                        "output folder outside its inputs",
                        out.option, out.path, input));
      }
    }
    for (size_t j = 0; j < k; ++j) {
      if (!IsNone(outputs[j].path) && SamePath(out.path, outputs[j].path)) {
        throw InvalidArgument(fmt::format("{} {}: is also the path of {}, expected another path",
                                          out.option, out.path, outputs[j].option));
      }
    }
  }
}

}  // namespace apprentice::cli
