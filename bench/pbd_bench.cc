// SPDX-License-Identifier: Apache-2.0
// Seed 003 timings on the built-in demonstrator (bench/pbd.sh prints them and
// docs/benchmarks.md records them):
//   - training + calibration time per object at the seed's sizes (40
//     demonstrations per operation, 40 processes, 4 subjects): Markov models,
//     the settings search, the leave-one-out confusion matrix;
//   - recognition latency of a 60 s demonstration: seed 003 Algorithm 1 + locations +
//     seed 003 Algorithm 2 on its primitive files (target < 5 ms), and single-operation
//     recognition of it;
//   - one live frame: pbd::LiveSegmenter over the 60 s demonstration's raw
//     frames at 30 Hz, mean per frame (target < 50 us).
// One JSON line per measurement; best of `repeats` runs. Timing thresholds
// live here, never in tests.
//   - with --live-agreement instead: live against batch segmentation over
//     280 generated processes for the settings of docs/pbd.md section 5.2
//     (bench/pbd_live.sh).
//   pbd_bench [OBJECT...]   (default: every object of the catalogue)
//   pbd_bench --live-agreement

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/demonstrator/generator.h"
#include "apprentice/pbd/live.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/system.h"
#include "apprentice/primitives/live_streams.h"
#include "apprentice/primitives/streams.h"

namespace {

using namespace apprentice;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

pbd::PrimitiveRecording Primitives(const Demonstration& d) {
  const primitives::Thresholds thresholds;
  const primitives::StreamOptions options;
  return pbd::ToRecording(d.id, d.subject, primitives::ExtractPrimitives(d, thresholds, options),
                          primitives::SampleHand(d, options));
}

// The processes of `recordings` strung together into one demonstration of at
// least `seconds`: every stream shifted in time after the previous one.
Demonstration Concatenate(const std::vector<demonstrator::GeneratedRecording>& recordings,
                          double seconds) {
  Demonstration out;
  out.id = "concatenated";
  out.subject = recordings.front().demonstration.subject;
  const auto& first = recordings.front().demonstration;
  std::vector<std::vector<double>> times(first.streams.size());
  std::vector<std::vector<Eigen::VectorXd>> rows(first.streams.size());
  double offset = 0;
  for (const auto& r : recordings) {
    if (!r.is_process) continue;
    const auto& d = r.demonstration;
    double end = 0;
    for (size_t s = 0; s < d.streams.size(); ++s) {
      const TimeSeries& ts = d.streams[s].second;
      for (int64_t t = 0; t < ts.num_frames(); ++t) {
        times[s].push_back(offset + ts.Time(t) - ts.start_time());
        rows[s].push_back(ts.frames().row(t).transpose());
      }
      end = std::max(end, ts.end_time() - ts.start_time());
    }
    offset += end;
    if (offset >= seconds) break;
  }
  for (size_t s = 0; s < first.streams.size(); ++s) {
    const TimeSeries& ts = first.streams[s].second;
    FrameMatrix m(static_cast<Eigen::Index>(rows[s].size()), ts.num_channels());
    for (size_t t = 0; t < rows[s].size(); ++t) {
      for (Eigen::Index c = 0; c < m.cols(); ++c)
        m(static_cast<Eigen::Index>(t), c) = rows[s][t](c);
    }
    out.streams.emplace_back(first.streams[s].first,
                             TimeSeries::WithTimestamps(std::move(m), ts.channels(), times[s]));
  }
  return out;
}

// The live frames of a glove + tracker demonstration (same timestamps).
std::vector<primitives::RawFrame> RawFrames(const Demonstration& d) {
  const primitives::ChannelMap map;
  const TimeSeries& glove = d.stream("glove");
  const TimeSeries& tracker = d.stream("tracker");
  std::vector<primitives::RawFrame> out;
  for (int64_t t = 0; t < std::min(glove.num_frames(), tracker.num_frames()); ++t) {
    primitives::RawFrame f;
    f.time = glove.Time(t);
    for (size_t i = 0; i < 5; ++i) {
      f.bend[i] = glove.frames()(t, glove.ChannelIndex(map.bend[i]));
      f.pressure[i] = glove.frames()(t, glove.ChannelIndex(map.pressure[i]));
    }
    for (size_t i = 0; i < 3; ++i)
      f.position[i] = tracker.frames()(t, tracker.ChannelIndex(map.position[i]));
    for (size_t i = 0; i < 4; ++i)
      f.quaternion[i] = glove.frames()(t, glove.ChannelIndex(map.quaternion[i]));
    out.push_back(f);
  }
  return out;
}

void Run(const pbd::ObjectSpec& object, const pbd::Catalogue& catalogue) {
  demonstrator::GenerateOptions g;  // the seed's sizes: 4 subjects, 40 + 40
  g.objects = {object.name};
  const auto recordings = demonstrator::Generate(demonstrator::DefaultConfig(), catalogue, g);

  // Recordings as the recogniser sees them (extraction is not timed: the
  // information system stores primitive files).
  std::vector<std::vector<pbd::PrimitiveRecording>> demos(object.operations.size());
  std::vector<pbd::ProcessEntry> entries;
  std::vector<pbd::PrimitiveRecording> process_recordings;
  for (const auto& r : recordings) {
    if (r.is_process) {
      pbd::ProcessEntry e;
      for (const auto& s : r.truth) e.steps.push_back({s.operation, s.location});
      e.recording.subject = r.demonstration.subject;
      entries.push_back(e);
      process_recordings.push_back(Primitives(r.demonstration));
    } else {
      const int32_t op = object.OperationIndex(*r.demonstration.FindMetadata("operation"));
      demos[static_cast<size_t>(op)].push_back(Primitives(r.demonstration));
    }
  }
  std::vector<pbd::LoadedProcess> processes(entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    processes[i].entry = &entries[i];
    processes[i].recording = process_recordings[i];
    processes[i].intended = *recordings.back().demonstration.FindMetadata("process");
  }

  pbd::SystemOptions options;
  const auto t0 = Clock::now();
  const pbd::ObjectSystem trained =
      pbd::TrainObject(object, demos, processes, catalogue.workbench, options);
  const double train_s = Seconds(t0);
  fmt::print(R"({{"task": "pbd_train", "object": "{}", "threads": {}, "demonstrations": {}, )"
             R"("processes": {}, "evaluations": {}, "seconds": {:.3f}}})"
             "\n",
             object.name, omp_get_max_threads(),
             [&] {
               size_t n = 0;
               for (const auto& d : demos) n += d.size();
               return n;
             }(),
             processes.size(), trained.optimisation.trace.size(), train_s);

  // A 60 s demonstration.
  const Demonstration long_demo = Concatenate(recordings, 60.0);
  const pbd::PrimitiveRecording rec = Primitives(long_demo);
  const int repeats = 20;
  double best_segment = 1e9, best_single = 1e9;
  size_t segmented = 0;
  for (int k = 0; k < repeats; ++k) {
    const auto s0 = Clock::now();
    const pbd::Segmentation s =
        pbd::SegmentProcess(trained.model, rec, object, catalogue.workbench, options.segment);
    std::vector<int32_t> ops;
    std::vector<std::string> locs;
    for (const auto& op : s.operations) {
      ops.push_back(op.operation);
      locs.push_back(op.location);
    }
    const pbd::ProcessClassification c =
        pbd::ClassifyProcess(ops, locs, object, trained.confusion.counts, options.classify);
    best_segment = std::min(best_segment, Seconds(s0));
    segmented = s.operations.size() + (c.best >= 0 ? 0 : 0);
    const auto s1 = Clock::now();
    (void)pbd::RecogniseOperation(trained.model, rec);
    best_single = std::min(best_single, Seconds(s1));
  }
  size_t symbols = 0;
  for (const auto& [name, seq] : rec.variables) symbols += seq.size();
  fmt::print(
      R"({{"task": "pbd_recognise_60s", "object": "{}", "duration_s": {:.1f}, "symbols": {}, )"
      R"("segmented_operations": {}, "segment_classify_ms": {:.3f}, "single_operation_ms": {:.3f}, )"
      R"("target_ms": 5}})"
      "\n",
      object.name, rec.end_s - rec.start_s, symbols, segmented, 1e3 * best_segment,
      1e3 * best_single);

  // Live: every frame of the 60 s demonstration.
  const auto frames = RawFrames(long_demo);
  double best_live = 1e9;
  int64_t windows = 0;
  for (int k = 0; k < 3; ++k) {
    pbd::LiveSegmenter live(trained.model, object, catalogue.workbench, primitives::Thresholds{});
    const auto l0 = Clock::now();
    for (const auto& f : frames) (void)live.Push(f);
    (void)live.Finish();
    best_live = std::min(best_live, Seconds(l0));
    windows = live.segmentations();
  }
  fmt::print(R"({{"task": "pbd_live_frame", "object": "{}", "frames": {}, "windows": {}, )"
             R"("mean_us_per_frame": {:.2f}, "target_us": 50}})"
             "\n",
             object.name, frames.size(), windows,
             1e6 * best_live / static_cast<double>(frames.size()));
  std::fflush(stdout);
}

// Live against batch (docs/pbd.md section 5.2, the LiveOptions table): 40
// processes of every object, each object trained on 20 demonstrations per
// operation (equal weights, order 2, default SegmentOptions). Per setting:
// identical = the same operations as SegmentProcess after the commit rule's
// rules 4-5 (LiveSegmenter keeps no others) in the same order, every start
// within lag_s; precision / recall = live / those batch operations matched in
// order to one of the same code within lag_s; perfect = the codes of the
// truth, in order (live, raw batch).
void LiveAgreement(const pbd::Catalogue& catalogue) {
  struct Setting {
    double window_s, lag_s;
    int confirmations;
  };
  const std::vector<Setting> settings = {{6, 2, 3},  {8, 3, 3},  {10, 3, 3},  {12, 2, 3},
                                         {12, 3, 1}, {12, 3, 3}, {12, 3, 10}, {12, 4, 3},
                                         {15, 3, 3}, {20, 3, 3}};
  struct Process {
    const pbd::ObjectSpec* object;
    size_t model;
    std::vector<primitives::RawFrame> frames;
    double end_s;
    std::vector<int32_t> truth;
    std::vector<pbd::SegmentedOperation> batch;
  };
  std::vector<pbd::ObjectModel> models;
  std::vector<Process> processes;
  for (const auto& object : catalogue.objects) {
    demonstrator::GenerateOptions g;
    g.demos_per_operation = 20;
    g.objects = {object.name};
    const auto recordings = demonstrator::Generate(demonstrator::DefaultConfig(), catalogue, g);
    std::vector<std::vector<pbd::PrimitiveRecording>> demos(object.operations.size());
    std::vector<std::string> codes;
    for (const auto& op : object.operations) codes.push_back(op.code);
    for (const auto& r : recordings) {
      if (r.is_process) continue;
      const int32_t op = object.OperationIndex(*r.demonstration.FindMetadata("operation"));
      demos[static_cast<size_t>(op)].push_back(Primitives(r.demonstration));
    }
    models.push_back(pbd::ObjectModel::Train(object.name, codes, demos));
    for (const auto& r : recordings) {
      if (!r.is_process) continue;
      Process p{.object = &object,
                .model = models.size() - 1,
                .frames = RawFrames(r.demonstration),
                .end_s = r.demonstration.stream("glove").end_time()};
      for (const auto& s : r.truth) p.truth.push_back(object.OperationIndex(s.operation));
      p.batch = pbd::SegmentProcess(models.back(), Primitives(r.demonstration), object,
                                    catalogue.workbench, {})
                    .operations;
      processes.push_back(std::move(p));
    }
  }
  // Rules 4-5 of the commit rule on batch's operations: in start order, each
  // later than the one before and none the same operation as a kept one
  // starting within lag_s / 2.
  const auto commit_rule = [](const std::vector<pbd::SegmentedOperation>& ops, double lag_s) {
    std::vector<pbd::SegmentedOperation> kept;
    for (const auto& op : ops) {
      if (!kept.empty() && !(op.start_s > kept.back().start_s)) continue;
      const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const auto& k) {
        return k.operation == op.operation && std::abs(k.start_s - op.start_s) <= lag_s / 2;
      });
      if (!duplicate) kept.push_back(op);
    }
    return kept;
  };
  const auto codes = [](const std::vector<pbd::SegmentedOperation>& ops) {
    std::vector<int32_t> out;
    for (const auto& op : ops) out.push_back(op.operation);
    return out;
  };
  int batch_perfect = 0;
  for (const Process& p : processes) batch_perfect += codes(p.batch) == p.truth;
  for (const Setting& s : settings) {
    const pbd::LiveOptions options{
        .window_s = s.window_s, .lag_s = s.lag_s, .confirmations = s.confirmations};
    int identical = 0, live_perfect = 0;
    size_t matched = 0, live_ops = 0, batch_ops = 0;
    for (const Process& p : processes) {
      pbd::LiveSegmenter live(models[p.model], *p.object, catalogue.workbench,
                              primitives::Thresholds{}, options);
      for (const auto& f : p.frames) (void)live.Push(f);
      (void)live.Finish(p.end_s);
      const auto& committed = live.committed();
      const std::vector<pbd::SegmentedOperation> batch = commit_rule(p.batch, s.lag_s);
      size_t next = 0, m = 0;
      bool in_order = committed.size() == batch.size();
      for (size_t k = 0; k < committed.size(); ++k) {
        const auto& op = committed[k];
        in_order = in_order && op.operation == batch[k].operation &&
                   std::abs(op.start_s - batch[k].start_s) <= s.lag_s;
        for (size_t b = next; b < batch.size(); ++b) {
          if (batch[b].operation == op.operation &&
              std::abs(batch[b].start_s - op.start_s) <= s.lag_s) {
            ++m;
            next = b + 1;
            break;
          }
        }
      }
      identical += in_order;
      live_perfect += codes(committed) == p.truth;
      matched += m;
      live_ops += committed.size();
      batch_ops += batch.size();
    }
    fmt::print(R"({{"task": "pbd_live_agreement", "window_s": {}, "lag_s": {}, )"
               R"("confirmations": {}, "processes": {}, "identical": {:.4f}, "precision": {:.4f}, )"
               R"("recall": {:.4f}, "live_perfect": {}, "batch_perfect": {}}})"
               "\n",
               s.window_s, s.lag_s, s.confirmations, processes.size(),
               static_cast<double>(identical) / static_cast<double>(processes.size()),
               static_cast<double>(matched) / static_cast<double>(live_ops),
               static_cast<double>(matched) / static_cast<double>(batch_ops), live_perfect,
               batch_perfect);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const pbd::Catalogue& catalogue = pbd::DefaultCatalogue();
  std::vector<std::string> names(argv + 1, argv + argc);
  if (names.size() == 1 && names.front() == "--live-agreement") {
    LiveAgreement(catalogue);
    return 0;
  }
  for (const auto& o : catalogue.objects) {
    if (names.empty() || std::find(names.begin(), names.end(), o.name) != names.end()) {
      Run(o, catalogue);
    }
  }
  return 0;
}
