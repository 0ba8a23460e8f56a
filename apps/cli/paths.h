// SPDX-License-Identifier: Apache-2.0
#pragma once

// Helpers several CLI commands share: choosing a dataset's stream, keeping
// an output folder out of the input, and refusing an output that is one of
// the command's inputs (docs/formats.md section 1.3).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/io/sequence_input.h"

namespace apprentice::cli {

using io::FindStream;

/// True when `inner` is `outer` or lies below it (after resolving both).
bool IsInside(const std::filesystem::path& inner, const std::filesystem::path& outer);

/// What an input argument stands for, for RefuseInputsAsOutputs: a file
/// itself; a dataset folder, the folder, its dataset.json and every file its
/// index names (an index that does not parse names none: the command's own
/// load reports it); any other folder, the folder and its CSV files.
std::vector<std::string> InputFiles(const std::string& input);

/// A folder read as a whole tree (an information system, an importer's
/// source): the folder and every file below it.
std::vector<std::string> TreeFiles(const std::string& root);

/// One output of a command: its option and path ("" or "-" = none).
struct Output {
  std::string_view option;
  std::string path;
  /// The output is a folder written whole (dataset import, pbd import and
  /// export): an input inside it is refused too, and so is the output
  /// inside an input folder.
  bool replaces_folder = false;
};

/// Refuses an output that is one of `inputs` (the same file or folder, by
/// std::filesystem::equivalent when both exist, else by weakly_canonical
/// paths), or the same path as another output, before anything is read.
/// @throws InvalidArgument (exit 2) naming the option, the path and the input.
void RefuseInputsAsOutputs(const std::vector<Output>& outputs,
                           const std::vector<std::string>& inputs);

}  // namespace apprentice::cli
