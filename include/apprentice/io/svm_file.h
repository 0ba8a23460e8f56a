// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The JSON members of a trained classify::Svm inside a model file
/// (docs/formats.md): "num_classes", "dimension", "c", "gamma",
/// "trained_classes", "class_sv_counts", "support_vectors", "coefficients",
/// "rho", and "prob_a" / "prob_b" with probabilities. Every double comes back
/// bit for bit (nlohmann writes the shortest representation that round-trips).

#include "apprentice/classify/svm.h"
#include "apprentice/io/json.h"

namespace apprentice::io {

/// @throws InvalidArgument on an untrained Svm or a non-finite value.
Json SvmToJson(const classify::Svm& svm);
/// Reads the members of `json` (an envelope's "format", "version", "kind" and
/// "provenance" are allowed beside them).
/// @throws InputError at the JSON Pointer of the first bad member.
classify::Svm SvmFromJson(const JsonValue& json);

}  // namespace apprentice::io
