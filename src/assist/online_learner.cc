// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/online_learner.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

ConstFramesView Rows(const FrameMatrix& x, int64_t first, int64_t count) {
  return {x.data() + first * x.cols(), count, x.cols()};
}

// Appends `frame` to the first `*rows` rows of `buffer`, doubling its
// capacity when full (amortised O(D) per frame).
void Append(FrameMatrix& buffer, int64_t* rows, const Eigen::Ref<const Eigen::VectorXd>& frame) {
  if (*rows == buffer.rows()) {
    FrameMatrix grown(std::max<int64_t>(16, 2 * buffer.rows()), frame.size());
    // An empty buffer is 0 x 0, not 0 x D: copy only what there is.
    if (*rows > 0) grown.topRows(*rows) = buffer.topRows(*rows);
    buffer.swap(grown);
  }
  buffer.row(*rows) = frame.transpose();
  ++*rows;
}

// The detector's options with the learner's scale (the only units it needs).
ChangePointOptions DetectorOptions(const LearnerOptions& options) {
  options.Validate();
  ChangePointOptions o = options.segmentation;
  o.scale = options.scale;
  return o;
}

// The options the learner runs with: the tree's channel units from `scale`.
LearnerOptions Effective(LearnerOptions options) {
  if (options.channel_units) options.tree.encode.channel_scale = options.scale;
  return options;
}

std::string Quoted(const std::string& label) {
  return label.empty() ? std::string() : fmt::format(" '{}'", label);
}

std::vector<int32_t> TopLevelNodes(const PrimitiveTree& tree) {
  std::vector<int32_t> top;
  for (const TreeNode& n : tree.nodes()) {
    if (n.parent < 0) top.push_back(n.id);
  }
  return top;
}

// The graph over top-level nodes: the tree's counts with both ends mapped to
// their top-level ancestors (seed VII.B: only the upper nodes predict).
int64_t TopCount(const PrimitiveTree& tree, int32_t from, int32_t to) {
  int64_t sum = 0;
  for (const auto& [edge, count] : tree.graph().counts()) {
    if (tree.TopLevel(edge.first) == from && tree.TopLevel(edge.second) == to) sum += count;
  }
  return sum;
}

int64_t TopOutgoing(const PrimitiveTree& tree, int32_t from) {
  int64_t sum = 0;
  for (const auto& [edge, count] : tree.graph().counts()) {
    if (tree.TopLevel(edge.first) == from) sum += count;
  }
  return sum;
}

std::optional<int32_t> TopNext(const PrimitiveTree& tree, int32_t from) {
  if (from < 0) return std::nullopt;
  std::optional<int32_t> best;
  int64_t best_count = 0;
  for (const int32_t to : TopLevelNodes(tree)) {
    const int64_t c = TopCount(tree, from, to);
    if (c > best_count) {
      best = to;
      best_count = c;
    }
  }
  return best;
}

// The window model of a triple (previous, current, next) of `tree`.
WindowModel BuildWindow(const PrimitiveTree& tree, const std::array<int32_t, 3>& key,
                        const WindowOptions& options) {
  const auto model = [&](int32_t n) { return n < 0 ? nullptr : &tree.nodes()[n].model; };
  return BuildWindowModel(model(key[0]), tree.nodes()[key[1]].model, model(key[2]), options);
}

// The first stream frame a new predictor over `window` is replayed from at
// frame `at` (docs/assist.md, "The online learner", 3): the open segment's
// frames and, with a previous primitive, as many of the previous segment's
// last frames as the window's previous part covers; at most the last
// `recent` frames (those the replay buffer holds).
int64_t ReplayStart(const WindowModel& window, bool has_previous, int64_t previous_start,
                    int64_t segment_start, int64_t at, int64_t recent) {
  const int64_t first = has_previous
                            ? std::max(previous_start, segment_start - window.part_frames[0])
                            : segment_start;
  return at - std::clamp<int64_t>(at - first, 0, recent);
}

}  // namespace

void LearnerOptions::Validate() const {
  if (scale.size() < 1) {
    throw InvalidArgument(
        "LearnerOptions::scale: expected the D per-dimension scales of the frames, found none");
  }
  for (Eigen::Index d = 0; d < scale.size(); ++d) {
    if (!std::isfinite(scale(d)) || scale(d) <= 0) {
      throw InvalidArgument(fmt::format(
          "LearnerOptions::scale({}): expected a finite value > 0, found {}", d, scale(d)));
    }
  }
  if (segmentation.scale.size() != 0) {
    throw InvalidArgument(
        fmt::format("LearnerOptions::segmentation.scale: expected none (the learner uses "
                    "LearnerOptions::scale), found {} values",
                    segmentation.scale.size()));
  }
  if (recognition_window < 1) {
    throw InvalidArgument(fmt::format(
        "LearnerOptions::recognition_window: expected >= 1 frame, found {}", recognition_window));
  }
  if (min_recognition_frames < 1 || min_recognition_frames > recognition_window) {
    throw InvalidArgument(fmt::format(
        "LearnerOptions::min_recognition_frames: expected 1 .. recognition_window ({}), found {}",
        recognition_window, min_recognition_frames));
  }
  if (!std::isfinite(transition_pseudocount) || transition_pseudocount < 0) {
    throw InvalidArgument(fmt::format(
        "LearnerOptions::transition_pseudocount: expected a finite value >= 0, found {}",
        transition_pseudocount));
  }
  if (insert_delay < 0 || insert_delay > 100) {
    throw InvalidArgument(fmt::format(
        "LearnerOptions::insert_delay: expected 0 .. 100 frames, found {}", insert_delay));
  }
  if (max_segment_frames < 200) {
    throw InvalidArgument(
        fmt::format("LearnerOptions::max_segment_frames: expected >= 200 frames, found {}",
                    max_segment_frames));
  }
  if (!(query_epsilon >= 0 && query_epsilon < 1)) {
    throw InvalidArgument(fmt::format(
        "LearnerOptions::query_epsilon: expected a value in [0, 1), found {}", query_epsilon));
  }
}

// Prefix recognition under one top-level node: the forward filter of its
// left-to-right HMM over the open segment's frames.
struct OnlineLearner::Recognizer {
  int32_t node;
  const models::Hmm<models::GaussianDiagEmission>* hmm;
  models::ForwardFilter filter;
  models::LogLikelihoodMatrix loglik;
  Recognizer(int32_t n, const models::Hmm<models::GaussianDiagEmission>& h)
      : node(n), hmm(&h), filter(h.chain()) {}
  void Push(ConstFramesView frame) {
    hmm->emission().LogLikelihood(frame, loglik);
    filter.Push(loglik.row(0).transpose());
  }
};

OnlineLearner::OnlineLearner(LearnerOptions options)
    : options_(Effective(std::move(options))),
      dims_(options_.scale.size()),
      detector_(dims_, DetectorOptions(options_)),
      tree_(std::make_shared<PrimitiveTree>(options_.tree)) {
  // The predictor's options are checked now, not at the first segment.
  const PrimitiveModel probe = [&] {
    FrameMatrix x = FrameMatrix::Zero(2, dims_);
    x(1, 0) = 1.0;
    const ConstFramesView v(x.data(), x.rows(), x.cols());
    return EncodePrimitive(std::span(&v, 1), options_.tree.encode);
  }();
  const WindowModel window = BuildWindowModel(nullptr, probe, nullptr, options_.window);
  MotionPredictor check(window, options_.predict);
  recent_.resize(options_.predict.window, dims_);
}

OnlineLearner::OnlineLearner(LearnerOptions options, PrimitiveTree tree)
    : OnlineLearner(std::move(options)) {
  if (tree.num_segments() > 0 && tree.SegmentModel(0).generalized.cols() != dims_) {
    throw InvalidArgument(
        fmt::format("tree: expected frames of {} values (options.scale), found {}", dims_,
                    tree.SegmentModel(0).generalized.cols()));
  }
  tree_ = std::make_shared<PrimitiveTree>(std::move(tree));
  InvalidateModels();  // the recognisers of the new tree's top-level nodes
}

// pending_ is destroyed first (an unposted job is dropped unrun), then
// worker_ waits for a job still running.
OnlineLearner::~OnlineLearner() = default;

void OnlineLearner::CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame) const {
  if (frame.size() != dims_) {
    throw InvalidArgument(
        fmt::format("frame {}: expected {} values, found {}", frame_, dims_, frame.size()));
  }
  for (Eigen::Index d = 0; d < dims_; ++d) {
    if (!std::isfinite(frame(d))) {
      throw InvalidArgument(fmt::format("frame {}, dimension {}: expected a finite value, found {}",
                                        frame_, d, frame(d)));
    }
  }
}

LearnerUpdate OnlineLearner::Push(const Eigen::Ref<const Eigen::VectorXd>& frame) {
  CheckFrame(frame);
  LearnerUpdate update;
  update.frame = frame_;
  // First, so that an exception from the worker leaves the frame unread.
  if (pending_ && frame_ >= pending_->apply_at) ApplyPending(&update);
  if (unreported_) update.closed = std::exchange(unreported_, std::nullopt);
  const std::optional<int64_t> change = detector_.Push(frame);
  Append(open_, &open_rows_, frame);
  ++frame_;
  if (open_rows_ > options_.max_segment_frames) {
    // The bound on the open segment: drop its older half. Recognition keeps
    // its scores (it only reads a segment's first frames).
    const int64_t drop = open_rows_ / 2;
    open_.topRows(open_rows_ - drop) = open_.middleRows(drop, open_rows_ - drop).eval();
    open_rows_ -= drop;
    segment_start_ += drop;
  }
  if (change && *change > segment_start_) {
    CloseSegment(*change, /*immediate=*/false, &update);
  } else if (open_rows_ <= options_.recognition_window) {
    StepRecognition();
  }
  Decide(&update);
  UpdatePredictor(&update, frame);
  // The frame enters the replay buffer after the predictor saw it.
  if (recent_rows_ == recent_.rows()) {
    recent_.topRows(recent_rows_ - 1) = recent_.bottomRows(recent_rows_ - 1).eval();
    --recent_rows_;
  }
  recent_.row(recent_rows_++) = frame.transpose();
  PostPending();
  return update;
}

void OnlineLearner::PostPending() {
  if (options_.insert_async && pending_ && pending_->task.valid()) {
    worker_.Post(std::move(pending_->task));
  }
}

void OnlineLearner::CloseSegment(int64_t end, bool immediate, LearnerUpdate* update) {
  // Inserts are applied in closing order: one still pending goes first.
  if (pending_) ApplyPending(update);
  const int64_t length = end - segment_start_;
  SegmentEvent event;
  event.start = segment_start_;
  event.end = end;
  const bool delayed = options_.learn && !immediate && options_.insert_delay > 0;
  if (delayed) {
    event.segment = tree_->num_segments();
    // The job owns its frames and shares the current tree, which nothing
    // writes until the job's result replaces it (ApplyPending).
    std::shared_ptr<const PrimitiveTree> base = tree_;
    // The segment and the open frames up to this one: what the job inserts
    // and prepares the applying frame from.
    PrepareInput in{.frames = open_.topRows(open_rows_),
                    .first_frame = segment_start_,
                    .segment_start = end,
                    .apply_at = frame_ - 1 + options_.insert_delay,
                    .recognition_window = options_.recognition_window,
                    .window = options_.window,
                    .predict = options_.predict};
    auto job = [base = std::move(base), in = std::move(in), length, starts = stream_start_,
                retired = std::exchange(retired_, {})]() mutable -> InsertResult {
      retired.clear();  // on the worker
      auto tree = std::make_shared<PrimitiveTree>(*base);
      const int32_t node = tree->Insert(Rows(in.frames, 0, length), starts);
      const int32_t previous = node < 0 ? -1 : tree->TopLevel(node);
      Prepared prepared = Prepare(*tree, previous, in);
      return {std::move(tree), node, std::move(prepared)};
    };
    // Posted to the learner's worker as the Push's last step (PostPending):
    // the worker's wake-up cannot delay this frame's own work. Unposted
    // (insert_async false, or an exception before the end of the Push), it
    // runs inside ApplyPending, with the same result.
    std::packaged_task<InsertResult()> task(std::move(job));
    std::future<InsertResult> result = task.get_future();
    pending_.emplace(PendingInsert{.event = event,
                                   .apply_at = frame_ - 1 + options_.insert_delay,
                                   .task = std::move(task),
                                   .result = std::move(result)});
  } else if (options_.learn) {
    event.segment = tree_->num_segments();
    event.node = tree_->Insert(Rows(open_, 0, length), stream_start_);
    update->closed = event;
  } else {
    const ConstFramesView segment = Rows(open_, 0, length);
    event.segment = -1;
    event.node = tree_->Closest(EncodePrimitive(std::span(&segment, 1), options_.tree.encode));
    update->closed = event;
  }
  stream_start_ = false;
  // The frames after the change point are the new segment's.
  const int64_t rest = open_rows_ - length;
  open_.topRows(rest) = open_.middleRows(length, rest).eval();
  open_rows_ = rest;
  previous_start_ = segment_start_;
  segment_start_ = end;
  // A delayed insert gives the segment's node (and so lambda_prev) only when
  // it is applied.
  previous_ = delayed || event.node < 0 ? -1 : tree_->TopLevel(event.node);
  answered_next_.reset();
  queried_.clear();
  current_ = next_ = -1;
  if (options_.learn && !delayed) {
    InvalidateModels();  // the tree changed
  } else {
    // The tree is as it was: its window models and spare predictors stay
    // valid (they depend on the tree and the frames only).
    RetirePredictor();
    RestartRecognition();
  }
}

void OnlineLearner::ApplyPending(LearnerUpdate* update) {
  PendingInsert pending = std::move(*pending_);
  pending_.reset();
  if (pending.task.valid()) pending.task();  // Not posted: run here.
  // Rethrows the job's exception: the insert is dropped, the tree stays.
  InsertResult result = pending.result.get();
  Prepared& prepared = result.prepared;
  // The old tree's models and what refers to them are kept for the next job
  // to free (the old recognisers point into the tree: they are replaced
  // below, before anything reads them); the prepared windows are the new
  // tree's.
  auto& retired = *retired_.emplace_back(std::make_unique<Retired>());
  retired.predictor = std::move(predictor_);
  retired.spares = std::exchange(spare_, {});
  retired.windows = std::exchange(windows_, std::move(prepared.windows));
  retired.tree = std::exchange(tree_, std::move(result.tree));
  window_key_ = {-2, -2, -2};
  pending.event.node = result.node;
  // Applied outside a Push (Label, Merge): the next Push reports it.
  (update != nullptr ? update->closed : unreported_) = pending.event;
  // The applied segment is still the previous one: a later close applies
  // the pending insert before its own.
  previous_ = result.node < 0 ? -1 : tree_->TopLevel(result.node);
  // The prepared predictors are those UpdatePredictor would replay up to the
  // close; it takes them and replays only the frames since.
  spare_ = std::move(prepared.predictors);
  const int64_t replay = std::min(open_rows_, options_.recognition_window);
  // Valid unless the open segment's start moved (max_segment_frames).
  if (prepared.recognition && pending.event.end == segment_start_ &&
      prepared.recognized <= replay) {
    // The recognisers RestartRecognition would build, caught up on the
    // frames that arrived since the close.
    recognizers_ = std::move(prepared.recognizers);
    for (auto& r : recognizers_) {
      for (int64_t t = prepared.recognized; t < replay; ++t) r->Push(Rows(open_, t, 1));
    }
  } else {
    RestartRecognition();
  }
}

OnlineLearner::Prepared OnlineLearner::Prepare(const PrimitiveTree& tree, int32_t previous,
                                               const PrepareInput& in) {
  // Everything here is what the caller's thread would compute at the applying
  // frame from the same tree and frames, so the results are the same; a part
  // that fails is left out and the caller computes it (and meets the same
  // error there).
  Prepared p;
  const int64_t end = in.first_frame + in.frames.rows();  // One past the closing frame.
  const auto frame = [&](int64_t t) { return Rows(in.frames, t - in.first_frame, 1); };
  const std::vector<int32_t> top = TopLevelNodes(tree);
  try {
    for (const int32_t node : top) {
      p.recognizers.push_back(std::make_unique<Recognizer>(node, tree.nodes()[node].model.hmm));
    }
    p.recognized = std::min(end - in.segment_start, in.recognition_window);
    for (auto& r : p.recognizers) {
      for (int64_t t = 0; t < p.recognized; ++t) r->Push(frame(in.segment_start + t));
    }
    p.recognition = true;
  } catch (const std::exception&) {
    p.recognizers.clear();
  }
  const int64_t recent = std::min(in.apply_at, in.predict.window);
  for (const int32_t current : top) {
    const int32_t next = TopNext(tree, current).value_or(-1);
    // The triples of the applying frame (previous known) and of the next
    // close (no previous until its own insert is applied).
    for (const int32_t prev : {previous, -1}) {
      const WindowKey key{prev, current, next};
      if (p.windows.contains(key)) continue;
      try {
        p.windows.emplace(key, BuildWindow(tree, key, in.window));
      } catch (const std::exception&) {
        continue;
      }
      if (prev != previous) continue;
      const WindowModel& window = p.windows.at(key);
      const int64_t start =
          ReplayStart(window, previous >= 0, in.first_frame, in.segment_start, in.apply_at, recent);
      try {
        auto predictor = std::make_unique<MotionPredictor>(window, in.predict);
        for (int64_t t = start; t < end; ++t) {
          predictor->Observe(in.frames.row(t - in.first_frame).transpose());
        }
        p.predictors.emplace(key, Replayed{std::move(predictor), start});
      } catch (const std::exception&) {
        // Left to the caller, as a window that fails to build.
      }
    }
  }
  return p;
}

void OnlineLearner::RetirePredictor() {
  if (predictor_) {
    spare_.insert_or_assign(window_key_, Replayed{std::move(predictor_), predictor_start_});
  }
  window_key_ = {-2, -2, -2};
}

void OnlineLearner::InvalidateModels() {
  // The predictors refer to cached windows whose node models just changed.
  spare_.clear();
  predictor_.reset();
  windows_.clear();
  window_key_ = {-2, -2, -2};
  RestartRecognition();
}

void OnlineLearner::RestartRecognition() {
  recognizers_.clear();
  for (const int32_t node : TopLevelNodes(*tree_)) {
    recognizers_.push_back(std::make_unique<Recognizer>(node, tree_->nodes()[node].model.hmm));
  }
  const int64_t replay = std::min(open_rows_, options_.recognition_window);
  for (auto& r : recognizers_) {
    for (int64_t t = 0; t < replay; ++t) r->Push(Rows(open_, t, 1));
  }
}

void OnlineLearner::StepRecognition() {
  const ConstFramesView last = Rows(open_, open_rows_ - 1, 1);
  for (auto& r : recognizers_) r->Push(last);
}

std::string OnlineLearner::LabelOf(int32_t node) const {
  return node < 0 ? std::string() : tree_->nodes()[node].label;
}

void OnlineLearner::Decide(LearnerUpdate* update) {
  const bool recognised = open_rows_ >= options_.min_recognition_frames && !recognizers_.empty();
  if (recognised) {
    // Prefix log-likelihood plus the smoothed log transition prior.
    const double k = static_cast<double>(recognizers_.size());
    const double a = options_.transition_pseudocount;
    const double out = previous_ < 0 ? 0.0 : static_cast<double>(TopOutgoing(*tree_, previous_));
    double best = -std::numeric_limits<double>::infinity();
    int32_t choice = -1;
    for (const auto& r : recognizers_) {
      double score = r->filter.log_likelihood();
      if (previous_ >= 0 && out + a * k > 0) {
        score += std::log((static_cast<double>(TopCount(*tree_, previous_, r->node)) + a) /
                          (out + a * k));
      }
      if (score > best) {
        best = score;
        choice = r->node;
      }
    }
    current_ = choice;
  } else {
    current_ = TopNext(*tree_, previous_).value_or(-1);
  }
  if (current_ < 0) {
    next_ = -1;
  } else if (answered_next_) {
    next_ = *answered_next_;
  } else {
    next_ = TopNext(*tree_, current_).value_or(-1);
  }
  update->current = current_;
  update->previous = previous_;
  update->next = next_;
  const int64_t out = current_ < 0 ? 0 : TopOutgoing(*tree_, current_);
  update->p_next =
      next_ < 0 || out == 0 ? 0.0 : static_cast<double>(TopCount(*tree_, current_, next_)) / out;
  if (!recognised || current_ < 0) return;
  if (queried_.insert(current_).second) {
    LearnerEvent e;
    e.kind = LearnerEventKind::kQuery;
    e.query = ChooseQuery(update->p_next, options_.query_epsilon);
    e.nodes.push_back(current_);
    if (next_ >= 0) e.nodes.push_back(next_);
    for (const int32_t n : e.nodes) e.labels.push_back(LabelOf(n));
    const std::string next_text = next_ < 0
                                      ? std::string("none known")
                                      : fmt::format("node {}{}", next_, Quoted(LabelOf(next_)));
    switch (e.query) {
      case QueryKind::kNone:
        e.text = fmt::format("next: {} (p = 1)", next_text);
        break;
      case QueryKind::kReconfirm:
        e.text = fmt::format("next: {}? (p = {:.2f})", next_text, update->p_next);
        break;
      case QueryKind::kNeutral:
        e.text = fmt::format("what comes after node {}{}? (most likely: {}, p = {:.2f})", current_,
                             Quoted(LabelOf(current_)), next_text, update->p_next);
        break;
    }
    update->events.push_back(std::move(e));
  }
  // Section II: a pattern observed repeatedly is worth a name.
  const TreeNode& node = tree_->nodes()[current_];
  if (node.label.empty() && !label_requested_.contains(current_)) {
    int64_t members = 0;
    std::vector<int32_t> stack{current_};
    while (!stack.empty()) {
      const TreeNode& n = tree_->nodes()[stack.back()];
      stack.pop_back();
      members += static_cast<int64_t>(n.members.size());
      stack.insert(stack.end(), n.children.begin(), n.children.end());
    }
    if (members >= options_.tree.min_members) {
      label_requested_.insert(current_);
      LearnerEvent e;
      e.kind = LearnerEventKind::kLabelRequest;
      e.nodes = {current_};
      e.labels = {std::string()};
      e.text = fmt::format("what is node {} called? (seen {} times)", current_, members);
      update->events.push_back(std::move(e));
    }
  }
}

void OnlineLearner::UpdatePredictor(LearnerUpdate* update,
                                    const Eigen::Ref<const Eigen::VectorXd>& frame) {
  // This frame's stream index; recent_ row r holds frame oldest + r.
  const int64_t at = frame_ - 1;
  const int64_t oldest = at - recent_rows_;
  // A spare that misses frames recent_ no longer holds is of no more use.
  std::erase_if(spare_, [&](const auto& entry) {
    return entry.second.start + entry.second.predictor->frames() < oldest;
  });
  if (current_ < 0) {
    RetirePredictor();
    return;
  }
  const WindowKey key{previous_, current_, next_};
  if (key != window_key_ || !predictor_) {
    RetirePredictor();
    auto it = windows_.find(key);
    if (it == windows_.end()) {
      it = windows_.emplace(key, BuildWindow(*tree_, key, options_.window)).first;
    }
    // A new triple: replay the recent frames so that the state estimate
    // (the windowed Viterbi over predict.window frames) is not lost, but
    // none from before the window's first part: the chain is left-to-right,
    // so frames of an earlier primitive would drive it to the wrong end. The
    // previous part covers the last part_frames[0] frames of its primitive's
    // output; as many of the previous segment's last frames are replayed.
    const WindowModel& window = it->second;
    const int64_t start =
        ReplayStart(window, previous_ >= 0, previous_start_, segment_start_, at, recent_rows_);
    // A spare that saw the frames from the same start is that replay up to
    // its last frame: it only catches up (Observe advances the state as Push).
    int64_t from = start;
    const auto spare = spare_.find(key);
    if (spare != spare_.end() && spare->second.start == start &&
        start + spare->second.predictor->frames() <= at) {
      predictor_ = std::move(spare->second.predictor);
      from = start + predictor_->frames();
    } else {
      predictor_ = std::make_unique<MotionPredictor>(window, options_.predict);
    }
    if (spare != spare_.end()) spare_.erase(spare);
    window_key_ = key;
    predictor_start_ = start;
    for (int64_t t = from; t < at; ++t) predictor_->Observe(recent_.row(t - oldest).transpose());
  }
  update->prediction = predictor_->Push(frame);
}

std::optional<SegmentEvent> OnlineLearner::Flush() {
  std::optional<SegmentEvent> closed;
  if (pending_) ApplyPending(nullptr);
  if (open_rows_ >= options_.segmentation.min_segment_frames) {
    LearnerUpdate update;
    CloseSegment(segment_start_ + open_rows_, /*immediate=*/true, &update);
    closed = update.closed;
  }
  ResetStream();
  return closed;
}

void OnlineLearner::ResetStream() {
  // The closed segment is learned, not lost (incremental = batch).
  if (pending_) ApplyPending(nullptr);
  unreported_.reset();  // the stream it belonged to is over
  detector_.Reset();
  frame_ = segment_start_ = previous_start_ = open_rows_ = recent_rows_ = 0;
  previous_ = current_ = next_ = -1;
  stream_start_ = true;
  answered_next_.reset();
  queried_.clear();
  label_requested_.clear();
  // Frame indices restart: no spare predictor's frames are known any more.
  spare_.clear();
  retired_.clear();
  predictor_.reset();
  window_key_ = {-2, -2, -2};
  RestartRecognition();
}

void OnlineLearner::Label(int32_t node, std::string text) {
  // The tree is written: a pending insert (which reads it) is applied first;
  // the next Push reports its segment.
  if (pending_) ApplyPending(nullptr);
  tree_->Label(node, std::move(text));
}

bool OnlineLearner::insert_ready() const {
  return pending_ &&
         pending_->result.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

void OnlineLearner::Answer(int32_t next_node) {
  if (next_node < 0 || next_node >= static_cast<int32_t>(tree_->nodes().size())) {
    throw InvalidArgument(fmt::format("next_node: expected a node id in [0, {}), found {}",
                                      tree_->nodes().size(), next_node));
  }
  answered_next_ = tree_->TopLevel(next_node);
}

int32_t OnlineLearner::Merge(std::span<const int32_t> nodes, std::string label) {
  if (pending_) ApplyPending(nullptr);  // as Label
  const int32_t merged = tree_->Merge(nodes, std::move(label));
  InvalidateModels();
  if (previous_ >= 0) previous_ = tree_->TopLevel(previous_);
  return merged;
}

LearnerUpdates Learn(ConstFramesView frames, const LearnerOptions& options) {
  OnlineLearner learner(options);
  LearnerUpdates updates;
  updates.reserve(static_cast<size_t>(frames.rows()));
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    updates.push_back(learner.Push(frames.row(t).transpose()));
  }
  return updates;
}

}  // namespace apprentice::assist
