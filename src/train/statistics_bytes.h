// SPDX-License-Identifier: Apache-2.0
#pragma once

// The bytes of E-step statistics sent between the ranks of a distributed run:
// core/chunk_exchange.h, under the names src/train uses. Private to src/train.

#include "apprentice/core/chunk_exchange.h"

namespace apprentice::train {

using apprentice::GatherChunks;
using apprentice::PutArray;
using apprentice::PutInt;
using StatisticsReader = apprentice::ChunkReader;

}  // namespace apprentice::train
