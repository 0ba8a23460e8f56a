// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/signal_file.h"

#include "apprentice/io/archive.h"

namespace apprentice::io {

Json PcaToJson(const signal::Pca& pca) {
  signal::Validate(pca);
  return WriteDescribed(pca);
}

signal::Pca PcaFromJson(const JsonValue& json) { return ReadDescribed<signal::Pca>(json); }

Json ScalingToJson(const signal::Scaling& scaling) {
  signal::Validate(scaling);
  return WriteDescribed(scaling);
}

signal::Scaling ScalingFromJson(const JsonValue& json) {
  return ReadDescribed<signal::Scaling>(json);
}

}  // namespace apprentice::io
