// SPDX-License-Identifier: Apache-2.0
// Fuzzes the client-message parser of `apprentice serve` (serve/protocol.h):
// any bytes must give a hello, a frame, an end or a MessageError (and, for a
// predictor session, an assist frame, an end or a MessageError) -- never a
// crash, a throw or a deep recursion -- and whatever it gives must format
// back to valid JSON (an error is echoed to the client) that parses the same.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <nlohmann/json.hpp>

#include "apprentice/serve/protocol.h"

namespace {

bool Same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace apprentice::serve;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const ClientMessage m = ParseClientMessage(text, 1);
  if (const auto* e = std::get_if<MessageError>(&m)) {
    if (!nlohmann::json::accept(Format(*e))) std::abort();
  } else if (const auto* f = std::get_if<Frame>(&m)) {
    const ClientMessage again = ParseClientMessage(FormatFrame(f->frame), 2);
    const auto* g = std::get_if<Frame>(&again);
    if (!g || !Same(g->frame.time, f->frame.time)) std::abort();
    for (size_t i = 0; i < f->frame.bend.size(); ++i) {
      if (!Same(g->frame.bend[i], f->frame.bend[i])) std::abort();
    }
  } else if (const auto* h = std::get_if<Hello>(&m)) {
    if (!std::holds_alternative<Hello>(ParseClientMessage(FormatHello(*h), 2))) std::abort();
  }
  // A predictor session's parser (3 channels) on the same bytes.
  const AssistMessage a = ParseAssistMessage(text, 1, 3);
  if (const auto* e = std::get_if<MessageError>(&a)) {
    if (!nlohmann::json::accept(Format(*e))) std::abort();
  } else if (const auto* f = std::get_if<AssistFrame>(&a)) {
    const AssistMessage again = ParseAssistMessage(FormatAssistFrame(f->time, f->values), 2, 3);
    const auto* g = std::get_if<AssistFrame>(&again);
    if (!g || g->time != f->time || g->values != f->values) std::abort();
  }
  return 0;
}
