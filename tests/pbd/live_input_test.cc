// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/live_input.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "test_util.h"

namespace apprentice::pbd {
namespace {

// A reader over `text` that delivers at most `chunk` bytes per read.
LiveLineReader Over(const std::string& text, size_t chunk, uint64_t max_line = 64) {
  auto pos = std::make_shared<size_t>(0);
  return LiveLineReader(
      [text, chunk, pos](char* out, size_t capacity) {
        const size_t n = std::min({chunk, capacity, text.size() - *pos});
        std::memcpy(out, text.data() + *pos, n);
        *pos += n;
        return n;
      },
      "<stdin>", max_line);
}

TEST(LiveInputTest, LinesSplitAcrossReads) {
  for (size_t chunk : {1, 3, 4096}) {
    LiveLineReader lines = Over("a\nbc\r\n\nlast", chunk);
    std::vector<std::string> got;
    while (auto line = lines.Next()) got.push_back(*line);
    EXPECT_EQ(got, (std::vector<std::string>{"a", "bc\r", "", "last"})) << chunk;
    EXPECT_EQ(lines.number(), 4);
  }
}

TEST(LiveInputTest, NulAndOverLongLinesAreRefusedWhenSeen) {
  LiveLineReader nul = Over(std::string("ok\nab\0c\n", 8), 2);
  EXPECT_EQ(*nul.Next(), "ok");
  APPRENTICE_EXPECT_THROW_WITH(nul.Next(), InputError,
                               "<stdin>:2:3: NUL byte, expected UTF-8 text");
  // Refused at the limit, without waiting for a line end that never comes.
  LiveLineReader endless = Over(std::string(100000, 'x'), 7, 64);
  APPRENTICE_EXPECT_THROW_WITH(endless.Next(), InputError,
                               "<stdin>:1:65: line longer than 64 bytes, the line limit");
  LiveLineReader exact = Over(std::string(64, 'x') + "\n", 5, 64);
  EXPECT_EQ(exact.Next()->size(), 64U);
}

TEST(LiveInputTest, FramesAndTheirErrors) {
  const std::string ones = "0.5,1,2,3,4,5,6,7,8,9,10,0.1,0.2,0.3,1,0,0,0";
  primitives::RawFrame f = ParseLiveFrame(ones + "\r", "s", 1);
  EXPECT_EQ(f.time, 0.5);
  EXPECT_EQ(f.bend[4], 5);
  EXPECT_EQ(f.pressure[0], 6);
  EXPECT_EQ(f.position[2], 0.3);
  EXPECT_EQ(f.quaternion[0], 1);
  f = ParseLiveFrame("0.5,,2,3,4,5,6,7,8,9,10,0.1,0.2,0.3,1,0,0,nan", "s", 1);
  EXPECT_TRUE(std::isnan(f.bend[0]));
  EXPECT_TRUE(std::isnan(f.quaternion[3]));
  APPRENTICE_EXPECT_THROW_WITH(ParseLiveFrame("0.5,1,2", "s", 3), InputError,
                               "s:3:1: 3 fields, expected 18: time,bend_thumb");
  // A line of commas is counted, not stored field by field.
  APPRENTICE_EXPECT_THROW_WITH(ParseLiveFrame(ones + std::string(1000, ','), "s", 2), InputError,
                               "s:2:1: 1018 fields, expected 18");
  APPRENTICE_EXPECT_THROW_WITH(ParseLiveFrame("0.5,1e999" + std::string(16, ','), "s", 4),
                               InputError, "s:4:5: field 2 is \"1e999\", expected a finite number");
  APPRENTICE_EXPECT_THROW_WITH(ParseLiveFrame(std::string(17, ','), "s", 5), InputError,
                               "s:5:1: the time is empty, expected seconds");
}

}  // namespace
}  // namespace apprentice::pbd
