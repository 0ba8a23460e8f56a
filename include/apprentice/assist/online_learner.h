// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 sections II-V, VII.B: the online learner, one Push per 20 Hz
/// frame. The change-point detector (segmentation.h) cuts the stream; every
/// closed segment is inserted into the primitive tree (primitive_tree.h),
/// whose graph learns the transitions; the current primitive lambda* is
/// recognised among the top-level nodes, its predecessor and most likely
/// successor complete the window HMM (prediction.h) whose MotionPredictor
/// gives the eq. 2 prediction; queries (section V-B, Fig. 4) and label
/// requests (section II) are reported as events. The rules are in
/// docs/assist.md, "The online learner".
///
/// @code
///   assist::LearnerOptions options;
///   options.scale = per_dimension_std;  // D values
///   assist::OnlineLearner learner(options);
///   for (...) {
///     const assist::LearnerUpdate u = learner.Push(frame);
///     if (u.prediction) { /* u.prediction->mean: 6 frames ahead */ }
///     for (const auto& e : u.events) { /* ask the partner */ }
///   }
///   learner.Flush();  // end of the demonstration: learn its last primitive
/// @endcode

#include <array>
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "apprentice/assist/prediction.h"
#include "apprentice/assist/primitive_tree.h"
#include "apprentice/assist/segmentation.h"
#include "apprentice/core/time_series.h"
#include "apprentice/core/worker.h"
#include "apprentice/models/online.h"

namespace apprentice::assist {

/// Options of OnlineLearner (defaults in docs/assist.md).
struct LearnerOptions {
  /// The change-point detector; its `scale` must be left empty (the learner
  /// sets it to `scale`).
  ChangePointOptions segmentation;
  TreeOptions tree;
  WindowOptions window;
  PredictOptions predict;
  /// Frames since the last change point that recognition looks at (seed
  /// section VII.B: 90 samples); the decision is frozen after them. >= 1.
  int64_t recognition_window = 90;
  /// Before this many frames of a segment (>= 1, <= recognition_window) the
  /// current primitive is the graph's most likely successor of the previous.
  int64_t min_recognition_frames = 5;
  /// Laplace pseudo-count of the transition prior of recognition (>= 0,
  /// finite): P(prev -> c) = (count + a) / (outgoing + a K) over the K
  /// top-level nodes.
  double transition_pseudocount = 1.0;
  /// epsilon of ChooseQuery, in [0, 1).
  double query_epsilon = kDefaultQueryEpsilon;
  /// The open segment keeps at most this many frames (>= 200; default 6000
  /// = 5 min at 20 Hz): on reaching it, its older half is dropped and its
  /// start moves forward, so a segment that never ends costs bounded memory.
  int64_t max_segment_frames = 6000;
  /// Frames between closing a segment and applying its tree insert (>= 0,
  /// <= 100; default 4 = 200 ms at 20 Hz, more than a typical insert takes).
  /// 0: the insert runs inside the Push that closes the segment (the closing
  /// frame then costs the whole insert). K > 0: the segment closed at frame f
  /// is inserted into a copy of the tree, on a worker thread when
  /// insert_async, and the result is applied at the start of the Push of frame
  /// f + K (waiting for the worker if it is not done); until then the learner
  /// recognises and predicts with the old tree. Results depend on K, never on
  /// timing or on insert_async.
  int64_t insert_delay = 4;
  /// true: the delayed insert runs on a worker thread owned by the learner
  /// (started at the first delayed insert, core/worker.h); false: on the caller's thread, at the
  /// applying frame (the same results bit for bit, for a caller that wants no thread).
  bool insert_async = true;
  /// false: a closed segment is only recognised (PrimitiveTree::Closest of its
  /// encoding), not inserted: the tree and graph stay as they were (a model
  /// replayed by `assist predict` without --learn).
  bool learn = true;
  /// The per-dimension scale of the frames: D finite values > 0, required.
  /// The detector divides the frames by it.
  Eigen::VectorXd scale;
  /// true: the tree encodes segments in the units of `scale`
  /// (tree.encode.channel_scale = scale, set by the learner), so the variance
  /// floor is fair to every channel; false: tree.encode as given (model files
  /// written before this member read as false, docs/assist.md).
  bool channel_units = true;

  /// @throws InvalidArgument naming the member and what was found.
  void Validate() const;
};

/// A segment the learner closed and inserted into the tree.
struct SegmentEvent {
  int32_t segment = 0;  ///< Its id in the tree (insertion order).
  int64_t start = 0;    ///< First frame (stream index, since the last reset).
  int64_t end = 0;      ///< One past its last frame.
  int32_t node = -1;    ///< The node it joined (-1: the root, no node yet).
};

enum class LearnerEventKind {
  /// Section V-B: the query case for the current primitive's successor.
  kQuery,
  /// Section II: a node observed repeatedly has no label yet.
  kLabelRequest,
};

struct LearnerEvent {
  LearnerEventKind kind = LearnerEventKind::kQuery;
  /// kQuery: ChooseQuery(p_next, query_epsilon).
  QueryKind query = QueryKind::kNone;
  /// kQuery: {current, next} (next omitted when the graph knows none);
  /// kLabelRequest: {node}.
  std::vector<int32_t> nodes;
  /// The labels of `nodes` (empty strings for unlabelled nodes).
  std::vector<std::string> labels;
  /// What to say to the partner, ASCII, e.g. "next: node 2 'pour'? (p = 0.67)".
  std::string text;
};

/// The result of one frame.
struct LearnerUpdate {
  int64_t frame = 0;  ///< Stream index of the frame (since the last reset).
  /// The segment whose tree insert this frame applied, if any: with
  /// LearnerOptions::insert_delay K it closed K frames earlier (K = 0: this
  /// frame). With LearnerOptions::learn false: the segment this frame closed,
  /// segment -1 and the node it was recognised as.
  std::optional<SegmentEvent> closed;
  /// Top-level nodes: lambda*, lambda_prev, lambda_next (-1: none).
  int32_t current = -1;
  int32_t previous = -1;
  int32_t next = -1;
  /// P(current -> next) in the graph (over top-level nodes); 0 without next.
  double p_next = 0.0;
  /// Eq. 2, when a current primitive is known.
  std::optional<Prediction> prediction;
  std::vector<LearnerEvent> events;
};

using LearnerUpdates = std::vector<LearnerUpdate>;

class OnlineLearner {
 public:
  /// @throws InvalidArgument naming the option out of range.
  explicit OnlineLearner(LearnerOptions options);
  /// A learner that starts from `tree` (a model file's, PrimitiveTree::Restore)
  /// instead of an empty tree; the tree keeps its own options (tree.options()).
  /// @throws InvalidArgument as the other constructor, or for a tree of
  ///   another frame dimension than options.scale.
  OnlineLearner(LearnerOptions options, PrimitiveTree tree);
  OnlineLearner(const OnlineLearner&) = delete;
  OnlineLearner& operator=(const OnlineLearner&) = delete;
  ~OnlineLearner();

  /// One 20 Hz frame (D finite values).
  /// @throws InvalidArgument naming the frame index and dimension for a wrong
  ///   size or a non-finite value; the learner is then unchanged.
  LearnerUpdate Push(const Eigen::Ref<const Eigen::VectorXd>& frame);

  /// End of a demonstration: closes the open segment (if it has at least
  /// segmentation.min_segment_frames frames) and inserts it, then
  /// ResetStream. Returns the closed segment.
  std::optional<SegmentEvent> Flush();
  /// Forgets the stream (detector, open segment, recognition, predictor,
  /// frame index) but keeps the tree, graph and labels.
  void ResetStream();

  /// Section V: the partner's word for `node`.
  /// @throws InvalidArgument for an unknown node.
  void Label(int32_t node, std::string text);
  /// The partner's answer to a query: `next_node` (a node id) is lambda_next
  /// for the rest of the current segment.
  /// @throws InvalidArgument for an unknown node.
  void Answer(int32_t next_node);
  /// Section V-A, PrimitiveTree::Merge. Returns the new node.
  int32_t Merge(std::span<const int32_t> nodes, std::string label);

  /// The tree as applied so far (without a delayed insert still pending).
  const PrimitiveTree& tree() const { return *tree_; }
  const PrimitiveGraph& graph() const { return tree_->graph(); }
  const LearnerOptions& options() const { return options_; }
  /// A closed segment's delayed insert is not applied yet (insert_delay).
  bool insert_pending() const { return pending_.has_value(); }
  /// The pending insert's worker is done: applying it will not wait (false
  /// without a pending insert, and with insert_async false, whose job runs
  /// when applied). For a caller that watches for a late worker.
  bool insert_ready() const;
  /// Frames pushed since construction or the last reset.
  int64_t frames() const { return frame_; }

 private:
  struct Recognizer;
  using WindowKey = std::array<int32_t, 3>;  // (previous, current, next)
  // A predictor over windows_[key] that has seen the stream's frames
  // [start, start + predictor->frames()): the state a fresh predictor replayed
  // over them has, whatever frame it was made at (it depends on nothing else).
  struct Replayed {
    std::unique_ptr<MotionPredictor> predictor;
    int64_t start = 0;
  };
  // What the insert job prepares after the insert, for the frame that applies
  // it (docs/assist.md, "Delayed insert"): the new tree's recognisers over the
  // open segment's frames up to the close, the window models of the triples
  // that can follow, and their predictors replayed up to the close.
  struct Prepared {
    bool recognition = false;  // `recognizers` prepared (no exception)
    std::vector<std::unique_ptr<Recognizer>> recognizers;
    int64_t recognized = 0;  // Open-segment frames they have seen.
    std::map<WindowKey, WindowModel> windows;
    std::map<WindowKey, Replayed> predictors;
  };
  // A closed segment whose insert is delayed (insert_delay): the job owns a
  // copy of the segment and shares the (then immutable) tree it inserts into
  // a copy of, so the worker touches nothing the caller's thread writes.
  struct InsertResult {
    std::shared_ptr<PrimitiveTree> tree;
    int32_t node = -1;
    Prepared prepared;
  };
  struct PendingInsert {
    SegmentEvent event;
    int64_t apply_at = 0;  // The frame index whose Push applies it.
    // The job until it is posted to worker_ (PostPending), then empty.
    std::packaged_task<InsertResult()> task;
    std::future<InsertResult> result;
  };
  // The frames the job prepares from: stream frames [first_frame, first_frame
  // + rows) (the closed segment and the open frames up to the close).
  struct PrepareInput {
    FrameMatrix frames;
    int64_t first_frame = 0;
    int64_t segment_start = 0;  // The open segment's first frame.
    int64_t apply_at = 0;
    int64_t recognition_window = 0;
    WindowOptions window;
    PredictOptions predict;
  };
  // What an applying frame replaced: freed by the next insert job on its
  // worker, not by the control thread (a tree copy holds thousands of
  // matrices). Members in that order: the predictors point into the windows.
  struct Retired {
    std::shared_ptr<PrimitiveTree> tree;
    std::map<WindowKey, WindowModel> windows;
    std::map<WindowKey, Replayed> spares;
    std::unique_ptr<MotionPredictor> predictor;
  };
  static Prepared Prepare(const PrimitiveTree& tree, int32_t previous, const PrepareInput& in);
  void CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame) const;
  void CloseSegment(int64_t end, bool immediate, LearnerUpdate* update);
  void ApplyPending(LearnerUpdate* update);
  // Hands a pending insert's job to worker_ (insert_async), once.
  void PostPending();
  void RestartRecognition();
  void StepRecognition();
  void Decide(LearnerUpdate* update);
  void UpdatePredictor(LearnerUpdate* update, const Eigen::Ref<const Eigen::VectorXd>& frame);
  // The predictor in use becomes a spare (its window may come back).
  void RetirePredictor();
  void InvalidateModels();
  std::string LabelOf(int32_t node) const;

  LearnerOptions options_;
  Eigen::Index dims_;
  OnlineChangePointDetector detector_;
  // Never written while an insert is pending (Label, Merge and a new close
  // apply it first): the worker reads it concurrently with the caller.
  std::shared_ptr<PrimitiveTree> tree_;
  int64_t frame_ = 0;
  // The open segment: frames from segment_start_ to frame_ (stream indices).
  int64_t segment_start_ = 0;
  int64_t previous_start_ = 0;  // The previous segment's first frame.
  FrameMatrix open_;
  int64_t open_rows_ = 0;
  // The next closed segment is the first of this stream (Insert's starts_stream).
  bool stream_start_ = true;
  // The top-level node of the previous segment (-1: none this stream).
  int32_t previous_ = -1;
  int32_t current_ = -1;
  int32_t next_ = -1;
  std::optional<int32_t> answered_next_;
  // Recognition: one forward filter per top-level node over the open segment.
  std::vector<std::unique_ptr<Recognizer>> recognizers_;
  // Query and label-request bookkeeping (docs/assist.md).
  std::set<int32_t> queried_;
  std::set<int32_t> label_requested_;
  // Window models per (previous, current, next) and the predictor over one.
  std::map<WindowKey, WindowModel> windows_;
  WindowKey window_key_{-2, -2, -2};
  std::unique_ptr<MotionPredictor> predictor_;
  int64_t predictor_start_ = 0;  // The first stream frame predictor_ has seen.
  // Predictors not in use, over windows_ (declared after it: destroyed
  // first); reused when their triple returns and the frames they miss are
  // still in recent_.
  std::map<WindowKey, Replayed> spare_;
  // The last predict.window frames, oldest first (replayed on a new triple).
  FrameMatrix recent_;
  int64_t recent_rows_ = 0;
  // Released by the next insert job (Retired); cleared by ResetStream.
  std::vector<std::unique_ptr<Retired>> retired_;
  // A segment whose insert Label or Merge applied, for the next Push.
  std::optional<SegmentEvent> unreported_;
  // The thread of the delayed inserts (insert_async); the jobs own or share
  // all they read, so it may outlive any other member.
  SerialWorker<InsertResult> worker_;
  // Declared last: destroyed first (its future does not wait; worker_ does).
  std::optional<PendingInsert> pending_;
};

/// Push of every row of `frames` through a fresh OnlineLearner (no Flush).
LearnerUpdates Learn(ConstFramesView frames, const LearnerOptions& options);

}  // namespace apprentice::assist
