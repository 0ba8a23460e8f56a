// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/labels_csv.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/text.h"

namespace apprentice::io {

std::string_view ToString(LabelUnits units) {
  return units == LabelUnits::kSeconds ? "s" : "frames";
}

LabelUnits ParseLabelUnits(std::string_view text) {
  if (text == "s") return LabelUnits::kSeconds;
  if (text == "frames") return LabelUnits::kFrames;
  throw InvalidArgument(fmt::format("label units \"{}\", expected \"s\" or \"frames\"", text));
}

std::vector<RawSegment> ParseLabelCsv(std::string_view content, std::string_view file,
                                      LabelUnits units) {
  TextLines lines(content, CheckUtf8Text(content, file));
  std::vector<RawSegment> out;
  bool header_seen = false;
  while (lines.Next()) {
    const std::string_view line = lines.line();
    const int64_t line_number = lines.number();
    auto loc = [&](int64_t column) {
      return Location{.file = std::string(file), .line = line_number, .column = column};
    };
    if (IsBlankLine(line)) {
      if (!header_seen)
        ThrowInputError(loc(1), "expected the header start,end,label, found an empty line");
      continue;  // Blank lines between segments are harmless here.
    }
    std::vector<CsvTextField> fields = SplitCsvLine(line, file, line_number);
    if (!header_seen) {
      static constexpr const char* kHeader[] = {"start", "end", "label"};
      for (size_t k = 0; k < 3; ++k) {
        if (k >= fields.size()) {
          ThrowInputError(
              loc(ColumnIn(line, line.size())),
              fmt::format("expected the header start,end,label, found {}", QuoteFound(line)));
        }
        if (fields[k].text != kHeader[k]) {
          ThrowInputError(loc(fields[k].column),
                          fmt::format("expected the header field \"{}\", found {}", kHeader[k],
                                      QuoteFound(fields[k].text)));
        }
      }
      if (fields.size() > 3) {
        ThrowInputError(loc(fields[3].column),
                        fmt::format("expected the header start,end,label, found an extra field {}",
                                    QuoteFound(fields[3].text)));
      }
      header_seen = true;
      continue;
    }
    if (fields.size() < 3) {
      ThrowInputError(loc(ColumnIn(line, line.size())),
                      fmt::format("expected 3 fields (start,end,label), found {}", fields.size()));
    }
    if (fields.size() > 3) {
      ThrowInputError(loc(fields[3].column),
                      fmt::format("expected 3 fields (start,end,label), found {}", fields.size()));
    }
    auto number = [&](const CsvTextField& f, const char* what) {
      const ParsedDouble r = ParseDouble(f.text);
      const double v = r.value;
      const bool ok =
          !f.text.empty() && r.ec == std::errc() && !r.underflow && r.whole && std::isfinite(v);
      if (units == LabelUnits::kFrames) {
        if (!ok || v < 0 || v != std::floor(v) || v > 9e15) {
          ThrowInputError(loc(f.column),
                          fmt::format("expected the {} frame as an integer ≥ 0, found {}", what,
                                      QuoteFound(f.text)));
        }
      } else if (!ok) {
        ThrowInputError(loc(f.column), fmt::format("expected the {} time in seconds, found {}",
                                                   what, QuoteFound(f.text)));
      }
      return v;
    };
    RawSegment s;
    s.start = number(fields[0], "start");
    s.end = number(fields[1], "end");
    s.label = fields[2].text;
    s.line = line_number;
    s.start_column = fields[0].column;
    s.end_column = fields[1].column;
    s.label_column = fields[2].column;
    if (!(s.end > s.start)) {
      ThrowInputError(loc(s.end_column),
                      fmt::format("expected an end after the start {} (end is exclusive), found {}",
                                  fields[0].text, QuoteFound(fields[1].text)));
    }
    if (s.label.empty())
      ThrowInputError(loc(s.label_column), "expected a label, found an empty field");
    out.push_back(std::move(s));
  }
  if (!header_seen) {
    ThrowInputError(Location{.file = std::string(file), .line = 1, .column = 1},
                    "empty file, expected the header start,end,label");
  }
  return out;
}

Segments ResolveSegments(const std::vector<RawSegment>& raw, std::string_view file,
                         LabelUnits units, const TimeSeries& stream, LabelVocabulary& vocabulary,
                         bool grow_vocabulary) {
  std::vector<Segment> segments;
  segments.reserve(raw.size());
  const int64_t n = stream.num_frames();
  // A segment may end up to half a frame period past the stream's end time in
  // seconds (rounding of times written with few digits).
  const double period = n > 0 ? stream.duration() / static_cast<double>(n) : 0.0;
  for (const RawSegment& r : raw) {
    auto loc = [&](int64_t column) {
      return Location{.file = std::string(file), .line = r.line, .column = column};
    };
    int32_t label;
    if (auto id = vocabulary.Find(r.label)) {
      label = *id;
    } else if (grow_vocabulary) {
      label = vocabulary.Add(r.label);
    } else {
      std::string known;
      for (const auto& name : vocabulary.names()) known += (known.empty() ? "" : ", ") + name;
      ThrowInputError(loc(r.label_column),
                      fmt::format("label {} is not in the vocabulary, expected one of: {}",
                                  QuoteFound(r.label), known.empty() ? "(none)" : known));
    }
    int64_t start, end;
    if (units == LabelUnits::kFrames) {
      start = static_cast<int64_t>(r.start);
      end = static_cast<int64_t>(r.end);
      if (end > n) {
        ThrowInputError(
            loc(r.end_column),
            fmt::format("segment ends at frame {}, beyond the stream's end, expected ≤ {}", end,
                        n));
      }
    } else {
      if (r.end > stream.end_time() + 0.5 * period + 1e-9) {
        ThrowInputError(
            loc(r.end_column),
            fmt::format("segment ends at {} s, beyond the stream's end, expected ≤ {} s", r.end,
                        stream.end_time()));
      }
      if (r.start < stream.start_time() - 0.5 * period - 1e-9) {
        ThrowInputError(
            loc(r.start_column),
            fmt::format("segment starts at {} s, before the stream's start, expected ≥ {} s",
                        r.start, stream.start_time()));
      }
      start = stream.FrameAtOrAfter(r.start);
      end = r.end >= stream.end_time() ? n : stream.FrameAtOrAfter(r.end);
      if (end <= start) {
        ThrowInputError(
            loc(r.start_column),
            fmt::format(
                "segment [{}, {}) s covers no frame, expected at least one frame time inside it",
                r.start, r.end));
      }
    }
    if (!segments.empty()) {
      const Segment& p = segments.back();
      if (start < p.start) {
        ThrowInputError(
            loc(r.start_column),
            "segment starts before the previous one, expected segments ordered by start");
      }
      if (start < p.end) {
        ThrowInputError(
            loc(r.start_column),
            fmt::format("segment overlaps the previous one (which ends at frame {}), expected "
                        "non-overlapping segments",
                        p.end));
      }
    }
    segments.push_back(Segment{start, end, label, std::nullopt});
  }
  return Segments(std::move(segments));
}

std::string FormatLabelCsv(const Segments& segments, const LabelVocabulary& vocabulary) {
  std::string out = "start,end,label\n";
  for (const Segment& s : segments) {
    const std::string field = CsvField(vocabulary.Name(s.label));
    out += fmt::format("{},{},{}\n", s.start, s.end, field);
  }
  return out;
}

}  // namespace apprentice::io
