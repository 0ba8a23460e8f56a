// SPDX-License-Identifier: Apache-2.0
// The UCI Libras Movement importer (docs/formats.md section 12.3).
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
using namespace import;

// ---------------------------------------------------------------------------
// Libras

const std::vector<std::string>& LibrasClassNames() {
  // movement_libras.names, section 7 "Attribute Information", attribute 91.
  static const std::vector<std::string> names = {"curved swing",
                                                 "horizontal swing",
                                                 "vertical swing",
                                                 "anti-clockwise arc",
                                                 "clockwise arc",
                                                 "circle",
                                                 "horizontal straight-line",
                                                 "vertical straight-line",
                                                 "horizontal zigzag",
                                                 "vertical zigzag",
                                                 "horizontal wavy",
                                                 "vertical wavy",
                                                 "face-up curve",
                                                 "face-down curve",
                                                 "tremble"};
  return names;
}

Dataset ParseLibras(std::string_view text, const std::string& file) {
  constexpr int64_t kPoints = 45;  // movement_libras.names section 4: 45 frames per video.
  constexpr size_t kFields = 2 * kPoints + 1;
  const size_t start = CheckUtf8Text(text, file);
  std::vector<Channel> channels = {{"x", ""}, {"y", ""}};
  std::vector<Demonstration> demonstrations;
  for (const Line& line : SplitLines(text, start)) {
    if (IsBlankLine(line.text)) continue;
    auto loc = [&](int64_t column) {
      return Location{.file = file, .line = line.number, .column = column};
    };
    std::vector<CsvTextField> fields = SplitCsvLine(line.text, file, line.number);
    if (fields.size() != kFields) {
      ThrowInputError(loc(fields.size() < kFields ? ColumnIn(line.text, line.text.size())
                                                  : fields[kFields].column),
                      fmt::format("expected {} fields (x1,y1,…,x45,y45,class), found {}", kFields,
                                  fields.size()));
    }
    FrameMatrix frames(kPoints, 2);
    for (size_t k = 0; k + 1 < kFields; ++k) {
      auto v = FiniteNumber(fields[k].text);
      if (!v) {
        ThrowInputError(loc(fields[k].column),
                        fmt::format("expected {}{} as a finite number, found {}",
                                    k % 2 == 0 ? "x" : "y", k / 2 + 1, QuoteFound(fields[k].text)));
      }
      frames(static_cast<Eigen::Index>(k / 2), static_cast<Eigen::Index>(k % 2)) = *v;
    }
    const CsvTextField& cls = fields[kFields - 1];
    auto c = Digits(cls.text);
    if (!c || *c < 1 || *c > 15 || cls.text.front() == '0') {
      ThrowInputError(
          loc(cls.column),
          fmt::format("expected the class as an integer 1–15, found {}", QuoteFound(cls.text)));
    }
    Demonstration d;
    d.id = fmt::format("libras_{:03}", demonstrations.size() + 1);
    d.metadata["class"] = std::to_string(*c);
    d.metadata["class_name"] = LibrasClassNames()[static_cast<size_t>(*c - 1)];
    // The trajectories are time-normalised to 45 points; 1 Hz keeps frame = second.
    d.streams.emplace_back("trajectory", TimeSeries::WithRate(std::move(frames), channels, 1.0));
    demonstrations.push_back(std::move(d));
  }
  if (demonstrations.empty()) {
    ThrowInputError(Location{.file = file, .line = 1, .column = 1},
                    fmt::format("expected rows of {} fields, found none", kFields));
  }
  StreamDefinition def{"trajectory", std::move(channels), 1.0};
  return Dataset("libras", {std::move(def)}, {}, std::move(demonstrations));
}

Dataset ImportLibras(const std::string& path) { return ParseLibras(ReadInputFile(path), path); }

}  // namespace apprentice::io
