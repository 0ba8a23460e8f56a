// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 sections III-A and V: the primitive tree (incremental clustering
/// of segments by the symmetric KL rate between their HMMs, after Kulic,
/// Takano & Nakamura, IJRR 27(7) 2008, the seed's ref. [11]), the primitive
/// graph of transitions between its nodes, labels, node merging and the
/// three query cases of Fig. 4. The rules are in docs/assist.md, "Primitive
/// tree and graph".

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "apprentice/assist/primitive_model.h"
#include "apprentice/core/time_series.h"

namespace apprentice::assist {

/// Options of PrimitiveTree.
struct TreeOptions {
  EncodeOptions encode;  ///< Segments and node models (seed: 15 states).
  KlOptions kl;          ///< Every distance of the tree.
  /// Segments needed to form a node (a child group), >= 2 (seed section VII.B: 2).
  int min_members = 2;
  /// The similarity threshold at the top (root) level, in nats per frame of
  /// the symmetric KL rate: segments closer than this to each other form a
  /// node, a segment closer than this to a top-level node descends into it.
  /// Used only when relative_cutoff is 0.
  double cutoff = 20.0;
  /// > 0: the threshold under the root is relative_cutoff times the median
  /// of the distances between the reference_segments most recent segments
  /// (the new one included), and inside a node relative_cutoff times that
  /// median over the node's own segments (Kulic 2008's cut-off relative to
  /// the distances among a node's observations), so one value fits data
  /// whose KL rates differ by orders of magnitude; 0: the absolute `cutoff`
  /// and `depth_factor`. In [0, 1).
  double relative_cutoff = 0.1;
  /// Segments whose pairwise distances set the relative threshold, >= 2.
  int reference_segments = 16;
  /// Inside a node of depth k (top-level nodes: 0) the threshold is
  /// cutoff * depth_factor^(k + 1): deeper groups are tighter. In (0, 1).
  /// Used only when relative_cutoff is 0.
  double depth_factor = 0.05;
  /// Sequences drawn from each segment's HMM to train a node (the members'
  /// generated outputs), >= 1.
  int samples_per_member = 4;
  /// A node is trained on the generated outputs of at most this many of the
  /// segments under it (the most recent), >= 1, so an update costs the same
  /// after thousands of segments.
  int max_training_segments = 16;
};

/// One node of the tree: a behaviour primitive.
struct TreeNode {
  int32_t id = 0;       ///< Its index in PrimitiveTree::nodes().
  int32_t parent = -1;  ///< -1 for a top-level node (a child of the implicit root).
  std::vector<int32_t> children;
  /// Segment ids (insertion order: 0, 1, ...) held by this node itself, not
  /// by its children; ascending.
  std::vector<int32_t> members;
  PrimitiveModel model;
  std::string label;  ///< Empty until Label or Merge gives one.
  /// Made by Merge: trained on its children's generalized outputs (section V-A).
  bool merged = false;
};

/// Directed transition counts between nodes (seed section III-A, the
/// primitive graph): Probability(from, to) = count(from, to) / sum over to'
/// of count(from, to').
class PrimitiveGraph {
 public:
  /// @throws InvalidArgument for a negative id, naming it.
  void Observe(int32_t from_node, int32_t to_node);
  /// 0 when `from` has no outgoing transition.
  double Probability(int32_t from, int32_t to) const;
  /// The successor of the largest count (ties: the lowest id); nothing when
  /// `from` has no outgoing transition.
  std::optional<int32_t> MostLikelyNext(int32_t from) const;
  int64_t Count(int32_t from, int32_t to) const;
  int64_t OutgoingCount(int32_t from) const;
  /// The graph of these counts (a model file's, io/primitive_tree_file.h).
  /// @throws InvalidArgument for a negative id or a count < 1, naming the edge.
  static PrimitiveGraph FromCounts(const std::map<std::pair<int32_t, int32_t>, int64_t>& counts);
  /// Every (from, to) -> count, ordered.
  const std::map<std::pair<int32_t, int32_t>, int64_t>& counts() const { return counts_; }

 private:
  std::map<std::pair<int32_t, int32_t>, int64_t> counts_;
  std::map<int32_t, int64_t> outgoing_;
};

/// The incremental primitive tree and its graph. Deterministic: every seed
/// is derived from segment ids and the options, so the same segments in the
/// same order give the same tree.
class PrimitiveTree {
 public:
  /// @throws InvalidArgument naming the option out of range.
  explicit PrimitiveTree(TreeOptions options = {});

  /// Encodes `segment` (EncodePrimitive), descends to the closest node and
  /// makes it a member there; forms a child group when the rule of
  /// docs/assist.md finds one. Returns the node the segment belongs to
  /// afterwards (-1: the root, no node yet). Updates the graph.
  /// `starts_stream`: the segment is the first of a new demonstration, so
  /// the graph counts no transition from the previous segment (two
  /// demonstrations are independent); ignored for the first segment.
  /// @throws InvalidArgument ("segment: ...") for an empty or non-finite
  ///   segment or one whose dimension differs from the first segment's; the
  ///   tree is then unchanged.
  int32_t Insert(ConstFramesView segment, bool starts_stream = false);

  const std::vector<TreeNode>& nodes() const { return nodes_; }
  /// Segments held by no node (members of the implicit root), ascending.
  const std::vector<int32_t>& root_members() const { return root_members_; }
  int32_t num_segments() const { return static_cast<int32_t>(segments_.size()); }
  /// The node holding segment `segment` (-1: the root).
  /// @throws InvalidArgument for an id out of range.
  int32_t NodeOf(int32_t segment) const;
  /// The encoding of segment `segment`.
  const PrimitiveModel& SegmentModel(int32_t segment) const;
  /// The top-level ancestor of `node` (itself when top-level).
  int32_t TopLevel(int32_t node) const;
  /// A segment as a model file keeps it: its encoding and its node (-1: the
  /// root), enough to keep learning after a reload (the frames are not kept).
  struct SegmentRecord {
    PrimitiveModel model;
    int32_t node = -1;
    /// The first segment of a demonstration (Insert's starts_stream; always
    /// false for segment 0).
    bool starts_stream = false;
  };
  /// Every segment, in insertion order.
  std::vector<SegmentRecord> Segments() const;
  /// The tree of a model file: `nodes` as nodes() returns them, `segments` as
  /// Segments(), `graph` as graph(). Distances are recomputed when needed
  /// (deterministic: the same as before the save).
  /// @throws InvalidArgument naming the first inconsistency (node ids, parent
  ///   and children references, members against the segments' nodes, a cycle,
  ///   a model of another dimension).
  static PrimitiveTree Restore(TreeOptions options, std::vector<TreeNode> nodes,
                               std::vector<SegmentRecord> segments, PrimitiveGraph graph);
  /// The node a model descends to (-1: the root, no node close enough).
  int32_t Closest(const PrimitiveModel& model) const;
  /// Transitions between the nodes of consecutive segments (docs/assist.md).
  const PrimitiveGraph& graph() const { return graph_; }
  const TreeOptions& options() const { return options_; }

  /// Section V: attaches `text` to `node`.
  /// @throws InvalidArgument ("node: ...") for an id out of range.
  void Label(int32_t node, std::string text);
  /// Section V-A: a new node labelled `label`, trained on the generalized
  /// outputs of `nodes`, which become its children. The new node takes the
  /// place of the sources under their common parent; it adds no depth and,
  /// in the descent, is as close as its closest source. Returns its id.
  /// @throws InvalidArgument ("nodes[k]: ...") for fewer than 2 nodes, an id
  ///   out of range or repeated, or sources of different parents.
  int32_t Merge(std::span<const int32_t> nodes, std::string label);

 private:
  struct Segment {
    FrameMatrix frames;
    PrimitiveModel model;
    int32_t node = -1;
    bool starts_stream = false;
  };
  double Threshold(int32_t place) const;
  double SegmentDistance(int32_t a, int32_t b);
  double NodeDistance(const PrimitiveModel& model, int32_t node) const;
  const std::vector<int32_t>& ChildrenOf(int32_t place) const;
  std::vector<int32_t>& MembersOf(int32_t place);
  void Descendants(int32_t node, std::vector<int32_t>& segments) const;
  PrimitiveModel TrainNode(int32_t node) const;
  void Retrain(int32_t node);
  void RebuildGraph();

  TreeOptions options_;
  std::vector<TreeNode> nodes_;
  std::vector<int32_t> root_members_;
  std::vector<int32_t> top_level_;
  std::vector<Segment> segments_;
  std::map<std::pair<int32_t, int32_t>, double> distances_;
  PrimitiveGraph graph_;
  /// The median distance among the most recent segments (relative_cutoff),
  /// of the whole tree and of each node's segments (0 for a merged node).
  double reference_distance_ = 0;
  std::vector<double> node_references_;
  double MedianDistance(std::span<const int32_t> segments);
  void UpdateReference();
  /// The references of `node` and its ancestors.
  void UpdateNodeReferences(int32_t node);

 public:
  /// The threshold in force now under the root (-1) or inside `place`, in
  /// nats per frame: relative_cutoff times the median distance among the
  /// recent segments there, or `cutoff` * depth_factor^depth (docs/assist.md).
  /// @throws InvalidArgument for a node id out of range.
  double ThresholdIn(int32_t place) const {
    if (place != -1) TopLevel(place);  // the range check
    return Threshold(place);
  }
};

/// The tree after inserting `segments` in order; the segments whose ids are
/// in `stream_starts` are inserted with starts_stream (each the first of a
/// demonstration).
/// @throws InvalidArgument for an id of `stream_starts` out of range.
PrimitiveTree BuildTree(std::span<const ConstFramesView> segments, const TreeOptions& options = {},
                        std::span<const int32_t> stream_starts = {});

/// Section V-B, Fig. 4: what to ask the partner about the next primitive.
enum class QueryKind {
  kNone,       ///< p = 1: the next primitive is certain.
  kReconfirm,  ///< epsilon < p < 1: suggest it and ask to confirm.
  kNeutral,    ///< p <= epsilon: ask for the next step.
};

/// The default epsilon: the next primitive is suggested only when it follows
/// more often than all others together.
inline constexpr double kDefaultQueryEpsilon = 0.5;

/// @throws InvalidArgument unless 0 <= p_next <= 1 and 0 <= epsilon < 1.
QueryKind ChooseQuery(double p_next, double epsilon = kDefaultQueryEpsilon);

}  // namespace apprentice::assist
