// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The sharded reading of a distributed run (docs/distributed.md): one
/// process reads only the sequences of its chunks.

#include <cstddef>
#include <functional>
#include <string>
#include <utility>

#include "apprentice/core/reporter.h"
#include "apprentice/io/sequence_input.h"

namespace apprentice::io {

/// The sequences of `count` that one process reads, as [first, second)
/// (train/sharding.h ShardOf: the files of its chunks).
using ReadRange = std::function<std::pair<size_t, size_t>(size_t count)>;

/// LoadSequenceInput reading only the sequences in range(count): of a CSV
/// folder also the first file, whose columns every file must have; of a
/// dataset the index and only those demonstrations' files (loaded and
/// validated as LoadDataset does). The other sequences are placeholders of 0
/// rows and `columns` columns, with their ids and files; `frames` counts the
/// frames read. An empty `range` reads everything (LoadSequenceInput).
/// @throws InputError naming the file (and line) at fault, as LoadSequenceInput.
SequenceInput LoadSequenceInput(const std::string& path, const std::string& stream,
                                Reporter* reporter, const ReadRange& range);

}  // namespace apprentice::io
