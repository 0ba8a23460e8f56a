// SPDX-License-Identifier: Apache-2.0
// Live recognition from raw frames (svm_hmm_input_stream.h).
#include "apprentice/recognition/svm_hmm_input_stream.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/features/pipeline.h"

namespace apprentice::recognition {

struct SvmHmmInputStream::Impl {
  Impl(const SvmHmmRecognizer& r, int64_t lag, std::optional<double> rate)
      : recognizer(r), pipeline(Checked(r).pipeline(), rate), decoder(r, lag) {
    const FeatureOptions& o = r.features()->options();
    offsets = o.context_offsets;
    for (int k : offsets) max_offset = std::max<int64_t>(max_offset, k);
  }
  // The recogniser's features, refused where they cannot stream.
  static const FrameFeatures& Checked(const SvmHmmRecognizer& r) {
    if (r.features() == nullptr) {
      throw InvalidArgument(
          "svm-hmm input stream: the recogniser was fitted on feature frames and has no "
          "pipeline; stream feature frames (SvmHmmStream) instead");
    }
    const FrameFeatures& f = *r.features();
    if (f.options().trial_normalisation != "none") {
      throw InvalidArgument(fmt::format(
          "svm-hmm input stream: the recogniser normalises each trial with its own statistics "
          "(trial normalisation {}), which needs the whole trial; fit one without it to stream",
          f.options().trial_normalisation));
    }
    if (!f.pipeline().keeps_time_axis()) {
      throw InvalidArgument(
          "svm-hmm input stream: the feature pipeline changes the frame rate, expected one "
          "output frame per input frame");
    }
    return f;
  }

  // Frame t of the stacked features (StackContext's layout), given the
  // pipeline's output frames up to `last` (the trial's last when finishing).
  void Stack(int64_t t, int64_t last, Eigen::VectorXd& out) const {
    const Eigen::Index d = static_cast<Eigen::Index>(window.front().size());
    out.resize(d * static_cast<Eigen::Index>(1 + 2 * offsets.size()));
    auto frame = [&](int64_t u) -> const Eigen::VectorXd& {
      return window[static_cast<size_t>(std::clamp<int64_t>(u, 0, last) - base)];
    };
    out.head(d) = frame(t);
    for (size_t j = 0; j < offsets.size(); ++j) {
      const Eigen::Index before = d * static_cast<Eigen::Index>(1 + 2 * j);
      out.segment(before, d) = frame(t - offsets[j]);
      out.segment(before + d, d) = frame(t + offsets[j]);
    }
  }

  // Feeds the decoder every stacked frame whose context has arrived (all, at the end).
  void Drain(bool finishing, std::vector<int32_t>& labels) {
    const int64_t last = produced - 1;
    Eigen::VectorXd x;
    while (stacked < produced && (finishing || stacked + max_offset <= last)) {
      Stack(stacked, last, x);
      if (const std::optional<int32_t> l =
              decoder.Push(std::span<const double>(x.data(), static_cast<size_t>(x.size())))) {
        labels.push_back(*l);
      }
      ++stacked;
      // Frames older than every remaining frame's context are dropped.
      while (base < stacked - max_offset && !window.empty()) {
        window.pop_front();
        ++base;
      }
    }
  }

  void Add(const features::StreamOutput& out) {
    for (Eigen::Index r = 0; r < out.size(); ++r) {
      window.emplace_back(out.frames.row(r).transpose());
      ++produced;
    }
  }

  void Clear() {
    pipeline.Reset();
    decoder.Reset();
    window.clear();
    base = produced = stacked = decided = 0;
    last_time.reset();
  }

  SvmHmmRecognizer recognizer;  // A copy: keeps the shared state alive.
  features::StreamingPipeline pipeline;
  SvmHmmStream decoder;
  std::vector<int> offsets;
  int64_t max_offset = 0;
  std::deque<Eigen::VectorXd> window;  // Pipeline output frames base .. produced - 1.
  int64_t base = 0, produced = 0, stacked = 0, decided = 0;
  std::optional<double> last_time;
};

SvmHmmInputStream::SvmHmmInputStream(const SvmHmmRecognizer& recognizer, int64_t lag,
                                     std::optional<double> input_rate_hz)
    : impl_(std::make_unique<Impl>(recognizer, lag, input_rate_hz)) {}
SvmHmmInputStream::~SvmHmmInputStream() = default;
SvmHmmInputStream::SvmHmmInputStream(SvmHmmInputStream&&) noexcept = default;
SvmHmmInputStream& SvmHmmInputStream::operator=(SvmHmmInputStream&&) noexcept = default;

std::vector<int32_t> SvmHmmInputStream::Push(double time, std::span<const double> frame) {
  Impl& m = *impl_;
  // Checked here, so that a bad frame leaves the stream as it was (the
  // pipeline would reset itself).
  if (static_cast<Eigen::Index>(frame.size()) != m.pipeline.num_input_channels()) {
    throw InvalidArgument(
        fmt::format("svm-hmm input stream: expected a frame of {} values, found {}",
                    m.pipeline.num_input_channels(), frame.size()));
  }
  for (size_t c = 0; c < frame.size(); ++c) {
    if (!std::isfinite(frame[c])) {
      throw InvalidArgument(
          fmt::format("svm-hmm input stream: value {} of the frame is {}, expected a finite number",
                      c, frame[c]));
    }
  }
  if (!std::isfinite(time) || (m.last_time && !(time > *m.last_time))) {
    throw InvalidArgument(fmt::format(
        "svm-hmm input stream: time {}, expected a finite time after the previous frame's ({})",
        time, m.last_time ? fmt::format("{}", *m.last_time) : "none"));
  }
  m.Add(m.pipeline.Push(time, frame));
  m.last_time = time;
  std::vector<int32_t> labels;
  m.Drain(false, labels);
  m.decided += static_cast<int64_t>(labels.size());
  return labels;
}

std::vector<int32_t> SvmHmmInputStream::Finish() {
  Impl& m = *impl_;
  try {
    m.Add(m.pipeline.Finish());
    if (m.produced == 0) {
      throw InvalidArgument("svm-hmm input stream: no frame arrived, expected at least one");
    }
    std::vector<int32_t> labels;
    m.Drain(true, labels);
    const std::vector<int32_t> rest = m.decoder.Finish();
    labels.insert(labels.end(), rest.begin(), rest.end());
    m.Clear();
    return labels;
  } catch (...) {
    m.Clear();
    throw;
  }
}

void SvmHmmInputStream::Reset() { impl_->Clear(); }

int64_t SvmHmmInputStream::latency() const {
  return impl_->pipeline.latency() + impl_->max_offset + impl_->decoder.lag();
}
int64_t SvmHmmInputStream::decided() const { return impl_->decided; }
Eigen::Index SvmHmmInputStream::num_input_channels() const {
  return impl_->pipeline.num_input_channels();
}

}  // namespace apprentice::recognition
