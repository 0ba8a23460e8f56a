// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/assist_frames.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/text.h"
#include "utf8.h"

namespace apprentice::io {
namespace {

bool IsLetter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

// One field: its text (blanks around it dropped) and the byte offset where
// that text starts.
struct Field {
  std::string_view text;
  size_t offset = 0;
};

// The first `keep` fields of `line`, and the count of all of them: past the
// fields a frame can use the rest is only counted, so a line of a million
// commas costs no memory.
std::pair<std::vector<Field>, size_t> SplitFields(std::string_view line, size_t keep) {
  std::vector<Field> fields;
  size_t begin = 0;
  for (;;) {
    const size_t end = std::min(line.find(',', begin), line.size());
    const std::string_view text = TrimBlanks(line.substr(begin, end - begin));
    fields.push_back({text, text.empty() ? begin : static_cast<size_t>(text.data() - line.data())});
    if (end == line.size()) return {std::move(fields), fields.size()};
    if (fields.size() == keep) {
      const auto rest = static_cast<size_t>(
          std::count(line.begin() + static_cast<ptrdiff_t>(end), line.end(), ','));
      return {std::move(fields), keep + rest};
    }
    begin = end + 1;
  }
}

}  // namespace

AssistFrameParser::AssistFrameParser(std::vector<std::string> channels, std::string source)
    : channels_(std::move(channels)), source_(std::move(source)), order_(channels_.size()) {
  if (channels_.empty()) throw InvalidArgument("assist frames: no channel, expected at least one");
  std::set<std::string_view> seen;
  for (size_t k = 0; k < channels_.size(); ++k) {
    const std::string& name = channels_[k];
    if (name.empty() || name.find(',') != std::string::npos || TrimBlanks(name) != name) {
      throw InvalidArgument(fmt::format(
          "assist frames: channel {} is {}, expected a name without commas or blanks around it", k,
          QuoteFound(name)));
    }
    if (!seen.insert(name).second) {
      throw InvalidArgument(
          fmt::format("assist frames: channel {} {} is named twice", k, QuoteFound(name)));
    }
  }
  std::iota(order_.begin(), order_.end(), size_t{0});
}

std::string AssistFrameParser::Header() const {
  std::string header = "time";
  for (const std::string& name : channels_) header += "," + name;
  return header;
}

AssistLine AssistFrameParser::Parse(std::string_view line, int64_t number) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const std::string_view trimmed = TrimBlanks(line);
  if (trimmed.empty()) return {};
  if (IsLetter(trimmed.front())) {
    const std::string_view word =
        trimmed.substr(0, std::min(trimmed.find_first_of(", \t"), trimmed.size()));
    if (word == "time") return ParseHeader(line, number);
    // "nan" or "inf" as the time is a frame, refused as such.
    std::string lower(word.substr(0, 8));
    for (char& ch : lower) ch = static_cast<char>(ch | 0x20);
    if (lower != "nan" && lower != "inf" && lower != "infinity") return ParseCommand(line, number);
  }
  return ParseFrame(line, number);
}

AssistLine AssistFrameParser::ParseFrame(std::string_view line, int64_t number) {
  const size_t want = channels_.size() + 1;
  const auto [fields, count] = SplitFields(line, want);
  if (count != want) {
    ThrowInputError(Location{.file = source_, .line = number, .column = 1},
                    fmt::format("{} fields, expected {}: {}", count, want, Header()));
  }
  AssistLine out;
  out.kind = AssistLineKind::kFrame;
  out.values.resize(channels_.size());
  for (size_t k = 0; k < want; ++k) {
    const Field& f = fields[k];
    const ParsedDouble p = ParseDouble(f.text);
    if (f.text.empty() || p.ec != std::errc() || !p.whole || !std::isfinite(p.value)) {
      ThrowInputError(
          Location{.file = source_, .line = number, .column = ColumnIn(line, f.offset)},
          fmt::format("{} is {}, expected a finite number",
                      k == 0 ? std::string("the time")
                             : fmt::format("field {} ({})", k + 1, channels_[order_[k - 1]]),
                      QuoteFound(f.text)));
    }
    if (k == 0) {
      out.time = p.value;
    } else {
      out.values[order_[k - 1]] = p.value;
    }
  }
  if (frames_ > 0 && !(out.time > last_time_)) {
    ThrowInputError(
        Location{.file = source_, .line = number, .column = ColumnIn(line, fields[0].offset)},
        fmt::format("the time is {}, expected more than the previous frame's {}",
                    QuoteFound(fields[0].text), last_time_));
  }
  last_time_ = out.time;
  ++frames_;
  return out;
}

AssistLine AssistFrameParser::ParseHeader(std::string_view line, int64_t number) {
  if (frames_ > 0) {
    ThrowInputError(Location{.file = source_, .line = number, .column = 1},
                    "a header after the first frame, expected a frame or a command");
  }
  const size_t want = channels_.size() + 1;
  const auto [fields, count] = SplitFields(line, want);
  if (count != want) {
    ThrowInputError(Location{.file = source_, .line = number, .column = 1},
                    fmt::format("header of {} fields, expected {}: {}", count, want, Header()));
  }
  std::vector<size_t> order(channels_.size());
  std::vector<bool> named(channels_.size(), false);
  for (size_t k = 1; k < want; ++k) {
    const auto it = std::find(channels_.begin(), channels_.end(), fields[k].text);
    const int64_t column = ColumnIn(line, fields[k].offset);
    if (it == channels_.end()) {
      ThrowInputError(Location{.file = source_, .line = number, .column = column},
                      fmt::format("header field {} is {}, expected a channel of the model: {}",
                                  k + 1, QuoteFound(fields[k].text), Header()));
    }
    const auto c = static_cast<size_t>(it - channels_.begin());
    if (named[c]) {
      ThrowInputError(Location{.file = source_, .line = number, .column = column},
                      fmt::format("header field {} names {} again", k + 1, QuoteFound(*it)));
    }
    named[c] = true;
    order[k - 1] = c;
  }
  order_ = std::move(order);
  AssistLine out;
  out.kind = AssistLineKind::kHeader;
  return out;
}

AssistLine AssistFrameParser::ParseCommand(std::string_view line, int64_t number) {
  // Words are separated by blanks; the label text is the rest of the line.
  size_t pos = 0;
  auto next_word = [&]() -> Field {
    while (pos < line.size() && IsBlank(line[pos])) ++pos;
    const size_t begin = pos;
    while (pos < line.size() && !IsBlank(line[pos])) ++pos;
    return {line.substr(begin, pos - begin), begin};
  };
  auto at = [&](size_t offset) {
    return Location{.file = source_, .line = number, .column = ColumnIn(line, offset)};
  };
  auto node_of = [&](const Field& f) {
    int32_t node = -1;
    const auto [ptr, ec] = std::from_chars(f.text.data(), f.text.data() + f.text.size(), node);
    if (f.text.empty() || ec != std::errc() || ptr != f.text.data() + f.text.size() || node < 0) {
      ThrowInputError(at(f.offset),
                      fmt::format("node id is {}, expected an integer >= 0", QuoteFound(f.text)));
    }
    return node;
  };
  const Field word = next_word();
  AssistLine out;
  out.kind = AssistLineKind::kCommand;
  AssistCommand& c = out.command;
  auto expect_end = [&](std::string_view usage) {
    const Field extra = next_word();
    if (!extra.text.empty()) {
      ThrowInputError(at(extra.offset),
                      fmt::format("{} after the command, expected the line to end: {}",
                                  QuoteFound(extra.text), usage));
    }
  };
  if (word.text == "flush") {
    c.kind = AssistCommandKind::kFlush;
    expect_end("flush");
  } else if (word.text == "answer") {
    c.kind = AssistCommandKind::kAnswer;
    const Field n = next_word();
    c.node = node_of(n);
    c.node_column = ColumnIn(line, n.offset);
    expect_end("answer N");
  } else if (word.text == "label") {
    c.kind = AssistCommandKind::kLabel;
    const Field n = next_word();
    c.node = node_of(n);
    c.node_column = ColumnIn(line, n.offset);
    const std::string_view text = TrimBlanks(line.substr(pos));
    const size_t text_offset =
        text.empty() ? line.size() : static_cast<size_t>(text.data() - line.data());
    if (text.empty()) {
      ThrowInputError(at(text_offset), "no label text, expected label N TEXT");
    }
    if (text.size() > kMaxAssistLabelBytes) {
      ThrowInputError(at(text_offset + kMaxAssistLabelBytes),
                      fmt::format("label text of {} bytes, expected at most {}", text.size(),
                                  kMaxAssistLabelBytes));
    }
    // The label goes into JSON output lines and the model: UTF-8 text only.
    for (size_t i = 0; i < text.size();) {
      const auto b = static_cast<unsigned char>(text[i]);
      const size_t length = Utf8SequenceLength(text, i);
      if (b < 0x20 || b == 0x7f || length == 0) {
        ThrowInputError(at(text_offset + i),
                        fmt::format("byte 0x{:02x} in the label, expected UTF-8 text without "
                                    "control characters",
                                    b));
      }
      i += length;
    }
    c.text = std::string(text);
  } else {
    ThrowInputError(at(word.offset),
                    fmt::format("{} is not a command, expected a frame ({}) or one of: label N "
                                "TEXT, answer N, flush",
                                QuoteFound(word.text), Header()));
  }
  return out;
}

}  // namespace apprentice::io
