// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The JSON forms of fitted signal transforms, as pipeline files hold them
/// (docs/formats.md): a PCA and a scaling.

#include "apprentice/io/json.h"
#include "apprentice/signal/pca.h"
#include "apprentice/signal/scaling.h"

namespace apprentice::io {

/// {"mean", "components", "explained_variance", "explained_variance_ratio", "whiten"}.
/// @throws InvalidArgument for an invalid PCA.
Json PcaToJson(const signal::Pca& pca);
/// Parses and validates the JSON form; unknown members are refused.
/// @throws InputError at the offending pointer, e.g.
///   `m.json:/components/1: expected rows orthonormal within 1e-08, found a dot product 0.3 with
///   row 0`.
signal::Pca PcaFromJson(const JsonValue& json);

/// {"type": ..., "offset": [...], "scale": [...]} (signal::Describe of a Scaling).
/// @throws InvalidArgument for invalid parameters.
Json ScalingToJson(const signal::Scaling& scaling);
/// Parses and validates the JSON form; unknown members are refused.
/// @throws InputError at the offending pointer, e.g.
///   `f.json:/scale/0: expected a positive number, found 0`.
signal::Scaling ScalingFromJson(const JsonValue& json);

}  // namespace apprentice::io
