// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/online_learner.cc: three repeated primitives learned
// online (tree, graph, converging predictions), the query cases, Answer,
// label requests, incremental against batch, Flush, and bad frames.
#include "apprentice/assist/online_learner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/models/online.h"
#include "test_util.h"
#include "tree_compare.h"

namespace apprentice::assist {
namespace {

constexpr int kDims = 12;

// Primitive `kind` of `frames` frames: every dimension at its own level per
// kind (levels 2 apart) plus a smooth bump of amplitude 0.3 and noise 0.05.
FrameMatrix Primitive(int kind, int frames, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 0.05);
  FrameMatrix x(frames, kDims);
  for (int t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / (frames - 1);
    for (int d = 0; d < kDims; ++d) {
      const double level = 2.0 * ((kind + d) % 3 - 1);
      x(t, d) = level + 0.3 * std::sin(M_PI * s + 0.4 * d + kind) + z(rng);
    }
  }
  return x;
}

// `kinds` in order, each 40 to 60 frames long.
FrameMatrix Stream(const std::vector<int>& kinds, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> length(40, 60);
  std::vector<FrameMatrix> parts;
  Eigen::Index rows = 0;
  for (const int k : kinds) {
    parts.push_back(Primitive(k, length(rng), rng));
    rows += parts.back().rows();
  }
  FrameMatrix x(rows, kDims);
  Eigen::Index at = 0;
  for (const FrameMatrix& p : parts) {
    x.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return x;
}

std::vector<int> Rounds(const std::vector<int>& pattern, int rounds) {
  std::vector<int> kinds;
  for (int r = 0; r < rounds; ++r) kinds.insert(kinds.end(), pattern.begin(), pattern.end());
  return kinds;
}

LearnerOptions Options() {
  LearnerOptions o;
  o.scale = Eigen::VectorXd::Constant(kDims, 1.6);
  // Measured on these streams (before the channel units): 16 to 21
  // nats/frame between repetitions of a primitive (a small bump over little
  // noise), 29 000 and more between different ones; an absolute cutoff of 20
  // sat inside the first range, the relative default needs no setting.
  return o;
}

// The top-level node holding most of the segments of kind `kind` in an
// A B C ... stream learned by `learner` from its first segment on.
int32_t NodeOfKind(const OnlineLearner& learner, int kind) {
  const PrimitiveTree& tree = learner.tree();
  std::vector<int> votes(tree.nodes().size(), 0);
  for (int32_t s = kind; s < tree.num_segments(); s += 3) {
    const int32_t n = tree.NodeOf(s);
    if (n >= 0) ++votes[tree.TopLevel(n)];
  }
  return static_cast<int32_t>(std::max_element(votes.begin(), votes.end()) - votes.begin());
}

TEST(OnlineLearner, ThreeRepeatedPrimitivesGiveTreeGraphAndConvergingPredictions) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 6), 1);
  OnlineLearner learner(Options());
  std::vector<double> late_errors;
  int64_t closed = 0;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const LearnerUpdate u = learner.Push(x.row(t).transpose());
    EXPECT_EQ(u.frame, t);
    if (u.closed) ++closed;
    // Rounds 4 to 6: the error of the 6-frame prediction, per dimension.
    if (u.prediction && closed >= 9 && t + 6 < x.rows()) {
      late_errors.push_back((u.prediction->mean - x.row(t + 6).transpose()).norm() /
                            std::sqrt(kDims));
    }
  }
  learner.Flush();
  EXPECT_EQ(learner.tree().num_segments(), 18);
  std::vector<int32_t> top;
  for (const TreeNode& n : learner.tree().nodes()) {
    if (n.parent < 0) top.push_back(n.id);
  }
  ASSERT_EQ(top.size(), 3u);
  const int32_t a = NodeOfKind(learner, 0), b = NodeOfKind(learner, 1), c = NodeOfKind(learner, 2);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_NE(a, c);
  for (int32_t s = 0; s < 18; ++s) {
    ASSERT_GE(learner.tree().NodeOf(s), 0) << "segment " << s;
    EXPECT_EQ(learner.tree().TopLevel(learner.tree().NodeOf(s)), NodeOfKind(learner, s % 3))
        << "segment " << s;
  }
  EXPECT_EQ(learner.graph().Probability(a, b), 1.0);
  EXPECT_EQ(learner.graph().Probability(b, c), 1.0);
  EXPECT_EQ(learner.graph().Probability(c, a), 1.0);
  // The median error is a small fraction of the signal's scale (levels 2
  // apart, scale 1.6): the predictions follow the learned primitives.
  ASSERT_GT(late_errors.size(), 200u);
  std::nth_element(late_errors.begin(), late_errors.begin() + late_errors.size() / 2,
                   late_errors.end());
  EXPECT_LT(late_errors[late_errors.size() / 2], 0.2);
}

// Every field of two update lists equal (predictions to the bit).
void ExpectSameUpdates(const LearnerUpdates& a, const LearnerUpdates& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t t = 0; t < a.size(); ++t) {
    const LearnerUpdate &x = a[t], &y = b[t];
    ASSERT_EQ(x.frame, y.frame);
    ASSERT_EQ(x.closed.has_value(), y.closed.has_value()) << "frame " << t;
    if (x.closed) {
      EXPECT_EQ(x.closed->segment, y.closed->segment);
      EXPECT_EQ(x.closed->start, y.closed->start);
      EXPECT_EQ(x.closed->end, y.closed->end);
      EXPECT_EQ(x.closed->node, y.closed->node);
    }
    EXPECT_EQ(x.current, y.current) << "frame " << t;
    EXPECT_EQ(x.previous, y.previous) << "frame " << t;
    EXPECT_EQ(x.next, y.next) << "frame " << t;
    EXPECT_EQ(x.p_next, y.p_next) << "frame " << t;
    ASSERT_EQ(x.prediction.has_value(), y.prediction.has_value()) << "frame " << t;
    if (x.prediction) {
      EXPECT_EQ(x.prediction->state, y.prediction->state);
      EXPECT_EQ(x.prediction->t_o, y.prediction->t_o);
      EXPECT_EQ(x.prediction->mean, y.prediction->mean) << "frame " << t;
      EXPECT_EQ(x.prediction->covariance, y.prediction->covariance);
    }
    ASSERT_EQ(x.events.size(), y.events.size()) << "frame " << t;
    for (size_t e = 0; e < x.events.size(); ++e) {
      EXPECT_EQ(x.events[e].kind, y.events[e].kind);
      EXPECT_EQ(x.events[e].query, y.events[e].query);
      EXPECT_EQ(x.events[e].nodes, y.events[e].nodes);
      EXPECT_EQ(x.events[e].labels, y.events[e].labels);
      EXPECT_EQ(x.events[e].text, y.events[e].text);
    }
  }
}

LearnerUpdates PushAll(OnlineLearner& learner, const FrameMatrix& x) {
  LearnerUpdates updates;
  for (Eigen::Index t = 0; t < x.rows(); ++t) updates.push_back(learner.Push(x.row(t).transpose()));
  return updates;
}

ConstFramesView View(const FrameMatrix& x) { return {x.data(), x.rows(), x.cols()}; }

TEST(OnlineLearner, IncrementalEqualsBatch) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 3), 2);
  OnlineLearner learner(Options());
  const LearnerUpdates pushed = PushAll(learner, x);
  // Learn is the same as pushing frame by frame.
  ExpectSameUpdates(Learn(View(x), Options()), pushed);
  // The tree and graph equal a batch run over the segments the learner closed.
  std::vector<FrameMatrix> segments;
  for (const LearnerUpdate& u : pushed) {
    if (u.closed)
      segments.push_back(x.middleRows(u.closed->start, u.closed->end - u.closed->start));
  }
  const std::optional<SegmentEvent> last = learner.Flush();
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->end, x.rows());
  segments.push_back(x.middleRows(last->start, last->end - last->start));
  ASSERT_EQ(segments.size(), 9u);
  std::vector<ConstFramesView> views;
  for (const FrameMatrix& s : segments) views.push_back(View(s));
  ExpectSameTree(learner.tree(), BuildTree(views, learner.tree().options()));
}

// Pushes `x`, labelling every requested node at once (a Label while an
// insert is pending applies it early), then flushes.
LearnerUpdates PushLabelAndFlush(OnlineLearner& learner, const FrameMatrix& x) {
  LearnerUpdates updates;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    updates.push_back(learner.Push(x.row(t).transpose()));
    for (const LearnerEvent& e : updates.back().events) {
      if (e.kind == LearnerEventKind::kLabelRequest) learner.Label(e.nodes[0], "n");
    }
  }
  learner.Flush();
  return updates;
}

TEST(OnlineLearner, DelayedInsertOnAWorkerEqualsTheSameDelayOnTheCallersThread) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 4), 6);
  LearnerOptions sync = Options(), async = Options();
  sync.insert_async = false;
  async.insert_async = true;
  ASSERT_EQ(async.insert_delay, 4);
  OnlineLearner a(async), b(sync);
  ExpectSameUpdates(PushLabelAndFlush(a, x), PushLabelAndFlush(b, x));
  ExpectSameTree(a.tree(), b.tree());
}

// The applying frame recomputed from scratch, as the learner without the
// worker's preparation computed it (docs/assist.md, "The online learner"):
// lambda* by the forward filters of the new tree's top-level nodes over the
// open segment's frames plus the transition prior, and the prediction of a
// fresh MotionPredictor over the triple's window pushed the frames from the
// replay start to this one.
struct FreshApply {
  bool recognised = false;  // Enough frames to recognise (else lambda* is predicted).
  int32_t current = -1;
  Prediction prediction;
};

FreshApply RecomputeApplyingFrame(const PrimitiveTree& tree, const LearnerOptions& options,
                                  const FrameMatrix& x, int64_t t, const LearnerUpdate& u) {
  const int64_t previous_start = u.closed->start, segment_start = u.closed->end;
  std::vector<int32_t> top;
  for (const TreeNode& n : tree.nodes()) {
    if (n.parent < 0) top.push_back(n.id);
  }
  const auto top_count = [&](int32_t from, int32_t to) {
    int64_t sum = 0;
    for (const auto& [edge, count] : tree.graph().counts()) {
      if (tree.TopLevel(edge.first) == from && (to < 0 || tree.TopLevel(edge.second) == to)) {
        sum += count;
      }
    }
    return sum;
  };
  FreshApply out;
  const int64_t seen = std::min(t + 1 - segment_start, options.recognition_window);
  out.recognised = seen >= options.min_recognition_frames;
  double best = -std::numeric_limits<double>::infinity();
  const double a = options.transition_pseudocount, k = static_cast<double>(top.size());
  const double outgoing = static_cast<double>(top_count(u.previous, -1));
  for (const int32_t c : top) {
    const auto& hmm = tree.nodes()[c].model.hmm;
    models::ForwardFilter filter(hmm.chain());
    models::LogLikelihoodMatrix l;
    for (int64_t f = segment_start; f < segment_start + seen; ++f) {
      hmm.emission().LogLikelihood(ConstFramesView(x.row(f).data(), 1, x.cols()), l);
      filter.Push(l.row(0).transpose());
    }
    double score = filter.log_likelihood();
    if (u.previous >= 0) {
      score += std::log((static_cast<double>(top_count(u.previous, c)) + a) / (outgoing + a * k));
    }
    if (score > best) {
      best = score;
      out.current = c;
    }
  }
  const auto model = [&](int32_t n) { return n < 0 ? nullptr : &tree.nodes()[n].model; };
  const WindowModel window = BuildWindowModel(model(u.previous), tree.nodes()[u.current].model,
                                              model(u.next), options.window);
  const int64_t first = u.previous >= 0
                            ? std::max(previous_start, segment_start - window.part_frames[0])
                            : segment_start;
  const int64_t start = std::max(first, t - options.predict.window);
  const FrameMatrix replay = x.middleRows(start, t + 1 - start);
  out.prediction =
      PredictSequence(window, ConstFramesView(replay.data(), replay.rows(), replay.cols()),
                      options.predict)
          .back();
  return out;
}

TEST(OnlineLearner, TheApplyingFrameEqualsAFreshRecognitionAndReplayOverTheNewTree) {
  // The worker prepares the applying frame's recognisers, windows and
  // predictors; the caller catches them up on the frames since the close.
  // Each applying frame must still be what computing it there from scratch
  // gives, bit for bit.
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 5), 12);
  for (const bool async : {true, false}) {
    LearnerOptions o = Options();
    o.insert_async = async;
    OnlineLearner learner(o);
    int checked = 0;
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      const LearnerUpdate u = learner.Push(x.row(t).transpose());
      if (!u.closed || !u.prediction) continue;
      SCOPED_TRACE("frame " + std::to_string(t));
      const FreshApply fresh = RecomputeApplyingFrame(learner.tree(), learner.options(), x, t, u);
      if (fresh.recognised) {
        EXPECT_EQ(u.current, fresh.current);
      }
      EXPECT_EQ(u.prediction->state, fresh.prediction.state);
      EXPECT_EQ(u.prediction->velocity_factor, fresh.prediction.velocity_factor);
      EXPECT_EQ(u.prediction->t_o, fresh.prediction.t_o);
      EXPECT_EQ(u.prediction->mean, fresh.prediction.mean);
      EXPECT_EQ(u.prediction->covariance, fresh.prediction.covariance);
      EXPECT_EQ(u.prediction->rate, fresh.prediction.rate);
      ++checked;
    }
    // One per closed segment after the tree has its first node.
    EXPECT_GE(checked, 10) << (async ? "async" : "deferred");
  }
}

TEST(OnlineLearner, DelayedInsertIsAppliedExactlyKFramesAfterTheClose) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 3), 7);
  LearnerOptions now = Options(), later = Options();
  now.insert_delay = 0;
  later.insert_delay = 7;
  OnlineLearner a(now), b(later);
  const LearnerUpdates u = PushAll(a, x), v = PushAll(b, x);
  std::vector<std::pair<int64_t, SegmentEvent>> closed_now, closed_later;
  for (const LearnerUpdate& w : u) {
    if (w.closed) closed_now.emplace_back(w.frame + 7, *w.closed);
  }
  for (const LearnerUpdate& w : v) {
    if (w.closed) closed_later.emplace_back(w.frame, *w.closed);
  }
  ASSERT_EQ(closed_now.size(), 8u);
  ASSERT_EQ(closed_later.size(), closed_now.size());
  for (size_t k = 0; k < closed_now.size(); ++k) {
    EXPECT_EQ(closed_later[k].first, closed_now[k].first) << "segment " << k;
    EXPECT_EQ(closed_later[k].second.segment, closed_now[k].second.segment);
    EXPECT_EQ(closed_later[k].second.start, closed_now[k].second.start);
    EXPECT_EQ(closed_later[k].second.end, closed_now[k].second.end);
    EXPECT_EQ(closed_later[k].second.node, closed_now[k].second.node);
  }
  // Between the close and the apply the old tree is used: lambda_prev is unknown.
  const int64_t first_close = closed_now[3].first - 7;
  for (int64_t t = first_close; t < first_close + 7; ++t) EXPECT_EQ(v[t].previous, -1);
  EXPECT_GE(v[first_close + 7].previous, 0);
  a.Flush();
  b.Flush();
  ExpectSameTree(a.tree(), b.tree());
  // The bound of the option.
  later.insert_delay = 101;
  EXPECT_THROW(OnlineLearner{later}, InvalidArgument);
  later.insert_delay = -1;
  EXPECT_THROW(OnlineLearner{later}, InvalidArgument);
}

TEST(OnlineLearner, DemonstrationsAreNotChainedInTheGraphAndEqualABatchRun) {
  // Three demonstrations A B C: C -> A is never observed, A -> B and B -> C are.
  OnlineLearner learner(Options());
  std::vector<FrameMatrix> segments;
  std::vector<int32_t> starts;
  for (uint64_t demo = 0; demo < 3; ++demo) {
    const FrameMatrix x = Stream({0, 1, 2}, 20 + demo);
    starts.push_back(static_cast<int32_t>(segments.size()));
    for (const LearnerUpdate& u : PushAll(learner, x)) {
      if (u.closed)
        segments.push_back(x.middleRows(u.closed->start, u.closed->end - u.closed->start));
    }
    const std::optional<SegmentEvent> last = learner.Flush();
    ASSERT_TRUE(last.has_value());
    segments.push_back(x.middleRows(last->start, last->end - last->start));
  }
  ASSERT_EQ(segments.size(), 9u);
  const int32_t a = NodeOfKind(learner, 0), b = NodeOfKind(learner, 1), c = NodeOfKind(learner, 2);
  EXPECT_EQ(learner.graph().Count(c, a), 0);
  EXPECT_EQ(learner.graph().OutgoingCount(c), 0);
  EXPECT_GE(learner.graph().Count(a, b), 1);
  EXPECT_GE(learner.graph().Count(b, c), 1);
  std::vector<ConstFramesView> views;
  for (const FrameMatrix& s : segments) views.push_back(View(s));
  ExpectSameTree(learner.tree(), BuildTree(views, learner.tree().options(), starts));
  // Without the stream starts the batch run chains the demonstrations.
  EXPECT_GE(BuildTree(views, learner.tree().options()).graph().Count(c, a), 1);
}

TEST(OnlineLearner, DeterministicSuccessorGivesNoQueryAndLabelRequestsOncePerNode) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 4), 3);
  OnlineLearner learner(Options());
  std::vector<int32_t> requested;
  int64_t closed = 0, late_queries = 0;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const LearnerUpdate u = learner.Push(x.row(t).transpose());
    if (u.closed) ++closed;
    for (const LearnerEvent& e : u.events) {
      if (e.kind == LearnerEventKind::kLabelRequest) {
        ASSERT_EQ(e.nodes.size(), 1u);
        const TreeNode& node = learner.tree().nodes()[e.nodes[0]];
        EXPECT_GE(node.members.size(), 2u);
        EXPECT_TRUE(node.label.empty());
        requested.push_back(e.nodes[0]);
        learner.Label(e.nodes[0], "step " + std::to_string(e.nodes[0]));
      } else if (closed >= 6) {
        // From the third round on every successor has been seen, always the same.
        ++late_queries;
        EXPECT_EQ(e.query, QueryKind::kNone) << e.text;
        ASSERT_EQ(e.nodes.size(), 2u);
        // Named at its label request (in this update or an earlier one).
        EXPECT_EQ(e.labels[0], learner.tree().nodes()[e.nodes[0]].label);
        if (closed >= 9) {
          EXPECT_EQ(e.labels[0], "step " + std::to_string(e.nodes[0]));
        }
        EXPECT_EQ(u.p_next, 1.0);
      }
    }
  }
  std::sort(requested.begin(), requested.end());
  EXPECT_EQ(requested, (std::vector<int32_t>{0, 1, 2}));
  // One query per segment (and recognised primitive).
  EXPECT_GE(late_queries, 5);
}

TEST(OnlineLearner, FurcationGivesTheDocumentedQueryAndAnswerOverridesTheSuccessor) {
  // A B A C A B A C ...: after A, B and C each half of the time.
  const FrameMatrix x = Stream(Rounds({0, 1, 0, 2}, 4), 4);
  OnlineLearner learner(Options());
  int neutral = 0, reconfirm = 0, answered = 0;
  int64_t closed = 0;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const LearnerUpdate u = learner.Push(x.row(t).transpose());
    if (u.closed) ++closed;
    for (const LearnerEvent& e : u.events) {
      if (e.kind != LearnerEventKind::kQuery || closed < 8 || e.nodes.size() < 2) continue;
      const int64_t out = learner.graph().OutgoingCount(u.current);
      if (out < 2 || learner.graph().Probability(u.current, u.next) == 1.0) continue;
      // At the furcation: p = 1/2 asks neutrally (p <= epsilon), more suggests.
      if (u.p_next == 0.5) {
        EXPECT_EQ(e.query, QueryKind::kNeutral) << e.text;
        ++neutral;
      } else {
        EXPECT_GT(u.p_next, 0.5);
        EXPECT_EQ(e.query, QueryKind::kReconfirm) << e.text;
        ++reconfirm;
      }
      // The partner names the other branch: it is lambda_next from now on.
      int32_t other = -1;
      for (const auto& [edge, count] : learner.graph().counts()) {
        if (edge.first == u.current && edge.second != u.next) other = edge.second;
      }
      ASSERT_GE(other, 0);
      learner.Answer(other);
      if (t + 1 < x.rows()) {
        const LearnerUpdate v = learner.Push(x.row(++t).transpose());
        if (!v.closed) {
          EXPECT_EQ(v.next, other);
          EXPECT_EQ(v.p_next, learner.graph().Probability(v.current, other));
          ++answered;
        }
      }
    }
  }
  EXPECT_GE(neutral, 1);
  EXPECT_GE(reconfirm, 1);
  EXPECT_GE(answered, 2);
}

TEST(OnlineLearner, FlushLearnsTheLastPrimitiveAndStartsTheNextDemonstrationFresh) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 2), 5);
  OnlineLearner learner(Options());
  PushAll(learner, x);
  EXPECT_EQ(learner.tree().num_segments(), 5);
  const std::optional<SegmentEvent> last = learner.Flush();
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->segment, 5);
  EXPECT_EQ(last->end, x.rows());
  EXPECT_GE(last->node, 0);  // The second C joined the first: a node.
  EXPECT_EQ(learner.tree().num_segments(), 6);
  EXPECT_EQ(learner.frames(), 0);
  // The next demonstration: frame 0, no previous primitive; the knowledge stays.
  const LearnerUpdate u = learner.Push(x.row(0).transpose());
  EXPECT_EQ(u.frame, 0);
  EXPECT_EQ(u.previous, -1);
  EXPECT_EQ(learner.tree().nodes().size(), 3u);
  // ResetStream drops the open segment: nothing is inserted.
  for (Eigen::Index t = 1; t < 30; ++t) learner.Push(x.row(t).transpose());
  learner.ResetStream();
  EXPECT_EQ(learner.frames(), 0);
  EXPECT_EQ(learner.tree().num_segments(), 6);
  // A flush right after a reset has nothing to close.
  EXPECT_FALSE(learner.Flush().has_value());
  EXPECT_EQ(learner.tree().num_segments(), 6);
}

TEST(OnlineLearner, MergedNodesBecomeTheUpperNodesOfRecognition) {
  OnlineLearner learner(Options());
  PushAll(learner, Stream(Rounds({0, 1, 2}, 2), 9));
  learner.Flush();
  ASSERT_EQ(learner.tree().nodes().size(), 3u);
  const int32_t a = NodeOfKind(learner, 0), b = NodeOfKind(learner, 1);
  const std::vector<int32_t> sources{a, b};
  const int32_t merged = learner.Merge(sources, "reach");
  EXPECT_EQ(learner.tree().nodes()[merged].label, "reach");
  EXPECT_EQ(learner.tree().TopLevel(a), merged);
  // The stream goes on over the changed tree (window models rebuilt): only
  // top-level nodes are recognised, the merged one among them.
  bool saw_merged = false;
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 2), 10);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    const LearnerUpdate u = learner.Push(x.row(t).transpose());
    if (u.current >= 0) {
      EXPECT_LT(learner.tree().nodes()[u.current].parent, 0) << "frame " << t;
    }
    saw_merged = saw_merged || u.current == merged;
    if (u.prediction) {
      EXPECT_TRUE(u.prediction->mean.allFinite());
    }
  }
  EXPECT_TRUE(saw_merged);
}

TEST(OnlineLearner, TheOpenSegmentKeepsAtMostMaxSegmentFrames) {
  std::mt19937_64 rng(8);
  // A hold of 700 frames (kind 0's mean level and noise), then kind 1.
  std::normal_distribution<double> z(0.0, 0.05);
  const Eigen::RowVectorXd level = Primitive(0, 40, rng).colwise().mean();
  FrameMatrix x(750, kDims);
  for (int t = 0; t < 700; ++t) {
    for (int d = 0; d < kDims; ++d) x(t, d) = level(d) + z(rng);
  }
  x.bottomRows(50) = Primitive(1, 50, rng);
  LearnerOptions o = Options();
  o.max_segment_frames = 200;
  OnlineLearner learner(o);
  std::vector<SegmentEvent> closed;
  for (const LearnerUpdate& u : PushAll(learner, x)) {
    if (u.closed) closed.push_back(*u.closed);
  }
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_NEAR(static_cast<double>(closed[0].end), 700.0, 2.0);
  EXPECT_LE(closed[0].end - closed[0].start, 200);
  EXPECT_GE(closed[0].end - closed[0].start, 100);
  EXPECT_EQ(learner.tree().num_segments(), 1);
}

TEST(OnlineLearner, BadFramesThrowAndLeaveTheLearnerUnchanged) {
  const FrameMatrix x = Stream(Rounds({0, 1, 2}, 2), 6);
  OnlineLearner clean(Options()), hit(Options());
  LearnerUpdates a, b;
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    if (t == 37 || t == 150) {
      Eigen::VectorXd nan = x.row(t).transpose();
      nan(4) = std::numeric_limits<double>::quiet_NaN();
      APPRENTICE_EXPECT_THROW_WITH(hit.Push(nan), InvalidArgument,
                                   "frame " + std::to_string(t) + ", dimension 4");
      APPRENTICE_EXPECT_THROW_WITH(hit.Push(Eigen::VectorXd::Zero(kDims - 1)), InvalidArgument,
                                   "expected 12 values, found 11");
      EXPECT_EQ(hit.frames(), t);
    }
    a.push_back(clean.Push(x.row(t).transpose()));
    b.push_back(hit.Push(x.row(t).transpose()));
  }
  ExpectSameUpdates(a, b);
  APPRENTICE_EXPECT_THROW_WITH(hit.Answer(99), InvalidArgument, "next_node");
}

TEST(OnlineLearner, OptionsAreValidated) {
  LearnerOptions o = Options();
  o.scale.resize(0);
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "LearnerOptions::scale");
  o = Options();
  o.scale(3) = 0.0;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "scale(3)");
  o = Options();
  o.segmentation.scale = o.scale;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "segmentation.scale");
  o = Options();
  o.min_recognition_frames = 91;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "min_recognition_frames");
  o = Options();
  o.max_segment_frames = 199;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "max_segment_frames");
  o = Options();
  o.query_epsilon = 1.0;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "query_epsilon");
  o = Options();
  o.transition_pseudocount = -1.0;
  APPRENTICE_EXPECT_THROW_WITH(OnlineLearner{o}, InvalidArgument, "transition_pseudocount");
  o = Options();
  o.predict.horizon = -1.0;
  EXPECT_THROW(OnlineLearner{o}, InvalidArgument);
  o = Options();
  o.tree.min_members = 1;
  EXPECT_THROW(OnlineLearner{o}, InvalidArgument);
}

}  // namespace
}  // namespace apprentice::assist
