// SPDX-License-Identifier: Apache-2.0
#include "apprentice/features/steps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/chunk_exchange.h"
#include "apprentice/io/signal_file.h"
#include "apprentice/signal/derivative.h"
#include "apprentice/signal/edge_mode.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/moving_average.h"
#include "apprentice/signal/pca.h"
#include "apprentice/signal/resample.h"
#include "apprentice/signal/rotation.h"
#include "apprentice/signal/savgol.h"
#include "apprentice/signal/scaling.h"
#include "apprentice/train/sharding.h"

namespace apprentice::features {

// ---------------------------------------------------------------------------
// Buffers and channel selection.

void FrameBuffer::Append(double time, std::span<const double> frame) {
  APPRENTICE_DEMAND(static_cast<Eigen::Index>(frame.size()) == num_channels_);
  times_.push_back(time);
  values_.insert(values_.end(), frame.begin(), frame.end());
}

double* FrameBuffer::AppendUninitialised(double time) {
  times_.push_back(time);
  values_.resize(values_.size() + static_cast<size_t>(num_channels_));
  return values_.data() + values_.size() - static_cast<size_t>(num_channels_);
}

namespace {

std::string ChannelList(const std::vector<Channel>& channels) {
  std::string list;
  for (const auto& c : channels) list += fmt::format("{}{}", list.empty() ? "" : ", ", c.name);
  return list.empty() ? "(none)" : list;
}

}  // namespace

std::vector<Eigen::Index> SelectChannels(const std::vector<Channel>& channels,
                                         std::span<const std::string> patterns,
                                         bool in_input_order) {
  std::vector<Eigen::Index> out;
  std::vector<bool> taken(channels.size(), false);
  for (const auto& pattern : patterns) {
    bool matched = false;
    for (size_t c = 0; c < channels.size(); ++c) {
      if (!MatchGlob(pattern, channels[c].name)) continue;
      matched = true;
      if (!taken[c]) {
        taken[c] = true;
        out.push_back(static_cast<Eigen::Index>(c));
      }
    }
    if (!matched) {
      throw InvalidArgument(
          fmt::format("channels: expected a name or pattern matching one of {}, "
                      "found {}",
                      ChannelList(channels), QuoteFound(pattern)));
    }
  }
  if (in_input_order) std::sort(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------------------
// Step base.

std::vector<Channel> Step::Bind(const std::vector<Channel>& input) {
  std::vector<Eigen::Index> selected = Select(input);
  const bool same = bound_ && input == input_;
  input_ = input;
  selected_ = std::move(selected);
  if (!same) Unfit();
  bound_ = true;
  std::vector<Channel> output = OutputChannels();
  for (size_t i = 0; i < output.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (output[i].name == output[j].name) {
        bound_ = false;
        throw InvalidArgument(
            fmt::format("{}: the output would have two channels called {}, expected unique names "
                        "(rename with a select step or set a prefix)",
                        name(), QuoteFound(output[i].name)));
      }
    }
  }
  output_ = std::move(output);
  return output_;
}

void Step::Fit(size_t /*count*/, const SequenceSource& /*sequence*/,
               Communicator& /*communicator*/) {}
void Step::LoadFitted(const io::JsonValue& /*step_json*/) {}

void Step::PatternsToJson(io::Json& parameters) const {
  if (patterns_) parameters["channels"] = *patterns_;
}

std::vector<Eigen::Index> Step::Select(const std::vector<Channel>& input) const {
  if (!patterns_) {
    std::vector<Eigen::Index> all(input.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Eigen::Index>(i);
    return all;
  }
  return SelectChannels(input, *patterns_, true);
}

namespace {

// A series with the time axis of `like` and new frames / channels.
TimeSeries WithFrames(const TimeSeries& like, FrameMatrix frames, std::vector<Channel> channels) {
  if (like.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), std::move(channels), *like.rate_hz(),
                                like.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), std::move(channels), like.timestamps());
}

// A learning step's fitter over `count` sequences: one fitter per fixed chunk
// (train/sharding.h), `add(fitter, i)` for each sequence i of the chunk, the
// chunks of this rank summed here and every chunk's fitter merged in chunk
// order on every rank (core/chunk_exchange.h), so the parameters are the
// same bits for any number of processes or threads, one process included.
template <class Fitter, class Add>
Fitter FitByChunks(const Fitter& empty, size_t count, Communicator& communicator, Add&& add) {
  const size_t chunks = train::ChunkCount(count);
  Fitter total = empty;
  GatherChunks(
      communicator, chunks,
      [&](size_t first, size_t last) {
        std::vector<std::string> packs;
        for (size_t c = first; c < last; ++c) {
          Fitter f = empty;
          const size_t end = train::ChunkBegin(c + 1, count, chunks);
          for (size_t i = train::ChunkBegin(c, count, chunks); i < end; ++i) add(f, i);
          packs.push_back(f.ToBytes());
        }
        return packs;
      },
      [&](std::string_view bytes) { total.Merge(Fitter::FromBytes(bytes)); });
  return total;
}

// ---------------------------------------------------------------------------
// Parameter parsing: every failure is an InputError at the JSON pointer.

template <class F>
auto AtPointer(const io::JsonValue& where, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    where.Fail(e.what());
  }
}

std::optional<std::vector<std::string>> ParsePatterns(const io::JsonValue& p) {
  auto v = p.Find("channels");
  if (!v) return std::nullopt;
  if (v->is_string()) return std::vector<std::string>{v->Name()};
  std::vector<std::string> out = v->Strings();
  if (out.empty()) v->Fail("expected a non-empty list of channel names or patterns, found []");
  for (size_t i = 0; i < out.size(); ++i) {
    if (out[i].empty()) v->At(i).Fail("expected a non-empty string, found \"\"");
  }
  return out;
}

// A median's passes converge to a root signal after a few (seed 001 uses 2);
// past 100 the cost is the only effect, and a slip such as 2e9 never ends.
constexpr int64_t kMaxRepeat = 100;

int IntParam(const io::JsonValue& p, std::string_view key, int fallback, int64_t min = INT32_MIN,
             int64_t max = INT32_MAX) {
  auto v = p.Find(key);
  return v ? static_cast<int>(v->Int(min, max)) : fallback;
}
double NumberParam(const io::JsonValue& p, std::string_view key, double fallback) {
  auto v = p.Find(key);
  return v ? v->Number() : fallback;
}
bool BoolParam(const io::JsonValue& p, std::string_view key, bool fallback) {
  auto v = p.Find(key);
  return v ? v->Bool() : fallback;
}
int RequiredInt(const io::JsonValue& p, std::string_view key, int64_t min = INT32_MIN,
                int64_t max = INT32_MAX) {
  return static_cast<int>(p.At(key).Int(min, max));
}
signal::EdgeMode ModeParam(const io::JsonValue& p, signal::EdgeMode fallback) {
  auto v = p.Find("mode");
  if (!v) return fallback;
  return AtPointer(*v, [&] { return signal::ParseEdgeMode(v->String()); });
}
signal::NanPolicy NanParam(const io::JsonValue& p) {
  auto v = p.Find("nan");
  if (!v) return signal::NanPolicy::kIgnore;
  return AtPointer(*v, [&] { return signal::ParseNanPolicy(v->String()); });
}

// ---------------------------------------------------------------------------
// Streaming plumbing.

// A FIFO of timed frames: the input frames a filter has not yet returned, so
// the channels it does not touch come out with the filtered ones. Grows by
// doubling and never shrinks: allocation-free once it holds the latency.
class FrameRing {
 public:
  FrameRing(Eigen::Index width, size_t capacity)
      : width_(static_cast<size_t>(width) + 1), capacity_(std::max<size_t>(capacity, 1)) {
    data_.resize(capacity_ * width_);
  }
  void Push(double time, std::span<const double> frame) {
    if (count_ == capacity_) Grow();
    double* slot = data_.data() + ((head_ + count_) % capacity_) * width_;
    slot[0] = time;
    std::copy(frame.begin(), frame.end(), slot + 1);
    ++count_;
  }
  size_t size() const { return count_; }
  double front_time() const { return data_[head_ * width_]; }
  const double* front() const { return data_.data() + head_ * width_ + 1; }
  void Pop() {
    APPRENTICE_DEMAND(count_ > 0);
    head_ = (head_ + 1) % capacity_;
    --count_;
  }
  void Clear() { head_ = count_ = 0; }

 private:
  void Grow() {
    std::vector<double> bigger(2 * capacity_ * width_);
    for (size_t i = 0; i < count_; ++i) {
      const double* from = data_.data() + ((head_ + i) % capacity_) * width_;
      std::copy(from, from + width_, bigger.data() + i * width_);
    }
    data_ = std::move(bigger);
    capacity_ *= 2;
    head_ = 0;
  }

  size_t width_, capacity_;
  size_t head_ = 0, count_ = 0;
  std::vector<double> data_;
};

// A 1:1 filter over the selected channels (one output frame per input frame,
// in order, possibly later).
class FrameFilter {
 public:
  virtual ~FrameFilter() = default;
  virtual ConstFramesView Push(double time, std::span<const double> frame) = 0;
  virtual ConstFramesView Flush() = 0;
  virtual void Reset() = 0;
};

template <class S>
class TimelessFilter : public FrameFilter {
 public:
  explicit TimelessFilter(S s) : s_(std::move(s)) {}
  ConstFramesView Push(double /*time*/, std::span<const double> frame) override {
    return s_.Push(frame);
  }
  ConstFramesView Flush() override { return s_.Flush(); }
  void Reset() override { s_.Reset(); }

 private:
  S s_;
};

class DerivativeFilter : public FrameFilter {
 public:
  explicit DerivativeFilter(signal::StreamingDerivative s) : s_(std::move(s)) {}
  ConstFramesView Push(double time, std::span<const double> frame) override {
    return s_.Push(time, frame);
  }
  ConstFramesView Flush() override { return s_.Flush(); }
  void Reset() override { s_.Reset(); }

 private:
  signal::StreamingDerivative s_;
};

// Where output column j comes from: input column `source[j]` when >= 0, else
// filter column -1 - source[j].
using Layout = std::vector<Eigen::Index>;

// Runs a FrameFilter on the selected channels and assembles each output frame
// from the filter's values and the delayed input frame.
class SubsetStream : public StepStream {
 public:
  SubsetStream(std::unique_ptr<FrameFilter> filter, std::vector<Eigen::Index> selected,
               Layout layout, Eigen::Index input_width, Eigen::Index latency)
      : filter_(std::move(filter)),
        selected_(std::move(selected)),
        layout_(std::move(layout)),
        gathered_(selected_.size()),
        pending_(input_width, static_cast<size_t>(2 * latency + 2)) {}

  void Push(double time, std::span<const double> frame, FrameBuffer& out) override {
    for (size_t k = 0; k < selected_.size(); ++k) gathered_[k] = frame[selected_[k]];
    ConstFramesView done = filter_->Push(time, gathered_);
    pending_.Push(time, frame);
    Emit(done, out);
  }
  void Flush(FrameBuffer& out) override {
    std::optional<ConstFramesView> done;
    try {
      done.emplace(filter_->Flush());
    } catch (...) {
      pending_.Clear();
      throw;
    }
    Emit(*done, out);
    APPRENTICE_DEMAND(pending_.size() == 0);
  }
  void Reset() override {
    filter_->Reset();
    pending_.Clear();
  }

 private:
  void Emit(const ConstFramesView& done, FrameBuffer& out) {
    for (Eigen::Index r = 0; r < done.rows(); ++r) {
      APPRENTICE_DEMAND(pending_.size() > 0);
      double* dst = out.AppendUninitialised(pending_.front_time());
      const double* in = pending_.front();
      for (size_t j = 0; j < layout_.size(); ++j) {
        const Eigen::Index s = layout_[j];
        dst[j] = s >= 0 ? in[s] : done(r, -1 - s);
      }
      pending_.Pop();
    }
  }

  std::unique_ptr<FrameFilter> filter_;
  std::vector<Eigen::Index> selected_;
  Layout layout_;
  std::vector<double> gathered_;
  FrameRing pending_;
};

// ---------------------------------------------------------------------------
// Steps that run a 1:1 filter over the selected channels: the window filters
// and the derivatives.

class FilterStep : public Step {
 public:
  using Step::Step;

  TimeSeries Apply(const TimeSeries& series) const override {
    APPRENTICE_DEMAND(bound() && series.channels() == input_channels());
    const FrameMatrix sub = series.frames()(Eigen::all, selected());
    const FrameMatrix filtered = Filter(sub, series);
    const Layout layout = MakeLayout();
    FrameMatrix out(series.num_frames(), static_cast<Eigen::Index>(layout.size()));
    for (Eigen::Index t = 0; t < out.rows(); ++t) {
      for (size_t j = 0; j < layout.size(); ++j) {
        const Eigen::Index s = layout[j];
        out(t, static_cast<Eigen::Index>(j)) = s >= 0 ? series.frames()(t, s) : filtered(t, -1 - s);
      }
    }
    return WithFrames(series, std::move(out), output_channels());
  }

  std::unique_ptr<StepStream> Stream(std::optional<double> input_rate_hz) const override {
    APPRENTICE_DEMAND(bound());
    return std::make_unique<SubsetStream>(
        MakeFilter(static_cast<Eigen::Index>(selected().size()), input_rate_hz), selected(),
        MakeLayout(), static_cast<Eigen::Index>(input_channels().size()), latency());
  }

 protected:
  /// The filtered selected channels of `series` (its frames(all, selected)).
  virtual FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries& series) const = 0;
  virtual std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index channels,
                                                  std::optional<double> rate_hz) const = 0;
  /// The name and unit of a filtered channel.
  virtual Channel Rename(const Channel& c) const { return c; }
  /// True: the filtered channels are appended after all input channels;
  /// false: each replaces its input channel in place.
  virtual bool appends() const { return false; }

  std::vector<Channel> OutputChannels() const override {
    std::vector<Channel> out;
    for (Eigen::Index s : MakeLayout()) {
      out.push_back(s >= 0 ? input_channels()[static_cast<size_t>(s)]
                           : Rename(input_channels()[static_cast<size_t>(selected()[-1 - s])]));
    }
    return out;
  }

 private:
  Layout MakeLayout() const {
    const auto d = static_cast<Eigen::Index>(input_channels().size());
    Layout layout;
    if (appends()) {
      for (Eigen::Index c = 0; c < d; ++c) layout.push_back(c);
      for (size_t k = 0; k < selected().size(); ++k)
        layout.push_back(-1 - static_cast<Eigen::Index>(k));
      return layout;
    }
    std::vector<Eigen::Index> position(static_cast<size_t>(d), -1);
    for (size_t k = 0; k < selected().size(); ++k)
      position[static_cast<size_t>(selected()[k])] = static_cast<Eigen::Index>(k);
    for (Eigen::Index c = 0; c < d; ++c) {
      const Eigen::Index k = position[static_cast<size_t>(c)];
      layout.push_back(k >= 0 ? -1 - k : c);
    }
    return layout;
  }
};

// seed 001 section 4.3: "median filter ... length of the filter was 7 and it was applied twice".
class MedianStep : public FilterStep {
 public:
  MedianStep(Location origin, std::optional<std::vector<std::string>> patterns,
             signal::MedianOptions o)
      : FilterStep(std::move(origin), std::move(patterns)), o_(o) {}
  std::string_view name() const override { return "median"; }
  io::Json ToJson() const override {
    io::Json p = {{"window", o_.window},
                  {"repeat", o_.repeat},
                  {"mode", signal::ToString(o_.mode)},
                  {"cval", o_.cval},
                  {"nan", signal::ToString(o_.nan)}};
    PatternsToJson(p);
    return {{"median", std::move(p)}};
  }
  Eigen::Index latency() const override {
    return static_cast<Eigen::Index>(o_.repeat) * (o_.window / 2);
  }
  Eigen::Index extent() const override { return o_.window; }

 protected:
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries&) const override {
    return signal::MedianFilter(sub, o_);
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k, std::optional<double>) const override {
    return std::make_unique<TimelessFilter<signal::StreamingMedian>>(
        signal::StreamingMedian(k, o_));
  }

 private:
  signal::MedianOptions o_;
};

// seed 001 section 4.3: a Gaussian filter on the finger positions and on the velocity.
class GaussianStep : public FilterStep {
 public:
  GaussianStep(Location origin, std::optional<std::vector<std::string>> patterns,
               signal::GaussianOptions o)
      : FilterStep(std::move(origin), std::move(patterns)), o_(o) {}
  std::string_view name() const override { return "gaussian"; }
  io::Json ToJson() const override {
    io::Json p = {{"sigma", o_.sigma}, {"truncate", o_.truncate}};
    if (o_.radius) p["radius"] = *o_.radius;
    p["mode"] = signal::ToString(o_.mode);
    p["cval"] = o_.cval;
    p["nan"] = signal::ToString(o_.nan);
    PatternsToJson(p);
    return {{"gaussian", std::move(p)}};
  }
  Eigen::Index latency() const override { return signal::GaussianRadius(o_); }
  Eigen::Index extent() const override {
    return 2 * static_cast<Eigen::Index>(signal::GaussianRadius(o_)) + 1;
  }
  // Without "radius" the truncation radius is truncate * sigma.
  std::string_view extent_parameter() const override { return o_.radius ? "radius" : "sigma"; }

 protected:
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries&) const override {
    return signal::GaussianFilter(sub, o_);
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k, std::optional<double>) const override {
    return std::make_unique<TimelessFilter<signal::StreamingGaussian>>(
        signal::StreamingGaussian(k, o_));
  }

 private:
  signal::GaussianOptions o_;
};

class MovingAverageStep : public FilterStep {
 public:
  MovingAverageStep(Location origin, std::optional<std::vector<std::string>> patterns,
                    signal::MovingAverageOptions o)
      : FilterStep(std::move(origin), std::move(patterns)), o_(o) {}
  std::string_view name() const override { return "moving_average"; }
  io::Json ToJson() const override {
    io::Json p = {{"window", o_.window},
                  {"mode", signal::ToString(o_.mode)},
                  {"cval", o_.cval},
                  {"nan", signal::ToString(o_.nan)}};
    PatternsToJson(p);
    return {{"moving_average", std::move(p)}};
  }
  Eigen::Index latency() const override { return o_.window / 2; }
  Eigen::Index extent() const override { return o_.window; }

 protected:
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries&) const override {
    return signal::MovingAverageFilter(sub, o_);
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k, std::optional<double>) const override {
    return std::make_unique<TimelessFilter<signal::StreamingMovingAverage>>(
        signal::StreamingMovingAverage(k, o_));
  }

 private:
  signal::MovingAverageOptions o_;
};

class SavgolStep : public FilterStep {
 public:
  SavgolStep(Location origin, std::optional<std::vector<std::string>> patterns,
             signal::SavgolOptions o)
      : FilterStep(std::move(origin), std::move(patterns)), o_(o) {}
  std::string_view name() const override { return "savgol"; }
  io::Json ToJson() const override {
    io::Json p = {{"window", o_.window}, {"polyorder", o_.polyorder},         {"deriv", o_.deriv},
                  {"delta", o_.delta},   {"mode", signal::ToString(o_.mode)}, {"cval", o_.cval}};
    PatternsToJson(p);
    return {{"savgol", std::move(p)}};
  }
  // With "interp" the first window/2 + 1 outputs all wait for frame window - 1,
  // which is window - 1 frames of latency for output 0.
  Eigen::Index latency() const override {
    return o_.mode == signal::EdgeMode::kInterp ? o_.window - 1 : o_.window / 2;
  }
  Eigen::Index extent() const override { return o_.window; }

 protected:
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries&) const override {
    return signal::SavgolFilter(sub, o_);
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k, std::optional<double>) const override {
    return std::make_unique<TimelessFilter<signal::StreamingSavgol>>(
        signal::StreamingSavgol(k, o_));
  }
  Channel Rename(const Channel& c) const override {
    if (o_.deriv == 0) return c;
    static constexpr std::array<std::string_view, 4> kSuffix = {"", "_velocity", "_acceleration",
                                                                "_jerk"};
    Channel out = c;
    out.name += o_.deriv < 4 ? std::string(kSuffix[static_cast<size_t>(o_.deriv)])
                             : fmt::format("_d{}", o_.deriv);
    if (!out.unit.empty()) out.unit += o_.deriv == 1 ? "/s" : fmt::format("/s^{}", o_.deriv);
    return out;
  }

 private:
  signal::SavgolOptions o_;
};

// seed 001 section 4.3: "The velocity was estimated by time differences between two
// consecutive time instants" -- here numpy.gradient over the time axis in
// seconds (signal/derivative.h), so an irregular rate does not bias it.
class DerivativeStep : public FilterStep {
 public:
  DerivativeStep(Location origin, std::optional<std::vector<std::string>> patterns, int order,
                 bool append)
      : FilterStep(std::move(origin), std::move(patterns)), order_(order), append_(append) {}
  std::string_view name() const override { return order_ == 1 ? "velocity" : "acceleration"; }
  io::Json ToJson() const override {
    io::Json p = {{"append", append_}};
    PatternsToJson(p);
    return {{std::string(name()), std::move(p)}};
  }
  Eigen::Index latency() const override { return order_; }

 protected:
  // As signal::Velocity / Acceleration: a uniform rate gives the spacing
  // 1 / rate, timestamps the unequal-step formula.
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries& series) const override {
    FrameMatrix out;
    if (series.rate_hz()) {
      const double spacing = 1.0 / *series.rate_hz();
      out = signal::Gradient(sub, spacing);
      if (order_ == 2) out = signal::Gradient(out, spacing);
    } else {
      out = signal::Gradient(sub, series.timestamps());
      if (order_ == 2) out = signal::Gradient(out, series.timestamps());
    }
    return out;
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k,
                                          std::optional<double> rate_hz) const override {
    return std::make_unique<DerivativeFilter>(
        signal::StreamingDerivative(k, {.order = order_, .rate_hz = rate_hz}));
  }
  Channel Rename(const Channel& c) const override {
    Channel out = c;
    out.name += order_ == 1 ? "_velocity" : "_acceleration";
    if (!out.unit.empty()) out.unit += order_ == 1 ? "/s" : "/s^2";
    return out;
  }
  bool appends() const override { return append_; }

 private:
  int order_;
  bool append_;
};

// ---------------------------------------------------------------------------
// Frame-wise steps (no latency): one function maps an input frame to an output
// frame, used by the batch and the streaming form alike, so both agree
// exactly.

class MapStep;

class MapStream : public StepStream {
 public:
  explicit MapStream(const MapStep& step) : step_(step) {}
  void Push(double time, std::span<const double> frame, FrameBuffer& out) override;
  void Flush(FrameBuffer&) override {}
  void Reset() override {}

 private:
  const MapStep& step_;  // The pipeline owns the step and outlives its streams.
};

class MapStep : public Step {
 public:
  using Step::Step;

  /// Writes output_channels().size() values of the frame `in` to `out`.
  virtual void Map(const double* in, double* out) const = 0;

  TimeSeries Apply(const TimeSeries& series) const override {
    APPRENTICE_DEMAND(bound() && fitted() && series.channels() == input_channels());
    FrameMatrix out(series.num_frames(), static_cast<Eigen::Index>(output_channels().size()));
    for (Eigen::Index t = 0; t < out.rows(); ++t)
      Map(series.frames().row(t).data(), out.row(t).data());
    return WithFrames(series, std::move(out), output_channels());
  }
  std::unique_ptr<StepStream> Stream(std::optional<double>) const override {
    APPRENTICE_DEMAND(bound() && fitted());
    return std::make_unique<MapStream>(*this);
  }
};

void MapStream::Push(double time, std::span<const double> frame, FrameBuffer& out) {
  step_.Map(frame.data(), out.AppendUninitialised(time));
}

// seed 001 section 4.3: "every dimension was linearly scaled ... the average of the
// minima and maxima" (signal/scaling.h), or z-scores.
class ScaleStep : public MapStep {
 public:
  ScaleStep(Location origin, std::optional<std::vector<std::string>> patterns,
            signal::ScalingType type)
      : MapStep(std::move(origin), std::move(patterns)), type_(type) {}
  std::string_view name() const override { return "scale"; }
  io::Json ToJson() const override {
    io::Json p = {{"type", type_ == signal::ScalingType::kMinMax ? "min-max" : "z-score"}};
    PatternsToJson(p);
    if (scaling_) p["fitted"] = io::ScalingToJson(*scaling_);
    return {{"scale", std::move(p)}};
  }
  bool learns() const override { return true; }
  bool fitted() const override { return scaling_.has_value(); }
  void Fit(size_t count, const SequenceSource& sequence, Communicator& communicator) override {
    APPRENTICE_DEMAND(bound());
    const signal::ScalingFitter fitter =
        FitByChunks(signal::ScalingFitter(type_, static_cast<Eigen::Index>(selected().size())),
                    count, communicator, [&](signal::ScalingFitter& f, size_t i) {
                      const TimeSeries x = sequence(i);
                      f.Add(x.frames()(Eigen::all, selected()));
                    });
    try {
      scaling_ = fitter.Finish();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("scale: {}", e.what()));
    }
  }
  void LoadFitted(const io::JsonValue& step_json) override {
    const io::JsonValue p = step_json.At("scale");
    const auto v = p.Find("fitted");
    if (!v) p.Fail("missing member \"fitted\" (the step has not been fitted)");
    signal::Scaling s = io::ScalingFromJson(*v);
    const io::JsonValue where = *v;
    if (s.type != type_) {
      where.At("type").Fail(fmt::format("expected {}, the step's scaling type, found {}",
                                        QuoteFound(signal::ToString(type_)),
                                        QuoteFound(signal::ToString(s.type))));
    }
    if (s.num_channels() != static_cast<Eigen::Index>(selected().size())) {
      where.Fail(fmt::format("expected {} fitted channels (the selected channels), found {}",
                             selected().size(), s.num_channels()));
    }
    scaling_ = std::move(s);
  }
  void Map(const double* in, double* out) const override {
    const auto d = static_cast<Eigen::Index>(input_channels().size());
    if (out != in) std::copy(in, in + d, out);
    const auto& sel = selected();
    for (size_t k = 0; k < sel.size(); ++k) {
      const auto i = static_cast<Eigen::Index>(k);
      out[sel[k]] = (in[sel[k]] - scaling_->offset[i]) / scaling_->scale[i];
    }
  }

 protected:
  std::vector<Channel> OutputChannels() const override { return input_channels(); }
  void Unfit() override { scaling_.reset(); }

 private:
  signal::ScalingType type_;
  std::optional<signal::Scaling> scaling_;
};

// Keeps, drops or reorders channels.
class SelectStep : public MapStep {
 public:
  SelectStep(Location origin, std::vector<std::string> keep, std::vector<std::string> drop)
      : MapStep(std::move(origin), std::nullopt), keep_(std::move(keep)), drop_(std::move(drop)) {}
  std::string_view name() const override { return "select"; }
  io::Json ToJson() const override {
    io::Json p = io::Json::object();
    if (!keep_.empty()) p["keep"] = keep_;
    if (!drop_.empty()) p["drop"] = drop_;
    return {{"select", std::move(p)}};
  }
  void Map(const double* in, double* out) const override {
    const auto& sel = selected();
    for (size_t k = 0; k < sel.size(); ++k) out[k] = in[sel[k]];
  }

 protected:
  // keep: the channels in pattern order (which reorders); drop: the others in input order.
  std::vector<Eigen::Index> Select(const std::vector<Channel>& input) const override {
    std::vector<Eigen::Index> out;
    if (!keep_.empty()) {
      out = SelectChannels(input, keep_, false);
    } else {
      for (size_t c = 0; c < input.size(); ++c) out.push_back(static_cast<Eigen::Index>(c));
    }
    if (!drop_.empty()) {
      const std::vector<Eigen::Index> dropped = SelectChannels(input, drop_, true);
      std::erase_if(out, [&](Eigen::Index c) {
        return std::binary_search(dropped.begin(), dropped.end(), c);
      });
    }
    if (out.empty())
      throw InvalidArgument("select: expected at least one channel left, found none");
    return out;
  }
  std::vector<Channel> OutputChannels() const override {
    std::vector<Channel> out;
    for (Eigen::Index c : selected()) out.push_back(input_channels()[static_cast<size_t>(c)]);
    return out;
  }

 private:
  std::vector<std::string> keep_, drop_;
};

// ---------------------------------------------------------------------------
// Unit conversions (issue 21): seed 003 Table 1's thresholds are in newtons and
// degrees, and a glove may give raw counts that fall under load (about 999
// unloaded). Each selected channel is mapped on its own, frame by frame; a
// missing value (NaN) stays missing.

class ConvertStep : public MapStep {
 public:
  ConvertStep(Location origin, std::optional<std::vector<std::string>> patterns,
              std::optional<std::string> unit)
      : MapStep(std::move(origin), std::move(patterns)), unit_(std::move(unit)) {}

  void Map(const double* in, double* out) const override {
    const auto d = static_cast<Eigen::Index>(input_channels().size());
    if (out != in) std::copy(in, in + d, out);
    for (Eigen::Index c : selected()) {
      const double x = in[c];
      out[c] = std::isnan(x) ? x : Convert(x);
    }
  }

 protected:
  virtual double Convert(double x) const = 0;
  // "channels" and "unit" as given.
  void CommonToJson(io::Json& parameters) const {
    PatternsToJson(parameters);
    if (unit_) parameters["unit"] = *unit_;
  }
  // A conversion changes the unit of what it converts ("unit"), nothing else.
  std::vector<Channel> OutputChannels() const override {
    std::vector<Channel> out = input_channels();
    if (unit_) {
      for (Eigen::Index c : selected()) out[static_cast<size_t>(c)].unit = *unit_;
    }
    return out;
  }

 private:
  std::optional<std::string> unit_;
};

class NegateStep : public ConvertStep {
 public:
  NegateStep(Location origin, std::optional<std::vector<std::string>> patterns)
      : ConvertStep(std::move(origin), std::move(patterns), std::nullopt) {}
  std::string_view name() const override { return "negate"; }
  io::Json ToJson() const override {
    io::Json p = io::Json::object();
    CommonToJson(p);
    return {{"negate", std::move(p)}};
  }

 protected:
  double Convert(double x) const override { return -x; }
};

class AffineStep : public ConvertStep {
 public:
  AffineStep(Location origin, std::optional<std::vector<std::string>> patterns,
             std::optional<std::string> unit, double scale, double offset)
      : ConvertStep(std::move(origin), std::move(patterns), std::move(unit)),
        scale_(scale),
        offset_(offset) {}
  std::string_view name() const override { return "affine"; }
  io::Json ToJson() const override {
    io::Json p = io::Json::object();
    p["scale"] = scale_;
    p["offset"] = offset_;
    CommonToJson(p);
    return {{"affine", std::move(p)}};
  }

 protected:
  double Convert(double x) const override { return scale_ * x + offset_; }

 private:
  double scale_, offset_;
};

// Piecewise-linear through the table's points, clamped to the end values
// outside them (docs/algorithms.md: a calibration holds over the range it was
// measured on; extrapolation is one more point away, clamping cannot be had
// from an extrapolating curve).
class CurveStep : public ConvertStep {
 public:
  CurveStep(Location origin, std::optional<std::vector<std::string>> patterns,
            std::optional<std::string> unit, std::vector<double> xs, std::vector<double> ys)
      : ConvertStep(std::move(origin), std::move(patterns), std::move(unit)),
        xs_(std::move(xs)),
        ys_(std::move(ys)) {}
  std::string_view name() const override { return "curve"; }
  io::Json ToJson() const override {
    io::Json table = io::Json::array();
    for (size_t i = 0; i < xs_.size(); ++i) table.push_back({xs_[i], ys_[i]});
    io::Json p = {{"table", std::move(table)}};
    CommonToJson(p);
    return {{"curve", std::move(p)}};
  }

 protected:
  double Convert(double x) const override {
    const auto it = std::upper_bound(xs_.begin(), xs_.end(), x);
    if (it == xs_.begin()) return ys_.front();
    if (it == xs_.end()) return ys_.back();
    const auto k = static_cast<size_t>(it - xs_.begin());
    // x0 <= x < x1 and x1 - x0 is finite (checked when parsed), so w is in
    // [0, 1) and the convex combination cannot overflow.
    const double w = (x - xs_[k - 1]) / (xs_[k] - xs_[k - 1]);
    return ys_[k - 1] * (1 - w) + ys_[k] * w;
  }

 private:
  std::vector<double> xs_, ys_;
};

// ---------------------------------------------------------------------------
// Quaternion channels (signal/rotation.h): normalisation and sign continuity.

class QuaternionFilter : public FrameFilter {
 public:
  QuaternionFilter(Eigen::Index channels, bool normalize, bool continuous)
      : frame_(1, channels), normalize_(normalize) {
    if (continuous) {
      for (Eigen::Index g = 0; g < channels / 4; ++g) continuity_.emplace_back(channels, 4 * g);
    }
  }
  ConstFramesView Push(double /*time*/, std::span<const double> frame) override {
    std::copy(frame.begin(), frame.end(), frame_.data());
    Process(frame_, normalize_);
    for (auto& c : continuity_) {
      const ConstFramesView out = c.Push({frame_.data(), static_cast<size_t>(frame_.cols())});
      std::copy(out.data(), out.data() + frame_.cols(), frame_.data());
    }
    return {frame_.data(), 1, frame_.cols()};
  }
  ConstFramesView Flush() override {
    Reset();
    return {frame_.data(), 0, frame_.cols()};
  }
  void Reset() override {
    for (auto& c : continuity_) c.Reset();
  }
  // Normalises every group of four columns of `frames` in place.
  static void Process(FrameMatrix& frames, bool normalize) {
    if (!normalize) return;
    for (Eigen::Index g = 0; g < frames.cols() / 4; ++g)
      signal::NormalizeQuaternions(frames, 4 * g);
  }

 private:
  FrameMatrix frame_;
  bool normalize_;
  std::vector<signal::StreamingQuaternionContinuity> continuity_;
};

// Tracker quaternions need a unit norm and a consistent sign before they are
// smoothed or modelled (seed 000 section 6, Table 2 orientations; rotation.h).
class QuaternionStep : public FilterStep {
 public:
  QuaternionStep(Location origin, std::optional<std::vector<std::string>> patterns, bool normalize,
                 bool continuous)
      : FilterStep(std::move(origin), std::move(patterns)),
        normalize_(normalize),
        continuous_(continuous) {}
  std::string_view name() const override { return "quaternion"; }
  io::Json ToJson() const override {
    io::Json p = {{"normalize", normalize_}, {"continuous", continuous_}};
    PatternsToJson(p);
    return {{"quaternion", std::move(p)}};
  }

 protected:
  // Pattern order: each group of four selected channels is (w, x, y, z).
  std::vector<Eigen::Index> Select(const std::vector<Channel>& input) const override {
    std::vector<Eigen::Index> out = SelectChannels(input, *patterns(), false);
    if (out.size() % 4 != 0) {
      throw InvalidArgument(fmt::format(
          "quaternion: expected channels in groups of four (w, x, y, z), found {} channels",
          out.size()));
    }
    return out;
  }
  FrameMatrix Filter(const FrameMatrix& sub, const TimeSeries&) const override {
    FrameMatrix out = sub;
    QuaternionFilter::Process(out, normalize_);
    if (continuous_) {
      for (Eigen::Index g = 0; g < out.cols() / 4; ++g)
        signal::MakeQuaternionsContinuous(out, 4 * g);
    }
    return out;
  }
  std::unique_ptr<FrameFilter> MakeFilter(Eigen::Index k, std::optional<double>) const override {
    return std::make_unique<QuaternionFilter>(k, normalize_, continuous_);
  }

 private:
  bool normalize_, continuous_;
};

// ---------------------------------------------------------------------------
// PCA (seed 002 section 3.1): the selected channels are replaced by their principal
// component scores, inserted where the first selected channel was; fitted per
// modality by selecting that modality's channels.

class PcaStep;

class PcaStream : public StepStream {
 public:
  explicit PcaStream(const PcaStep& step);
  void Push(double time, std::span<const double> frame, FrameBuffer& out) override;
  void Flush(FrameBuffer&) override {}
  void Reset() override {}

 private:
  const PcaStep& step_;
  std::vector<double> gathered_, scores_;
};

class PcaStep : public Step {
 public:
  PcaStep(Location origin, std::optional<std::vector<std::string>> patterns,
          signal::PcaOptions options, std::string prefix)
      : Step(std::move(origin), std::move(patterns)), o_(options), prefix_(std::move(prefix)) {}
  std::string_view name() const override { return "pca"; }
  io::Json ToJson() const override {
    io::Json p = io::Json::object();
    if (o_.components > 0) {
      p["components"] = o_.components;
    } else {
      p["variance_fraction"] = o_.variance_fraction;
    }
    p["whiten"] = o_.whiten;
    p["prefix"] = prefix_;
    PatternsToJson(p);
    if (pca_) p["fitted"] = io::PcaToJson(*pca_);
    return {{"pca", std::move(p)}};
  }
  bool learns() const override { return true; }
  bool fitted() const override { return pca_.has_value(); }
  void Fit(size_t count, const SequenceSource& sequence, Communicator& communicator) override {
    APPRENTICE_DEMAND(bound());
    const signal::PcaFitter fitter =
        FitByChunks(signal::PcaFitter(static_cast<Eigen::Index>(selected().size())), count,
                    communicator, [&](signal::PcaFitter& f, size_t i) {
                      const TimeSeries x = sequence(i);
                      f.Add(x.frames()(Eigen::all, selected()), fmt::format("sequence {}", i));
                    });
    try {
      pca_ = fitter.Finish(o_);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("pca: {}", e.what()));
    }
    Rebind();
  }
  void LoadFitted(const io::JsonValue& step_json) override {
    const io::JsonValue p = step_json.At("pca");
    const auto v = p.Find("fitted");
    if (!v) p.Fail("missing member \"fitted\" (the step has not been fitted)");
    signal::Pca pca = io::PcaFromJson(*v);
    if (pca.num_channels() != static_cast<Eigen::Index>(selected().size())) {
      v->At("mean").Fail(fmt::format("expected {} channels (the selected channels), found {}",
                                     selected().size(), pca.num_channels()));
    }
    if (pca.whiten != o_.whiten) v->At("whiten").Fail("expected the step's \"whiten\"");
    pca_ = std::move(pca);
    Rebind();
  }
  std::vector<Channel> OutputChannels() const override {
    std::vector<Channel> out;
    const auto& in = input_channels();
    const auto& sel = selected();
    const Eigen::Index first = *std::min_element(sel.begin(), sel.end());
    for (size_t c = 0; c < in.size(); ++c) {
      const auto ci = static_cast<Eigen::Index>(c);
      if (ci == first) {
        for (Eigen::Index k = 0; k < num_scores(); ++k)
          out.push_back({prefix_ + std::to_string(k), ""});
      }
      if (std::find(sel.begin(), sel.end(), ci) == sel.end()) out.push_back(in[c]);
    }
    return out;
  }
  TimeSeries Apply(const TimeSeries& series) const override {
    APPRENTICE_DEMAND(bound() && fitted() && series.channels() == input_channels());
    FrameMatrix out(series.num_frames(), static_cast<Eigen::Index>(output_channels().size()));
    std::vector<double> gathered(selected().size()), scores(static_cast<size_t>(num_scores()));
    for (Eigen::Index t = 0; t < out.rows(); ++t) {
      Map(series.frames().row(t).data(), gathered, scores, out.row(t).data());
    }
    return WithFrames(series, std::move(out), output_channels());
  }
  std::unique_ptr<StepStream> Stream(std::optional<double>) const override {
    APPRENTICE_DEMAND(bound() && fitted());
    return std::make_unique<PcaStream>(*this);
  }

  // One frame: scores into the slot of the first selected channel, the other
  // channels in order. The same code serves the batch and the stream.
  void Map(const double* in, std::vector<double>& gathered, std::vector<double>& scores,
           double* out) const {
    const auto& sel = selected();
    for (size_t k = 0; k < sel.size(); ++k) gathered[k] = in[sel[k]];
    signal::Project(*pca_, gathered, scores);
    const Eigen::Index first = *std::min_element(sel.begin(), sel.end());
    const auto d = static_cast<Eigen::Index>(input_channels().size());
    size_t j = 0;
    for (Eigen::Index c = 0; c < d; ++c) {
      if (c == first) {
        for (double s : scores) out[j++] = s;
      }
      if (!is_selected_[static_cast<size_t>(c)]) out[j++] = in[c];
    }
  }
  Eigen::Index num_scores() const { return pca_ ? pca_->num_components() : 0; }

 protected:
  void Unfit() override { pca_.reset(); }

 private:
  // The output channels depend on the number of components, known after the
  // fit; bind again (same input, so the fit is kept) to update them.
  void Rebind() {
    is_selected_.assign(input_channels().size(), false);
    for (Eigen::Index c : selected()) is_selected_[static_cast<size_t>(c)] = true;
    const std::vector<Channel> in = input_channels();
    Bind(in);
  }

  signal::PcaOptions o_;
  std::string prefix_;
  std::optional<signal::Pca> pca_;
  std::vector<bool> is_selected_;
};

PcaStream::PcaStream(const PcaStep& step)
    : step_(step),
      gathered_(step.selected().size()),
      scores_(static_cast<size_t>(step.num_scores())) {}

void PcaStream::Push(double time, std::span<const double> frame, FrameBuffer& out) {
  step_.Map(frame.data(), gathered_, scores_, out.AppendUninitialised(time));
}

// ---------------------------------------------------------------------------
// Steps that change the time axis (signal/resample.h); they act on every
// channel.

// Streams a signal::StreamingResampler or StreamingDownsampler, whose output
// frames carry their own times.
template <class S>
class RetimeStream : public StepStream {
 public:
  explicit RetimeStream(S s) : s_(std::move(s)) {}
  void Push(double time, std::span<const double> frame, FrameBuffer& out) override {
    Append(s_.Push(time, frame), out);
  }
  void Flush(FrameBuffer& out) override { Append(s_.Finish(), out); }
  void Reset() override { s_.Reset(); }

 private:
  void Append(const ConstFramesView& frames, FrameBuffer& out) {
    const std::span<const double> times = s_.times();
    APPRENTICE_DEMAND(static_cast<Eigen::Index>(times.size()) == frames.rows());
    for (Eigen::Index r = 0; r < frames.rows(); ++r) {
      out.Append(times[static_cast<size_t>(r)],
                 {frames.row(r).data(), static_cast<size_t>(frames.cols())});
    }
  }
  S s_;
};

// The frames of a grid at `rate_hz` over `duration_s` seconds, one over at
// most (signal::ResampleToRate corrects the rounding), saturated past 2^62.
Eigen::Index GridFrames(double duration_s, double rate_hz) {
  const double frames = std::floor(duration_s * rate_hz) + 2;
  return frames < 0x1p62 ? static_cast<Eigen::Index>(frames) : Eigen::Index{1} << 62;
}

class RetimeStep : public Step {
 public:
  explicit RetimeStep(Location origin) : Step(std::move(origin), std::nullopt) {}
  bool keeps_time_axis() const override { return false; }

 protected:
  std::vector<Channel> OutputChannels() const override { return input_channels(); }
};

class ResampleStep : public RetimeStep {
 public:
  ResampleStep(Location origin, signal::ResampleOptions o) : RetimeStep(std::move(origin)), o_(o) {}
  std::string_view name() const override { return "resample"; }
  io::Json ToJson() const override {
    return {{"resample", {{"rate_hz", o_.rate_hz}, {"method", signal::ToString(o_.method)}}}};
  }
  TimeSeries Apply(const TimeSeries& series) const override {
    return signal::ResampleToRate(series, o_);
  }
  Eigen::Index latency() const override { return signal::StreamingResampler::latency(); }
  // "cubic" needs the whole series (signal::StreamingResampler refuses it).
  bool streamable() const override { return o_.method != signal::Interpolation::kCubic; }
  std::optional<double> OutputRate(std::optional<double>) const override { return o_.rate_hz; }
  std::string_view extent_parameter() const override { return "rate_hz"; }
  SeriesLength OutputLength(SeriesLength in) const override {
    return {GridFrames(in.duration_s, o_.rate_hz), in.duration_s};
  }
  std::unique_ptr<StepStream> Stream(std::optional<double>) const override {
    return std::make_unique<RetimeStream<signal::StreamingResampler>>(
        signal::StreamingResampler(o_, static_cast<Eigen::Index>(input_channels().size())));
  }

 private:
  signal::ResampleOptions o_;
};

class DownsampleStep : public RetimeStep {
 public:
  DownsampleStep(Location origin, signal::DownsampleOptions o)
      : RetimeStep(std::move(origin)), o_(o) {}
  std::string_view name() const override { return "downsample"; }
  io::Json ToJson() const override {
    io::Json p = io::Json::object();
    if (o_.factor > 0) {
      p["factor"] = o_.factor;
    } else {
      p["rate_hz"] = o_.rate_hz;
    }
    p["method"] = signal::ToString(o_.method);
    return {{"downsample", std::move(p)}};
  }
  TimeSeries Apply(const TimeSeries& series) const override {
    return signal::Downsample(series, o_);
  }
  // kMean by factor waits for the block's last frame; by rate for the frame
  // after the block (an unknown count for irregular times: one block's worth
  // at the input rate is not a bound, so it is not claimed).
  Eigen::Index latency() const override {
    if (o_.method == signal::DownsampleMethod::kPick) return 0;
    return o_.factor > 0 ? o_.factor - 1 : 0;
  }
  std::string_view extent_parameter() const override {
    return o_.factor > 0 ? "factor" : "rate_hz";
  }
  SeriesLength OutputLength(SeriesLength in) const override {
    if (o_.factor == 0) return {GridFrames(in.duration_s, o_.rate_hz), in.duration_s};
    return {(in.frames + o_.factor - 1) / o_.factor, in.duration_s};
  }
  std::optional<double> OutputRate(std::optional<double> input_rate_hz) const override {
    if (o_.factor == 0) return o_.rate_hz;
    if (!input_rate_hz) return std::nullopt;
    return *input_rate_hz / o_.factor;
  }
  std::unique_ptr<StepStream> Stream(std::optional<double>) const override {
    return std::make_unique<RetimeStream<signal::StreamingDownsampler>>(
        signal::StreamingDownsampler(o_, static_cast<Eigen::Index>(input_channels().size())));
  }

 private:
  signal::DownsampleOptions o_;
};

// seed 002 section 3: "normalization in time (same number of data for each time
// series)". The output positions depend on the sequence length, so there is
// no streaming form.
class NormalizeLengthStep : public RetimeStep {
 public:
  NormalizeLengthStep(Location origin, Eigen::Index frames, signal::Interpolation method)
      : RetimeStep(std::move(origin)), frames_(frames), method_(method) {}
  std::string_view name() const override { return "normalize_length"; }
  // The default method is not written, so pipelines from before "method" read back the same.
  io::Json ToJson() const override {
    io::Json p = {{"frames", frames_}};
    if (method_ != signal::Interpolation::kLinear) p["method"] = signal::ToString(method_);
    return {{"normalize_length", std::move(p)}};
  }
  TimeSeries Apply(const TimeSeries& series) const override {
    return signal::NormalizeLength(series, frames_, method_);
  }
  bool streamable() const override { return false; }
  std::optional<double> OutputRate(std::optional<double>) const override { return std::nullopt; }
  std::string_view extent_parameter() const override { return "frames"; }
  SeriesLength OutputLength(SeriesLength in) const override { return {frames_, in.duration_s}; }
  std::unique_ptr<StepStream> Stream(std::optional<double>) const override {
    APPRENTICE_DEMAND(false);
    return nullptr;
  }

 private:
  Eigen::Index frames_;
  signal::Interpolation method_;
};

// ---------------------------------------------------------------------------
// Parsing.

constexpr std::array<std::string_view, 7> kNames = {
    "median", "gaussian", "moving_average", "savgol", "velocity", "acceleration", "scale"};
constexpr std::array<std::string_view, 9> kMoreNames = {
    "select",           "pca",    "quaternion", "resample", "downsample",
    "normalize_length", "negate", "affine",     "curve"};

std::vector<std::string_view> AllNames() {
  std::vector<std::string_view> out(kNames.begin(), kNames.end());
  out.insert(out.end(), kMoreNames.begin(), kMoreNames.end());
  return out;
}

template <class O>
O Validated(const io::JsonValue& p, O o) {
  AtPointer(p, [&] {
    signal::Validate(o);
    return 0;
  });
  return o;
}

std::unique_ptr<Step> ParseMedian(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"window", "repeat", "mode", "cval", "nan", "channels"});
  signal::MedianOptions o{.window = RequiredInt(p, "window", 1),
                          .repeat = IntParam(p, "repeat", 1, 1, kMaxRepeat),
                          .mode = ModeParam(p, signal::EdgeMode::kReflect),
                          .cval = NumberParam(p, "cval", 0.0),
                          .nan = NanParam(p)};
  if (o.window % 2 == 0)
    p.At("window").Fail(fmt::format("expected an odd window, found {}", o.window));
  return std::make_unique<MedianStep>(std::move(origin), ParsePatterns(p), Validated(p, o));
}

std::unique_ptr<Step> ParseGaussian(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"sigma", "truncate", "radius", "mode", "cval", "nan", "channels"});
  signal::GaussianOptions o{.sigma = p.At("sigma").Positive(),
                            .truncate = p.Find("truncate") ? p.At("truncate").Positive() : 4.0,
                            .radius = std::nullopt,
                            .mode = ModeParam(p, signal::EdgeMode::kReflect),
                            .cval = NumberParam(p, "cval", 0.0),
                            .nan = NanParam(p)};
  if (p.Find("radius")) o.radius = RequiredInt(p, "radius", 0);
  return std::make_unique<GaussianStep>(std::move(origin), ParsePatterns(p), Validated(p, o));
}

std::unique_ptr<Step> ParseMovingAverage(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"window", "mode", "cval", "nan", "channels"});
  signal::MovingAverageOptions o{.window = RequiredInt(p, "window", 1),
                                 .mode = ModeParam(p, signal::EdgeMode::kReflect),
                                 .cval = NumberParam(p, "cval", 0.0),
                                 .nan = NanParam(p)};
  if (o.window % 2 == 0)
    p.At("window").Fail(fmt::format("expected an odd window, found {}", o.window));
  return std::make_unique<MovingAverageStep>(std::move(origin), ParsePatterns(p), Validated(p, o));
}

std::unique_ptr<Step> ParseSavgol(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"window", "polyorder", "deriv", "delta", "mode", "cval", "channels"});
  signal::SavgolOptions o{.window = RequiredInt(p, "window", 1),
                          .polyorder = RequiredInt(p, "polyorder", 0),
                          .deriv = IntParam(p, "deriv", 0, 0),
                          .delta = p.Find("delta") ? p.At("delta").Positive() : 1.0,
                          .mode = ModeParam(p, signal::EdgeMode::kInterp),
                          .cval = NumberParam(p, "cval", 0.0)};
  if (o.window % 2 == 0)
    p.At("window").Fail(fmt::format("expected an odd window, found {}", o.window));
  return std::make_unique<SavgolStep>(std::move(origin), ParsePatterns(p), Validated(p, o));
}

std::unique_ptr<Step> ParseDerivative(const io::JsonValue& p, Location origin, int order) {
  p.CheckKeys({"append", "channels"});
  return std::make_unique<DerivativeStep>(std::move(origin), ParsePatterns(p), order,
                                          BoolParam(p, "append", false));
}

std::unique_ptr<Step> ParseScale(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"type", "channels", "fitted"});
  signal::ScalingType type = signal::ScalingType::kMinMax;
  if (auto t = p.Find("type")) {
    const std::string s = t->String();
    if (s == "min-max" || s == "min_max") {
      type = signal::ScalingType::kMinMax;
    } else if (s == "z-score" || s == "z_score") {
      type = signal::ScalingType::kZScore;
    } else {
      t->Fail(fmt::format("expected \"min-max\" or \"z-score\", found {}", QuoteFound(s)));
    }
  }
  return std::make_unique<ScaleStep>(std::move(origin), ParsePatterns(p), type);
}

std::unique_ptr<Step> ParseSelect(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"keep", "drop"});
  auto list = [&](std::string_view key) {
    auto v = p.Find(key);
    if (!v) return std::vector<std::string>{};
    std::vector<std::string> out =
        v->is_string() ? std::vector<std::string>{v->Name()} : v->Strings();
    if (out.empty()) v->Fail("expected a non-empty list of channel names or patterns, found []");
    return out;
  };
  std::vector<std::string> keep = list("keep"), drop = list("drop");
  if (keep.empty() && drop.empty()) p.Fail("expected a member \"keep\" or \"drop\", found neither");
  return std::make_unique<SelectStep>(std::move(origin), std::move(keep), std::move(drop));
}

std::unique_ptr<Step> ParsePca(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"variance_fraction", "components", "whiten", "prefix", "channels", "fitted"});
  signal::PcaOptions o;
  if (p.Find("variance_fraction") && p.Find("components")) {
    p.At("components").Fail("expected either \"components\" or \"variance_fraction\", found both");
  }
  if (auto v = p.Find("variance_fraction")) o.variance_fraction = v->Positive();
  if (auto v = p.Find("components")) o.components = v->Int(1, INT32_MAX);
  o.whiten = BoolParam(p, "whiten", false);
  std::string prefix = p.Find("prefix") ? p.At("prefix").Name() : "pc";
  AtPointer(p.Find("variance_fraction") ? *p.Find("variance_fraction") : p, [&] {
    signal::Validate(o);
    return 0;
  });
  return std::make_unique<PcaStep>(std::move(origin), ParsePatterns(p), o, std::move(prefix));
}

std::unique_ptr<Step> ParseQuaternion(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"channels", "normalize", "continuous"});
  auto patterns = ParsePatterns(p);
  if (!patterns) p.Fail("missing member \"channels\" (the quaternion channels w, x, y, z)");
  return std::make_unique<QuaternionStep>(std::move(origin), std::move(patterns),
                                          BoolParam(p, "normalize", true),
                                          BoolParam(p, "continuous", true));
}

std::unique_ptr<Step> ParseResample(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"rate_hz", "method"});
  signal::ResampleOptions o{.rate_hz = p.At("rate_hz").Positive()};
  if (auto m = p.Find("method")) {
    o.method = AtPointer(*m, [&] { return signal::ParseInterpolation(m->String()); });
  }
  return std::make_unique<ResampleStep>(std::move(origin), Validated(p, o));
}

std::unique_ptr<Step> ParseDownsample(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"factor", "rate_hz", "method"});
  signal::DownsampleOptions o;
  if (auto f = p.Find("factor")) o.factor = static_cast<int>(f->Int(1, INT32_MAX));
  if (auto r = p.Find("rate_hz")) o.rate_hz = r->Positive();
  if ((o.factor > 0) == (o.rate_hz > 0)) {
    p.Fail("expected exactly one of \"factor\" and \"rate_hz\"");
  }
  if (auto m = p.Find("method")) {
    o.method = AtPointer(*m, [&] { return signal::ParseDownsampleMethod(m->String()); });
  }
  return std::make_unique<DownsampleStep>(std::move(origin), Validated(p, o));
}

std::optional<std::string> UnitParam(const io::JsonValue& p) {
  auto v = p.Find("unit");
  return v ? std::optional<std::string>(v->String()) : std::nullopt;
}

std::unique_ptr<Step> ParseNegate(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"channels"});
  return std::make_unique<NegateStep>(std::move(origin), ParsePatterns(p));
}

std::unique_ptr<Step> ParseAffine(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"scale", "offset", "channels", "unit"});
  const double scale = NumberParam(p, "scale", 1.0);
  // A scale of 0 makes every selected channel the constant offset: no
  // conversion of units, and a constant channel breaks the models fitted on it.
  if (scale == 0) {
    p.At("scale").Fail(
        "expected a non-zero number (0 would make the channels the constant offset), found 0");
  }
  return std::make_unique<AffineStep>(std::move(origin), ParsePatterns(p), UnitParam(p), scale,
                                      NumberParam(p, "offset", 0.0));
}

std::unique_ptr<Step> ParseCurve(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"table", "channels", "unit"});
  const io::JsonValue table = p.At("table");
  const size_t n = table.ArraySize();
  if (n < 2) table.Fail(fmt::format("expected at least 2 points [x, y], found {}", n));
  std::vector<double> xs, ys;
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue point = table.At(i);
    point.ArraySize(2);
    const double x = point.At(0).Number();
    if (i > 0 && !(x > xs.back())) {
      point.At(0).Fail(
          fmt::format("expected an x above the previous point's {} (x strictly "
                      "increasing), found {}",
                      xs.back(), x));
    }
    // Keeps the interpolation weight finite (CurveStep::Convert).
    if (i > 0 && !std::isfinite(x - xs.back())) {
      point.At(0).Fail(
          fmt::format("expected an x within the range of a double of the previous "
                      "point's {}, found {} (the gap overflows)",
                      xs.back(), x));
    }
    xs.push_back(x);
    ys.push_back(point.At(1).Number());
  }
  return std::make_unique<CurveStep>(std::move(origin), ParsePatterns(p), UnitParam(p),
                                     std::move(xs), std::move(ys));
}

std::unique_ptr<Step> ParseNormalizeLength(const io::JsonValue& p, Location origin) {
  p.CheckKeys({"frames", "method"});
  signal::Interpolation method = signal::Interpolation::kLinear;
  if (auto m = p.Find("method")) {
    method = AtPointer(*m, [&] {
      const std::string name = m->String();
      if (name != "linear" && name != "cubic") {
        m->Fail(fmt::format("expected \"linear\" or \"cubic\", found \"{}\"", name));
      }
      return signal::ParseInterpolation(name);
    });
  }
  return std::make_unique<NormalizeLengthStep>(std::move(origin), p.At("frames").Int(2, INT32_MAX),
                                               method);
}

}  // namespace

std::span<const std::string_view> StepNames() {
  static const std::vector<std::string_view> names = AllNames();
  return names;
}

std::unique_ptr<Step> ParseStep(const io::JsonValue& json) {
  std::string name;
  std::optional<io::JsonValue> params;
  if (json.is_string()) {
    name = json.String();
  } else if (json.is_object() && json.raw().size() == 1) {
    name = json.Keys().front();
    params = json.At(name);
  } else {
    json.Fail(
        fmt::format("expected a step: an object with one member named after the step, "
                    "found {}",
                    json.is_object() ? fmt::format("an object with {} members", json.raw().size())
                                     : std::string(json.raw().type_name())));
  }
  const auto names = StepNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (auto n : names) list += fmt::format("{}{}", list.empty() ? "" : ", ", n);
    (params ? *params : json)
        .Fail(fmt::format("unknown step {}, expected one of: {}", QuoteFound(name), list));
  }
  // A bare name, or null / {} as parameters: every parameter at its default.
  static const io::Json kEmpty = io::Json::object();
  const io::JsonValue p =
      params && !params->is_null()
          ? *params
          : io::JsonValue(&kEmpty, std::make_shared<const std::string>(json.file()),
                          params ? params->pointer() : json.pointer());
  if (!p.is_object()) p.Fail(fmt::format("expected an object of parameters of step {}", name));
  Location origin{.file = json.file(),
                  .json_pointer = json.pointer().empty() ? "/" : json.pointer()};
  if (name == "median") return ParseMedian(p, std::move(origin));
  if (name == "gaussian") return ParseGaussian(p, std::move(origin));
  if (name == "moving_average") return ParseMovingAverage(p, std::move(origin));
  if (name == "savgol") return ParseSavgol(p, std::move(origin));
  if (name == "velocity") return ParseDerivative(p, std::move(origin), 1);
  if (name == "acceleration") return ParseDerivative(p, std::move(origin), 2);
  if (name == "scale") return ParseScale(p, std::move(origin));
  if (name == "select") return ParseSelect(p, std::move(origin));
  if (name == "pca") return ParsePca(p, std::move(origin));
  if (name == "quaternion") return ParseQuaternion(p, std::move(origin));
  if (name == "resample") return ParseResample(p, std::move(origin));
  if (name == "downsample") return ParseDownsample(p, std::move(origin));
  if (name == "normalize_length") return ParseNormalizeLength(p, std::move(origin));
  if (name == "negate") return ParseNegate(p, std::move(origin));
  if (name == "affine") return ParseAffine(p, std::move(origin));
  if (name == "curve") return ParseCurve(p, std::move(origin));
  APPRENTICE_DEMAND(false);
  return nullptr;
}

}  // namespace apprentice::features
