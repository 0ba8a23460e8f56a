// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The line protocol of `apprentice assist live` (docs/formats.md, "The assist
/// live protocol"): seed 004's D-dimensional frames (section VII.B: position,
/// angular velocity and wrench, 12 values) as CSV lines "time,v1,...,vD" in
/// the model's channel order (or in the order a header line names them), and
/// the partner's answers as command lines ("label N TEXT", "answer N",
/// "flush"). A format, so it lives in io: the CLI and the fuzz target
/// (tests/fuzz/assist_frame_fuzz.cc) share it. Lines come from a bounded
/// line reader (pbd::LiveLineReader), so this parser sees at most one line
/// of io::DefaultReadLimits().max_line_bytes.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace apprentice::io {

/// The longest label text a "label" command may carry, in bytes.
inline constexpr size_t kMaxAssistLabelBytes = 256;

/// A command line: the partner's word for the learner (seed 004 section V).
enum class AssistCommandKind {
  kLabel,   ///< "label N TEXT": node N is called TEXT.
  kAnswer,  ///< "answer N": the next primitive is node N (the answer to a query).
  kFlush,   ///< "flush": the demonstration ended (learn its last primitive).
};

struct AssistCommand {
  AssistCommandKind kind = AssistCommandKind::kFlush;
  int32_t node = -1;        ///< kLabel, kAnswer: the node id (>= 0).
  std::string text;         ///< kLabel: the label, blanks around it dropped.
  int64_t node_column = 1;  ///< Character column of the node id (for errors).
};

enum class AssistLineKind {
  kBlank,    ///< An empty or blank line: ignored.
  kHeader,   ///< "time,NAME,...": names the columns of the frames that follow.
  kFrame,    ///< "time,v1,...,vD".
  kCommand,  ///< A command (AssistCommand).
};

struct AssistLine {
  AssistLineKind kind = AssistLineKind::kBlank;
  double time = 0.0;           ///< kFrame: seconds, finite, increasing.
  std::vector<double> values;  ///< kFrame: D finite values, in channel order.
  AssistCommand command;       ///< kCommand.
};

/// Parses the lines of one stream in order: it keeps the column order a
/// header set and the last frame's time.
class AssistFrameParser {
 public:
  /// `channels`: the model's channel names in its order (at least one; names
  /// unique and without commas); `source` names the stream in messages
  /// ("<stdin>").
  /// @throws InvalidArgument for no channel, a duplicate name or a comma.
  AssistFrameParser(std::vector<std::string> channels, std::string source);

  /// One line without its "\n" (a trailing "\r" is dropped), `number` its
  /// 1-based line number.
  /// @throws InputError at source:number:column for: a field that is not a
  ///   finite number (empty, "nan", "inf" included), a count of fields other
  ///   than 1 + D, a time not greater than the previous frame's, a header that
  ///   does not name every channel once (or comes after a frame), an unknown
  ///   command, a node id that is not an integer in [0, 2^31), a label that is
  ///   empty, longer than kMaxAssistLabelBytes or holds a control byte. The
  ///   parser is unchanged by a line it refuses.
  AssistLine Parse(std::string_view line, int64_t number);

  /// "time,NAME1,...,NAMED": the header of the model's own order.
  std::string Header() const;
  const std::vector<std::string>& channels() const { return channels_; }
  /// Frames parsed so far.
  int64_t frames() const { return frames_; }

 private:
  AssistLine ParseFrame(std::string_view line, int64_t number);
  AssistLine ParseHeader(std::string_view line, int64_t number);
  AssistLine ParseCommand(std::string_view line, int64_t number);

  std::vector<std::string> channels_;
  std::string source_;
  // order_[k]: the channel index that field k + 1 of a frame holds.
  std::vector<size_t> order_;
  int64_t frames_ = 0;
  double last_time_ = 0.0;
};

}  // namespace apprentice::io
