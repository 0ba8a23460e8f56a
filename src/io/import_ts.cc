// SPDX-License-Identifier: Apache-2.0
// The UEA/UCR `.ts` importer (docs/formats.md section 12.2).
#include "apprentice/io/importers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"
#include "import_text.h"

namespace apprentice::io {
namespace fs = std::filesystem;
using namespace import;

namespace {

// ---------------------------------------------------------------------------
// .ts header

enum TsTag : int {
  kProblemName,
  kTimeStamps,
  kMissing,
  kUnivariate,
  kDimensions,
  kEqualLength,
  kSeriesLength,
  kClassLabel,
  kData,
  kTagCount
};
constexpr std::array<const char*, kTagCount> kTsTags = {
    "@problemName", "@timeStamps",   "@missing",    "@univariate", "@dimensions",
    "@equalLength", "@seriesLength", "@classLabel", "@data"};

std::string TsHeaderOrder() {
  std::string out;
  for (const char* t : kTsTags) out += (out.empty() ? "" : ", ") + std::string(t);
  return out;
}

bool IsNameCharacter(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
}

// Bytes of blanks at the start of `s` (all of it when it is blank).
size_t LeadingBlanks(std::string_view s) {
  size_t n = 0;
  while (n < s.size() && IsBlank(s[n])) ++n;
  return n;
}

}  // namespace

// ---------------------------------------------------------------------------
// UEA/UCR .ts

TsFile ParseTs(std::string_view text, const std::string& file) {
  const size_t start = CheckUtf8Text(text, file);
  const std::vector<Line> lines = SplitLines(text, start);
  TsFile ts;
  std::array<int64_t, kTagCount> seen{};  // Line of each tag, 0 = absent.
  int last_tag = -1;
  bool univariate = false;
  std::optional<int64_t> declared_dimensions;
  size_t i = 0;
  // Header: comments and tags up to @data.
  for (; i < lines.size() && seen[kData] == 0; ++i) {
    const Line& line = lines[i];
    std::string_view trimmed = TrimBlanks(line.text);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    auto loc = [&](size_t offset) {
      return Location{.file = file, .line = line.number, .column = ColumnIn(line.text, offset)};
    };
    std::vector<Token> t = SplitBlanks(line.text);
    if (trimmed.front() != '@') {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("expected a header tag (@…) or a comment (#) before @data, "
                                  "found {}",
                                  QuoteFound(t[0].text)));
    }
    const std::string tag = Lower(t[0].text);
    int index = -1;
    for (int k = 0; k < kTagCount; ++k) {
      if (tag == Lower(kTsTags[static_cast<size_t>(k)])) index = k;
    }
    if (tag == "@targetlabel") {
      ThrowInputError(loc(t[0].offset),
                      "expected @classLabel: regression files (@targetLabel) are not supported");
    }
    if (index < 0) {
      ThrowInputError(loc(t[0].offset), fmt::format("expected one of the tags {}, found {}",
                                                    TsHeaderOrder(), QuoteFound(t[0].text)));
    }
    const auto u = static_cast<size_t>(index);
    if (seen[u] != 0) {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("expected each tag once, found a second {} (first on line {})",
                                  kTsTags[u], seen[u]));
    }
    if (index < last_tag) {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("expected {} before {} (the header order is {})", kTsTags[u],
                                  kTsTags[static_cast<size_t>(last_tag)], TsHeaderOrder()));
    }
    seen[u] = line.number;
    last_tag = index;
    auto value_count = [&](size_t expected) {
      if (t.size() - 1 != expected) {
        ThrowInputError(loc(t.size() - 1 < expected ? line.text.size() : t[expected + 1].offset),
                        fmt::format("expected {} value{} after {}, found {}", expected,
                                    expected == 1 ? "" : "s", kTsTags[u], t.size() - 1));
      }
    };
    auto boolean = [&](const Token& v) {
      const std::string b = Lower(v.text);
      if (b != "true" && b != "false") {
        ThrowInputError(loc(v.offset), fmt::format("expected true or false after {}, found {}",
                                                   kTsTags[u], QuoteFound(v.text)));
      }
      return b == "true";
    };
    auto positive = [&](const Token& v) {
      auto n = Digits(v.text);
      if (!n || *n < 1 || *n > 100000000) {
        ThrowInputError(loc(v.offset), fmt::format("expected a positive integer after {}, found {}",
                                                   kTsTags[u], QuoteFound(v.text)));
      }
      return *n;
    };
    switch (index) {
      case kProblemName: {
        value_count(1);
        std::string_view name = t[1].text;
        // The name becomes the dataset name and the prefix of file names.
        auto bad = std::find_if_not(name.begin(), name.end(), IsNameCharacter);
        if (bad != name.end()) {
          ThrowInputError(loc(t[1].offset + static_cast<size_t>(bad - name.begin())),
                          fmt::format("expected a problem name of letters, digits, '_', '-' and "
                                      "'.', found {}",
                                      QuoteFound(name)));
        }
        ts.problem_name = std::string(name);
        break;
      }
      case kTimeStamps:
        value_count(1);
        if (boolean(t[1])) {
          ThrowInputError(loc(t[1].offset),
                          "expected @timeStamps false: time-stamped .ts files are not supported "
                          "(apprentice reads equally spaced series; give the rate with --rate)");
        }
        break;
      case kMissing:
        value_count(1);
        ts.missing = boolean(t[1]);
        break;
      case kUnivariate:
        value_count(1);
        univariate = boolean(t[1]);
        break;
      case kDimensions:
        value_count(1);
        declared_dimensions = positive(t[1]);
        break;
      case kEqualLength:
        value_count(1);
        ts.equal_length = boolean(t[1]);
        break;
      case kSeriesLength:
        value_count(1);
        ts.series_length = positive(t[1]);
        break;
      case kClassLabel: {
        if (t.size() < 2) value_count(1);
        if (!boolean(t[1])) {
          ThrowInputError(loc(t[1].offset),
                          "expected @classLabel true: unlabelled .ts files are not supported");
        }
        if (t.size() < 3) {
          ThrowInputError(loc(line.text.size()),
                          "expected the class labels after @classLabel true, found none");
        }
        for (size_t k = 2; k < t.size(); ++k) {
          std::string label(t[k].text);
          if (std::find(ts.class_labels.begin(), ts.class_labels.end(), label) !=
              ts.class_labels.end()) {
            ThrowInputError(
                loc(t[k].offset),
                fmt::format("expected distinct class labels, found {} twice", QuoteFound(label)));
          }
          ts.class_labels.push_back(std::move(label));
        }
        break;
      }
      case kData:
        value_count(0);
        break;
      default:
        APPRENTICE_DEMAND(false);
    }
  }
  const int64_t end_line = lines.empty() ? 1 : lines.back().number;
  if (seen[kData] == 0) {
    ThrowInputError(Location{.file = file, .line = end_line, .column = 1},
                    "expected @data after the header, found the end of the file");
  }
  for (int k : {kProblemName, kTimeStamps, kUnivariate, kClassLabel}) {
    if (seen[static_cast<size_t>(k)] == 0) {
      ThrowInputError(Location{.file = file, .line = seen[kData], .column = 1},
                      fmt::format("expected {} before @data, found none (the header order is {})",
                                  kTsTags[static_cast<size_t>(k)], TsHeaderOrder()));
    }
  }
  if (univariate) {
    if (declared_dimensions && *declared_dimensions != 1) {
      ThrowInputError(Location{.file = file, .line = seen[kDimensions], .column = 1},
                      fmt::format("expected @dimensions 1 with @univariate true, found {}",
                                  *declared_dimensions));
    }
    ts.dimensions = 1;
  } else if (declared_dimensions) {
    ts.dimensions = *declared_dimensions;
  }

  // Cases.
  for (; i < lines.size(); ++i) {
    const Line& line = lines[i];
    std::string_view trimmed = TrimBlanks(line.text);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    auto loc = [&](size_t offset) {
      return Location{.file = file, .line = line.number, .column = ColumnIn(line.text, offset)};
    };
    // Field boundaries at ':'.
    std::vector<size_t> starts = {0};
    for (size_t p = line.text.find(':'); p != std::string_view::npos;
         p = line.text.find(':', p + 1)) {
      starts.push_back(p + 1);
    }
    const size_t channels = starts.size() - 1;
    auto field = [&](size_t k) {
      const size_t b = starts[k];
      const size_t e = k + 1 < starts.size() ? starts[k + 1] - 1 : line.text.size();
      return line.text.substr(b, e - b);
    };
    if (ts.dimensions == 0) {
      if (channels == 0) {
        ThrowInputError(loc(line.text.size()),
                        "expected channels and a class label separated by ':', found no ':'");
      }
      ts.dimensions = static_cast<int64_t>(channels);  // No @dimensions: the first case sets it.
    }
    const auto d = static_cast<size_t>(ts.dimensions);
    if (channels != d) {
      ThrowInputError(loc(channels < d ? line.text.size() : starts[d]),
                      fmt::format("expected {} channel{} and the class label separated by ':', "
                                  "found {} channel{}",
                                  d, d == 1 ? "" : "s", channels, channels == 1 ? "" : "s"));
    }
    TsCase c;
    c.line = line.number;
    std::string_view label = TrimBlanks(field(d));
    const size_t label_offset = starts[d] + LeadingBlanks(field(d));
    if (std::find(ts.class_labels.begin(), ts.class_labels.end(), label) == ts.class_labels.end()) {
      ThrowInputError(loc(std::min(label_offset, line.text.size())),
                      fmt::format("expected a class label declared by @classLabel ({}), found {}",
                                  Join(ts.class_labels, ", "), QuoteFound(label)));
    }
    c.label = std::string(label);
    std::vector<std::vector<double>> columns(d);
    for (size_t k = 0; k < d; ++k) {
      std::string_view f = field(k);
      size_t p = 0;
      while (true) {
        const size_t comma = f.find(',', p);
        const size_t e = comma == std::string_view::npos ? f.size() : comma;
        std::string_view raw = f.substr(p, e - p);
        std::string_view value = TrimBlanks(raw);
        const size_t offset = starts[k] + p + LeadingBlanks(raw);
        if (value == "?") {
          if (!ts.missing) {
            ThrowInputError(loc(offset),
                            "expected a number, found \"?\" (the header declares @missing false)");
          }
          columns[k].push_back(std::numeric_limits<double>::quiet_NaN());
        } else {
          auto v = FiniteNumber(value);
          if (!v) {
            ThrowInputError(loc(std::min(offset, line.text.size())),
                            fmt::format("expected a finite number in dim_{}, found {}", k,
                                        value.empty() ? "an empty value" : QuoteFound(value)));
          }
          columns[k].push_back(*v);
        }
        if (comma == std::string_view::npos) break;
        p = comma + 1;
      }
      if (columns[k].size() != columns[0].size()) {
        ThrowInputError(loc(starts[k]),
                        fmt::format("expected {} values in dim_{} (as many as in dim_0), found {}",
                                    columns[0].size(), k, columns[k].size()));
      }
    }
    const auto length = static_cast<int64_t>(columns[0].size());
    if (ts.equal_length) {
      const int64_t expected = ts.series_length
                                   ? *ts.series_length
                                   : (ts.cases.empty() ? length : ts.cases.front().values.rows());
      if (length != expected) {
        ThrowInputError(
            loc(0),
            fmt::format("expected {} values per channel ({}), found {}", expected,
                        ts.series_length ? "@seriesLength" : "@equalLength true, as the first case",
                        length));
      }
    }
    c.values.resize(length, ts.dimensions);
    for (size_t k = 0; k < d; ++k) {
      for (int64_t t = 0; t < length; ++t) {
        c.values(t, static_cast<Eigen::Index>(k)) = columns[k][static_cast<size_t>(t)];
      }
    }
    ts.cases.push_back(std::move(c));
  }
  if (ts.cases.empty()) {
    ThrowInputError(Location{.file = file, .line = end_line, .column = 1},
                    "expected at least one case after @data, found none");
  }
  return ts;
}

std::string TsSplitName(const std::string& path) {
  std::string stem = fs::path(path).filename().string();
  for (std::string_view ext : {".gz", ".ts"}) {
    if (stem.size() > ext.size() && Lower(stem.substr(stem.size() - ext.size())) == ext)
      stem.resize(stem.size() - ext.size());
  }
  const std::string lower = Lower(stem);
  for (std::string_view split : {"_train", "_test"}) {
    if (lower.size() > split.size() && lower.ends_with(split)) return std::string(split.substr(1));
  }
  return stem;
}

Dataset ImportTs(std::span<const std::string> files, const TsImportOptions& options) {
  if (files.empty()) throw InvalidArgument("expected at least one .ts file, found none");
  if (!(options.rate_hz > 0) || !std::isfinite(options.rate_hz)) {
    throw InvalidArgument(fmt::format("expected a positive rate in Hz, found {}", options.rate_hz));
  }
  Problems problems;
  std::vector<std::optional<TsFile>> parsed(files.size());
  for (size_t k = 0; k < files.size(); ++k) {
    try {
      parsed[k] = ParseTs(ReadInputFile(files[k]), files[k]);
      ProgressTo(options.reporter, "importing", static_cast<int64_t>(k + 1),
                 static_cast<int64_t>(files.size()));
    } catch (const InputError& e) {
      problems.Add(e);
    }
  }
  problems.ThrowIfAny();
  const TsFile& first = *parsed.front();
  std::map<std::string, std::string> split_file;
  for (size_t k = 0; k < files.size(); ++k) {
    const TsFile& ts = *parsed[k];
    const Location where{.file = files[k]};
    if (ts.problem_name != first.problem_name) {
      problems.Add(where, fmt::format("expected @problemName {} (as in {}), found {}",
                                      first.problem_name, files[0], QuoteFound(ts.problem_name)));
    }
    if (ts.dimensions != first.dimensions) {
      problems.Add(where, fmt::format("expected {} dimensions (as in {}), found {}",
                                      first.dimensions, files[0], ts.dimensions));
    }
    std::vector<std::string> a = ts.class_labels, b = first.class_labels;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) {
      problems.Add(
          where, fmt::format("expected the class labels {} (as in {}), found {}",
                             Join(first.class_labels, " "), files[0], Join(ts.class_labels, " ")));
    }
    const std::string split = TsSplitName(files[k]);
    if (auto [it, inserted] = split_file.emplace(split, files[k]); !inserted) {
      problems.Add(where, fmt::format("expected one file per split, found split \"{}\" also in {}",
                                      split, it->second));
    }
  }
  problems.ThrowIfAny();

  std::vector<Channel> channels;
  for (int64_t k = 0; k < first.dimensions; ++k) channels.push_back({fmt::format("dim_{}", k), ""});
  std::vector<Demonstration> demonstrations;
  for (size_t k = 0; k < files.size(); ++k) {
    const std::string split = TsSplitName(files[k]);
    int64_t number = 0;
    for (TsCase& c : parsed[k]->cases) {
      Demonstration d;
      d.id = fmt::format("{}_{}_{:04}", first.problem_name, split, ++number);
      d.metadata["split"] = split;
      d.metadata["class"] = c.label;
      d.streams.emplace_back("series",
                             TimeSeries::WithRate(std::move(c.values), channels, options.rate_hz));
      demonstrations.push_back(std::move(d));
    }
  }
  StreamDefinition def{"series", std::move(channels), options.rate_hz};
  return Dataset(first.problem_name, {std::move(def)}, {}, std::move(demonstrations));
}

}  // namespace apprentice::io
