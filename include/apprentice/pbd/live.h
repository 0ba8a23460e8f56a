// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Live process segmentation (seed 003 section 3.3: the sensors are read every
/// 0.15 s and the manipulation is understood while it happens).
///
/// seed 003 Algorithm 1 (segmentation.h) fits one polynomial over a whole recording's
/// timeline, which a stream does not have yet. LiveSegmenter therefore runs
/// it on a sliding window: raw frames go through primitives::StreamingPrimitives
/// (the batch primitives, frame by frame); at every new 0.15 s step the last
/// `window_s` seconds of the recording built so far are segmented
/// (ComputeTimelines + Segment + AssignLocations), and a segmented operation
/// is *committed* -- final, reported once -- when its start is older than
/// `now - lag_s` (the decision lag: enough of the timeline after it for the
/// fit to have settled) and it is not a duplicate of a committed operation.
///
/// Terminology: *now* is primitives::StreamingPrimitives::complete_until(),
/// the time up to which every primitive stream is final (hand_z lags the
/// frames by up to long_motion_steps - 1 steps); the *window* is
/// [now - window_s, now).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/object_model.h"
#include "apprentice/pbd/recording.h"
#include "apprentice/pbd/segmentation.h"
#include "apprentice/primitives/live_streams.h"

namespace apprentice::pbd {

/// Live segmentation settings. The defaults were chosen on 280 generated
/// processes (docs/pbd.md section 5.2, bench/pbd_live.sh): 82 % of them are
/// segmented live as in batch (after the commit rule's rules 4-5),
/// operation for operation within the lag.
struct LiveOptions {
  /// Length of the recording seed 003 Algorithm 1 sees at once, seconds: two to three
  /// operations (15 and 20 s agreed with batch in 85 % of the processes
  /// against 82 %, at a higher cost per window).
  double window_s = 12.0;
  /// Decision lag, seconds: an operation is committed once its start is
  /// older than now - lag_s (2 s agreed with batch in 73 % of the
  /// processes, 3 s in 82 %, 4 s in 85 %).
  double lag_s = 3.0;
  /// Operations starting in the first `edge_s` seconds of a window that does
  /// not start at the recording's start are ignored: their start may be the
  /// window's cut rather than the operation's.
  double edge_s = 1.0;
  /// An operation is committed only after this many consecutive windows have
  /// found it (the same operation, its start within lag_s / 2 of the
  /// previous window's): a maximum the sliding fit makes and loses again is
  /// not committed. An operation the same as a committed one starting within
  /// lag_s / 2 is a duplicate and never committed (rule 5): this also drops
  /// Algorithm 1's own near-repeats, and a regrasp within lag_s / 2 of its
  /// grasp (docs/pbd.md section 5.2).
  int confirmations = 3;
  /// Segment once every this many new steps (1 = at every 0.15 s step).
  int every_steps = 1;
  /// The object's variant being manipulated (ObjectVariant::name): its
  /// length_m places the actuation points of the locations and of the
  /// action plan (PrimitiveRecording::variant of recording()); "" = the
  /// object's own length_m.
  std::string variant;
  /// seed 003 Algorithm 1's settings for every window.
  SegmentOptions segment;
  /// Sampling and hand_z settings (as the model's recordings were made).
  primitives::StreamOptions streams;
};

/// @throws InvalidArgument naming the first violated requirement: finite
///   positive window_s, 0 <= lag_s, 0 <= edge_s, lag_s + edge_s < window_s,
///   every_steps >= 1, confirmations >= 1, and valid stream options.
void Validate(const LiveOptions& options);

/// Segments a process while it is performed.
///
/// @code
///   LiveSegmenter live(model, catalogue.object("bottle_big"), catalogue.workbench, thresholds);
///   for (const primitives::RawFrame& f : frames) {
///     for (const SegmentedOperation& op : live.Push(f)) Announce(op);  // committed now
///   }
///   live.Finish();  // the operations still undecided at the end
///   std::vector<ProcessStep> plan = live.RunningPlan();
/// @endcode
///
/// A committed operation keeps its start, score and location; its end_s is
/// the next committed operation's start once there is one (until then the
/// end of the window it was committed in), and the recording's end for the
/// last one after Finish.
class LiveSegmenter {
 public:
  /// Keeps copies of the model, object and workbench.
  /// @throws InvalidArgument for invalid thresholds or options, an object
  ///   whose operations are not the model's (same codes, same order), or a
  ///   variant the object does not have (naming its variants).
  LiveSegmenter(ObjectModel model, ObjectSpec object, Workbench workbench,
                const primitives::Thresholds& thresholds, const LiveOptions& options = {});
  /// Shares the immutable model, object and workbench (never modified
  /// here): many streams of one object (serve::Session) then hold only their
  /// own decoder state. @throws as above, and for a null pointer.
  LiveSegmenter(std::shared_ptr<const ObjectModel> model, std::shared_ptr<const ObjectSpec> object,
                std::shared_ptr<const Workbench> workbench,
                const primitives::Thresholds& thresholds, const LiveOptions& options = {});

  /// Adds one frame; returns the operations committed by it (a buffer valid
  /// until the next call). @throws as primitives::StreamingPrimitives::Push
  ///   (a rejected frame changes nothing).
  const std::vector<SegmentedOperation>& Push(const primitives::RawFrame& frame);
  /// Ends the recording (`end_s` as StreamingPrimitives::Finish): segments the
  /// last window and commits every operation not committed yet, whatever its
  /// age. @throws as StreamingPrimitives::Finish.
  const std::vector<SegmentedOperation>& Finish(std::optional<double> end_s = std::nullopt);
  /// Forgets the recording and the committed operations.
  void Reset();

  /// Every committed operation, in start order.
  const std::vector<SegmentedOperation>& committed() const { return committed_; }
  /// The committed operations as the process so far: operation codes and
  /// locations.
  std::vector<ProcessStep> RunningPlan() const;
  /// The recording built so far (every step and every final event).
  const PrimitiveRecording& recording() const { return recording_; }
  /// The last window's segmentation (tentative: operations not committed
  /// yet are among them).
  const Segmentation& last_segmentation() const { return segmentation_; }
  /// How many windows were segmented.
  int64_t segmentations() const { return segmentations_; }
  const LiveOptions& options() const { return options_; }
  const primitives::StreamingPrimitives& streams() const { return streams_; }

 private:
  void Absorb(const primitives::LiveUpdate& update);
  // Segments the window ending at `now` and commits what is old enough
  // (everything when `final`).
  void SegmentWindow(double now, bool final);
  void BuildWindow(double from, double now);

  std::shared_ptr<const ObjectModel> model_;
  std::shared_ptr<const ObjectSpec> object_;
  std::shared_ptr<const Workbench> workbench_;
  LiveOptions options_;
  primitives::StreamingPrimitives streams_;
  // Model variable j <-> stream index of streams_.
  std::vector<int32_t> stream_of_;
  std::vector<double> weights_;  // the model's normalised weights

  PrimitiveRecording recording_;
  std::vector<double> step_times_;  // every step's time (recording_ has none without position)
  PrimitiveRecording window_;
  Segmentation segmentation_;
  std::vector<SegmentedOperation> committed_;
  std::vector<SegmentedOperation> newly_committed_;
  // The previous window's operations with the number of consecutive windows
  // that found each (see LiveOptions::confirmations), and this window's.
  struct Candidate {
    int32_t operation = 0;
    double start_s = 0;
    int windows = 0;
  };
  std::vector<Candidate> candidates_, next_candidates_;
  int64_t segmentations_ = 0;
  size_t steps_at_last_segmentation_ = 0;
  bool started_ = false;
};

/// The action plan of the operations `live` committed so far: their process
/// classified (seed 003 Algorithm 2 with `confusion`, the object's
/// ConfusionMatrix::counts) and its steps located on live.recording(), as
/// pbd classify --plan makes it from a whole recording. Shared by pbd live
/// and apprentice serve. @throws as ClassifyProcess and MakeActionPlan.
ActionPlan LivePlan(const LiveSegmenter& live, const ObjectSpec& object,
                    const Eigen::MatrixXd& confusion);

}  // namespace apprentice::pbd
