// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/csv.h"

#include <zlib.h>

#include <cmath>
#include <limits>
#include <random>

#include <fmt/format.h>

#include "test_util.h"

namespace apprentice::io {
namespace {

using ::testing::HasSubstr;

// The diagnostic of parsing `text` as a recording (rate 10 Hz unless it has a time column).
std::string ErrorOf(const std::string& text, std::optional<double> rate = 10.0) {
  try {
    ParseTimeSeriesCsv(text, "f.csv",
                       {.rate_hz = text.rfind("time", 0) == 0 ? std::nullopt : rate});
  } catch (const InputError& e) {
    return e.diagnostics().front().ToString();
  }
  return "no error";
}

TEST(CsvTest, ParsesTimeColumnValuesAndMissingValues) {
  TimeSeries ts = ParseTimeSeriesCsv("time,a,b\n0,1.5,-2e-3\n0.5,,nan\n1.25, +3 ,NaN\n", "f.csv");
  ASSERT_EQ(ts.num_frames(), 3);
  ASSERT_EQ(ts.num_channels(), 2);
  EXPECT_EQ(ts.channels()[0].name, "a");
  EXPECT_EQ(ts.timestamps(), (std::vector<double>{0, 0.5, 1.25}));
  EXPECT_EQ(ts.frames()(0, 0), 1.5);
  EXPECT_EQ(ts.frames()(0, 1), -2e-3);
  EXPECT_TRUE(std::isnan(ts.frames()(1, 0)));
  EXPECT_TRUE(std::isnan(ts.frames()(1, 1)));
  EXPECT_EQ(ts.frames()(2, 0), 3.0);
  EXPECT_TRUE(std::isnan(ts.frames()(2, 1)));
}

// dataset init --time-column (issue 21): the named column, at any position,
// is the timestamps; it must be there; "time" stays reserved beside it.
TEST(CsvTest, NamedTimeColumnAtAnyPosition) {
  const NumericTable t = ParseNumericCsv("a,stamp,b\n1,0,2\n3,0.5,4\n", "f.csv", "stamp");
  EXPECT_EQ(t.header, (std::vector<std::string>{"a", "b"}));
  ASSERT_TRUE(t.time.has_value());
  EXPECT_EQ(*t.time, (std::vector<double>{0, 0.5}));
  EXPECT_EQ(t.values(1, 0), 3.0);
  EXPECT_EQ(t.values(1, 1), 4.0);
  EXPECT_EQ(ParseNumericCsv("a,b,stamp\n1,2,7\n", "f.csv", "stamp").values(0, 1), 2.0);
  // Without the option a first column "stamp" is a channel.
  EXPECT_FALSE(ParseNumericCsv("stamp,a\n0,1\n", "f.csv").time.has_value());

  auto error = [](const std::string& text) {
    return apprentice::testing::MessageOf<InputError>(
        [&] { ParseNumericCsv(text, "f.csv", "stamp"); });
  };
  EXPECT_THAT(error("a,b\n1,2\n"),
              HasSubstr("f.csv:1:1: expected a time column named \"stamp\" (the time column "
                        "given), found the columns a,b"));
  EXPECT_THAT(error("a,stamp,time\n1,0,2\n"),
              HasSubstr("f.csv:1:9: a column named \"time\" besides the time column \"stamp\""));
  EXPECT_THAT(error("a,stamp\n1,0\n2,0\n"),
              HasSubstr("f.csv:3:3: expected a time after 0 (strictly increasing), found 0"));
  EXPECT_THAT(error("a,stamp\n1,\n"), HasSubstr("f.csv:2:3: expected a time in seconds, found a "
                                                "missing value"));
  EXPECT_THAT(error("a,stamp,b\n1,0\n"),
              HasSubstr("f.csv:2:4: expected 3 fields (as in the header), found 2"));
  EXPECT_THAT(error("a,stamp\n1,0,5\n"),
              HasSubstr("f.csv:2:5: expected 2 fields (as in the header), found 3"));
  // "--time-column time" requires the column, anywhere.
  EXPECT_EQ(*ParseNumericCsv("a,time\n1,4\n", "f.csv", "time").time, std::vector<double>{4});
}

TEST(CsvTest, AcceptsBomCrlfAndMissingFinalNewline) {
  TimeSeries ts = ParseTimeSeriesCsv("\xEF\xBB\xBFtime,a\r\n0,1\r\n1,2", "f.csv");
  EXPECT_EQ(ts.channels()[0].name, "a");
  EXPECT_EQ(ts.num_frames(), 2);
  EXPECT_EQ(ts.frames()(1, 0), 2.0);
}

TEST(CsvTest, RejectsCrOnlyLineEnds) {
  // Read as one line, a CR-only file would be a header of channels "a\r0"
  // and no frames.
  EXPECT_EQ(ErrorOf("time,a\r0,1\r0.1,2\r"),
            "f.csv:1:7: carriage return inside the header line (CR-only line ends?), expected "
            "lines ending in \\n or \\r\\n");
  // A quoted CR is part of a channel name, as FormatTimeSeriesCsv writes it.
  TimeSeries ts = ParseTimeSeriesCsv("\"a\rb\",c\r\n1,2\r\n", "f.csv", {.rate_hz = 10.0});
  EXPECT_EQ(ts.channels()[0].name, "a\rb");
  EXPECT_EQ(ts.num_frames(), 1);
}

TEST(CsvTest, RateWithoutTimeColumnAndQuotedHeader) {
  TimeSeries ts = ParseTimeSeriesCsv("\"x, left\",\"say \"\"hi\"\"\"\n1,2\n3,4\n\n\n", "f.csv",
                                     {.rate_hz = 50.0});
  EXPECT_EQ(ts.channels()[0].name, "x, left");
  EXPECT_EQ(ts.channels()[1].name, "say \"hi\"");
  EXPECT_EQ(ts.rate_hz(), 50.0);
  EXPECT_EQ(ts.num_frames(), 2);  // Trailing blank lines are not frames.
  EXPECT_DOUBLE_EQ(ts.Time(1), 0.02);
}

TEST(CsvTest, RejectsAmbiguousOrMissingTimeBase) {
  EXPECT_THAT(ErrorOf("a\n1\n", std::nullopt),
              HasSubstr("f.csv:1:1: expected a first column named \"time\""));
  try {
    ParseTimeSeriesCsv("time,a\n0,1\n", "f.csv", {.rate_hz = 10.0});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("time column and a sample rate"));
  }
}

TEST(CsvTest, ErrorsNameLineAndColumn) {
  // Columns are 1-based characters where the offending field starts; for a short row, the end of
  // the line.
  EXPECT_EQ(ErrorOf("a,b,c\n1,2,3\n4,5\n"),
            "f.csv:3:4: expected 3 fields (as in the header), found 2");
  EXPECT_EQ(ErrorOf("a,b\n1,2,3,4\n"), "f.csv:2:5: expected 2 fields (as in the header), found 4");
  EXPECT_EQ(ErrorOf("a,b\n1,x1\n"), "f.csv:2:3: expected a number, found \"x1\"");
  EXPECT_EQ(ErrorOf("a,b\n1,-inf\n"), "f.csv:2:3: expected a finite number, found \"-inf\"");
  EXPECT_EQ(ErrorOf("a,a\n1,2\n"),
            "f.csv:1:3: duplicate column \"a\", expected unique channel names");
  EXPECT_EQ(ErrorOf("a, \n1,2\n"),
            "f.csv:1:4: empty name for column 2, expected a channel name in the header");
  EXPECT_EQ(ErrorOf("time,a\n0,1\n0,2\n"),
            "f.csv:3:1: expected a time after 0 (strictly increasing), found 0");
  EXPECT_EQ(ErrorOf("time,a\n0,1\nnan,2\n"),
            "f.csv:3:1: expected a time in seconds, found a missing value");
  EXPECT_EQ(ErrorOf("a\n1\n\n2\n"),
            "f.csv:3:1: expected 1 fields (as in the header), found an empty line");
  EXPECT_EQ(
      ErrorOf("a,time\n1,2\n"),
      "f.csv:1:3: a column named \"time\" at position 2, expected the time column first (or a "
      "channel of another name)");
  EXPECT_EQ(ErrorOf(""), "f.csv:1:1: empty file, expected a header row of channel names");
  EXPECT_EQ(ErrorOf("\"a,b\n1\n"),
            "f.csv:1:1: unterminated quoted header field, expected a closing \"");
  // Columns count characters, not bytes: "e" is two bytes.
  EXPECT_EQ(ErrorOf("é,é\n1,2\n"),
            "f.csv:1:3: duplicate column \"é\", expected unique channel names");
  EXPECT_EQ(ErrorOf("a,b\né,2\n"), "f.csv:2:1: expected a number, found \"é\"");
}

TEST(CsvTest, UnderflowReadsAsTheNearestDouble) {
  // strtod's result is the reference: 1e-400 underflows to 0, 3e-320 is subnormal.
  TimeSeries ts = ParseTimeSeriesCsv("a,b\n1e-400,-3e-320\n", "f.csv", {.rate_hz = 1.0});
  EXPECT_EQ(ts.frames()(0, 0), 0.0);
  EXPECT_EQ(ts.frames()(0, 1), std::strtod("-3e-320", nullptr));
  EXPECT_EQ(ErrorOf("a\n-1e400\n"),
            "f.csv:2:1: expected a number within the range of a double, found \"-1e400\"");
}

TEST(CsvTest, RateSeriesWithStartTimeKeepsItsTimes) {
  TimeSeries ts = TimeSeries::WithRate(FrameMatrix::Constant(3, 1, 2.0), {{"a", ""}}, 4.0, 10.0);
  EXPECT_TRUE(CsvHasTimeColumn(ts));
  TimeSeries back = ParseTimeSeriesCsv(FormatTimeSeriesCsv(ts), "f.csv");
  EXPECT_EQ(back.timestamps(), (std::vector<double>{10.0, 10.25, 10.5}));
  EXPECT_FALSE(CsvHasTimeColumn(TimeSeries::WithRate(FrameMatrix::Zero(2, 1), {{"a", ""}}, 4.0)));
}

TEST(CsvTest, RejectsNonUtf8) {
  EXPECT_EQ(ErrorOf(std::string("a\n1\n\xff\n")),
            "f.csv:3:1: invalid UTF-8 byte 0xFF, expected UTF-8 text");
  EXPECT_EQ(ErrorOf(std::string("\xff\xfe"
                                "a\0\n\0",
                                6)),
            "f.csv:1:1: the file is UTF-16 text (byte-order mark), expected UTF-8");
  EXPECT_EQ(ErrorOf(std::string("a\0,\0b\0", 7)),
            "f.csv:1:2: NUL byte (the file looks like UTF-16 text), expected UTF-8");
  // Overlong encoding of '/' and a UTF-16 surrogate are invalid UTF-8.
  EXPECT_THAT(ErrorOf(std::string("a\xc0\xaf\n")), HasSubstr("f.csv:1:2: invalid UTF-8 byte 0xC0"));
  EXPECT_THAT(ErrorOf(std::string("a\xed\xa0\x80\n")),
              HasSubstr("f.csv:1:2: invalid UTF-8 byte 0xED"));
}

TEST(CsvTest, FormatReadsBackBitExactly) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1e3);
  FrameMatrix x(50, 3);
  for (int r = 0; r < 50; ++r) {
    for (int c = 0; c < 3; ++c) x(r, c) = noise(rng) * std::pow(10.0, (r % 7) - 3);
  }
  x(3, 1) = std::numeric_limits<double>::quiet_NaN();
  x(4, 2) = std::numeric_limits<double>::denorm_min();
  x(5, 0) = -0.0;
  std::vector<double> t(50);
  for (int r = 0; r < 50; ++r) t[r] = 0.1 * r + 1e-7 * noise(rng) * 1e-3;
  std::sort(t.begin(), t.end());
  TimeSeries ts = TimeSeries::WithTimestamps(x, {{"p", ""}, {"q,r", ""}, {"s", ""}}, t);
  TimeSeries back = ParseTimeSeriesCsv(FormatTimeSeriesCsv(ts), "f.csv");
  EXPECT_EQ(back.timestamps(), ts.timestamps());
  EXPECT_EQ(back.channels(), ts.channels());
  for (int r = 0; r < 50; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (std::isnan(x(r, c))) {
        EXPECT_TRUE(std::isnan(back.frames()(r, c)));
      } else {
        EXPECT_EQ(back.frames()(r, c), x(r, c)) << r << "," << c;
      }
    }
  }
  EXPECT_TRUE(std::signbit(back.frames()(5, 0)));
}

TEST(CsvTest, ReadsGzipTransparently) {
  testing::TempDir dir;
  const std::string text = "time,a\n0,1\n0.5,2\n";
  gzFile f = gzopen((dir / "x.csv.gz").c_str(), "wb");
  gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
  gzclose(f);
  // Also a gzip file without the .gz extension: recognised by its magic bytes.
  std::filesystem::copy_file(dir / "x.csv.gz", dir / "y.csv");
  for (const char* name : {"x.csv.gz", "y.csv"}) {
    TimeSeries ts = ReadTimeSeriesCsv(dir / name);
    EXPECT_EQ(ts.num_frames(), 2);
    EXPECT_EQ(ts.frames()(1, 0), 2.0);
  }
}

TEST(CsvTest, LargeRandomFileMatchesStrtod) {
  // Reference: strtod on the same text (the C library's correctly rounded conversion).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  std::string text = "a,b,c,d\n";
  std::vector<double> expected;
  for (int r = 0; r < 5000; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::string field = fmt::format("{:.{}g}", u(rng), 1 + (r + c) % 17);
      expected.push_back(std::strtod(field.c_str(), nullptr));
      text += field;
      text += c == 3 ? '\n' : ',';
    }
  }
  TimeSeries ts = ParseTimeSeriesCsv(text, "big.csv", {.rate_hz = 100.0});
  ASSERT_EQ(ts.num_frames(), 5000);
  for (int r = 0; r < 5000; ++r) {
    for (int c = 0; c < 4; ++c)
      ASSERT_EQ(ts.frames()(r, c), expected[static_cast<size_t>(r * 4 + c)]);
  }
}

TEST(CsvRowReaderTest, ReadsFixedHeaderRowsAndLocatesProblems) {
  CsvRowReader rows("\xEF\xBB\xBFt,x\r\n0.5, 2\r\n1e-400,3\n\n \n", "f.csv", "t,x");
  ASSERT_TRUE(rows.Next());
  EXPECT_EQ(rows.Number(rows.fields()[0], "a time"), 0.5);
  EXPECT_EQ(rows.Number(rows.fields()[1], "a number"), 2.0);
  ASSERT_TRUE(rows.Next());
  EXPECT_EQ(rows.Number(rows.fields()[0], "a time"), 0.0);  // underflow: the nearest double
  EXPECT_FALSE(rows.Next());
  auto error = [](const std::string& text) {
    return testing::MessageOf<InputError>([&] {
      CsvRowReader r(text, "f.csv", "t,x");
      while (r.Next()) {
        for (const auto& f : r.fields()) (void)r.Number(f, "a number");
      }
    });
  };
  EXPECT_EQ(error(""), "f.csv:1:1: empty file, expected the header row \"t,x\"");
  EXPECT_EQ(error("t,y\n"), "f.csv:1:3: expected the header field \"x\", found \"y\"");
  EXPECT_EQ(error("t\n"), "f.csv:1:2: expected 2 header fields (t,x), found 1");
  EXPECT_EQ(error("t,x\n1,2,3\n"), "f.csv:2:5: expected 2 fields (t,x), found 3");
  EXPECT_EQ(error("t,x\n\n1,2\n"),
            "f.csv:2:1: expected a row t,x (blank lines may only end the file), found an empty "
            "line");
  EXPECT_EQ(error("t,x\n1,abc\n"), "f.csv:2:3: expected a number, found \"abc\"");
  EXPECT_EQ(error("t,x\n1,1e400\n"),
            "f.csv:2:3: expected a number within the range of a double, found \"1e400\"");
  EXPECT_EQ(error("t,x\n1,inf\n"), "f.csv:2:3: expected a number (finite), found \"inf\"");
  EXPECT_EQ(error("t,x\n1,\n"), "f.csv:2:3: expected a number, found an empty field");
}

}  // namespace
}  // namespace apprentice::io
