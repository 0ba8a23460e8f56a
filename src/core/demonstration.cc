// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/demonstration.h"

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice {

const TimeSeries& Demonstration::stream(const std::string& name) const {
  for (const auto& [n, s] : streams) {
    if (n == name) return s;
  }
  throw InvalidArgument(fmt::format("demonstration \"{}\" has no stream \"{}\"", id, name));
}

const TimeSeries& Demonstration::primary_stream() const {
  if (streams.empty()) throw InvalidArgument(fmt::format("demonstration \"{}\" has no stream", id));
  return streams.front().second;
}

const LabelTrack* Demonstration::FindLabels(const std::string& level) const {
  auto it = labels.find(level);
  return it == labels.end() ? nullptr : &it->second;
}

const std::string* Demonstration::FindMetadata(const std::string& key) const {
  auto it = metadata.find(key);
  return it == metadata.end() ? nullptr : &it->second;
}

}  // namespace apprentice
