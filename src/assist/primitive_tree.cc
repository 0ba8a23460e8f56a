// SPDX-License-Identifier: Apache-2.0
#include "apprentice/assist/primitive_tree.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "apprentice/core/error.h"
#include "apprentice/models/online.h"
#include "apprentice/train/restarts.h"

namespace apprentice::assist {
namespace {

constexpr int32_t kRoot = -1;

ConstFramesView View(const FrameMatrix& x) { return {x.data(), x.rows(), x.cols()}; }

void RequireAtLeast(const char* name, int64_t value, int64_t least) {
  if (value < least) {
    throw InvalidArgument(
        fmt::format("options.{}: expected an integer >= {}, found {}", name, least, value));
  }
}

void CheckOptions(const TreeOptions& o) {
  RequireAtLeast("min_members", o.min_members, 2);
  RequireAtLeast("samples_per_member", o.samples_per_member, 1);
  RequireAtLeast("max_training_segments", o.max_training_segments, 1);
  RequireAtLeast("kl.samples", o.kl.samples, 1);
  RequireAtLeast("kl.length", o.kl.length, 0);
  if (!(o.cutoff > 0) || !std::isfinite(o.cutoff)) {
    throw InvalidArgument(
        fmt::format("options.cutoff: expected a finite value > 0, found {}", o.cutoff));
  }
  if (!(o.relative_cutoff >= 0 && o.relative_cutoff < 1)) {
    throw InvalidArgument(fmt::format(
        "options.relative_cutoff: expected a value in [0, 1), found {}", o.relative_cutoff));
  }
  RequireAtLeast("reference_segments", o.reference_segments, 2);
  if (!(o.depth_factor > 0 && o.depth_factor < 1)) {
    throw InvalidArgument(
        fmt::format("options.depth_factor: expected a value in (0, 1), found {}", o.depth_factor));
  }
}

}  // namespace

void PrimitiveGraph::Observe(int32_t from_node, int32_t to_node) {
  if (from_node < 0 || to_node < 0) {
    throw InvalidArgument(fmt::format("{}: expected a node id >= 0, found {}",
                                      from_node < 0 ? "from_node" : "to_node",
                                      from_node < 0 ? from_node : to_node));
  }
  ++counts_[{from_node, to_node}];
  ++outgoing_[from_node];
}

PrimitiveGraph PrimitiveGraph::FromCounts(
    const std::map<std::pair<int32_t, int32_t>, int64_t>& counts) {
  PrimitiveGraph g;
  for (const auto& [edge, count] : counts) {
    if (edge.first < 0 || edge.second < 0 || count < 1) {
      throw InvalidArgument(fmt::format(
          "graph edge ({}, {}): expected node ids >= 0 and a count >= 1, found count {}",
          edge.first, edge.second, count));
    }
    g.counts_[edge] = count;
    g.outgoing_[edge.first] += count;
  }
  return g;
}

int64_t PrimitiveGraph::Count(int32_t from, int32_t to) const {
  const auto it = counts_.find({from, to});
  return it == counts_.end() ? 0 : it->second;
}

int64_t PrimitiveGraph::OutgoingCount(int32_t from) const {
  const auto it = outgoing_.find(from);
  return it == outgoing_.end() ? 0 : it->second;
}

double PrimitiveGraph::Probability(int32_t from, int32_t to) const {
  const int64_t total = OutgoingCount(from);
  return total == 0 ? 0.0 : static_cast<double>(Count(from, to)) / static_cast<double>(total);
}

std::optional<int32_t> PrimitiveGraph::MostLikelyNext(int32_t from) const {
  std::optional<int32_t> best;
  int64_t best_count = 0;
  // Ordered by (from, to): the first of the largest count is the lowest id.
  for (auto it = counts_.lower_bound({from, INT32_MIN});
       it != counts_.end() && it->first.first == from; ++it) {
    if (it->second > best_count) {
      best_count = it->second;
      best = it->first.second;
    }
  }
  return best;
}

PrimitiveTree::PrimitiveTree(TreeOptions options) : options_(std::move(options)) {
  CheckOptions(options_);
}

std::vector<PrimitiveTree::SegmentRecord> PrimitiveTree::Segments() const {
  std::vector<SegmentRecord> out;
  out.reserve(segments_.size());
  for (const Segment& s : segments_) {
    out.push_back({.model = s.model, .node = s.node, .starts_stream = s.starts_stream});
  }
  return out;
}

PrimitiveTree PrimitiveTree::Restore(TreeOptions options, std::vector<TreeNode> nodes,
                                     std::vector<SegmentRecord> segments, PrimitiveGraph graph) {
  PrimitiveTree tree(std::move(options));
  const auto n = static_cast<int32_t>(nodes.size());
  const auto in_nodes = [&](int32_t id) { return id >= 0 && id < n; };
  const Eigen::Index dims = segments.empty() ? 0 : segments.front().model.generalized.cols();
  const auto fail = [](const std::string& message) { throw InvalidArgument(message); };
  for (size_t s = 0; s < segments.size(); ++s) {
    const int32_t node = segments[s].node;
    if (node != kRoot && !in_nodes(node)) {
      fail(fmt::format("segments[{}].node: expected -1 or a node id in [0, {}), found {}", s, n,
                       node));
    }
    if (segments[s].model.generalized.cols() != dims) {
      fail(fmt::format("segments[{}]: expected {} values per frame (as segment 0), found {}", s,
                       dims, segments[s].model.generalized.cols()));
    }
  }
  for (int32_t i = 0; i < n; ++i) {
    const TreeNode& node = nodes[static_cast<size_t>(i)];
    if (node.id != i) fail(fmt::format("nodes[{}].id: expected {}, found {}", i, i, node.id));
    if (node.parent != kRoot && (!in_nodes(node.parent) || node.parent == i)) {
      fail(fmt::format("nodes[{}].parent: expected -1 or another node id in [0, {}), found {}", i,
                       n, node.parent));
    }
    // Walking up from any node reaches the root within n steps: no cycle.
    int32_t up = i;
    for (int32_t steps = 0; up != kRoot; ++steps) {
      if (steps > n) fail(fmt::format("nodes[{}].parent: the parents form a cycle", i));
      up = nodes[static_cast<size_t>(up)].parent;
    }
    if (node.parent != kRoot) {
      const auto& siblings = nodes[static_cast<size_t>(node.parent)].children;
      if (std::find(siblings.begin(), siblings.end(), i) == siblings.end()) {
        fail(fmt::format("nodes[{}].parent: node {} does not list it among its children", i,
                         node.parent));
      }
    }
    for (size_t k = 0; k < node.children.size(); ++k) {
      const int32_t c = node.children[k];
      if (!in_nodes(c) || nodes[static_cast<size_t>(c)].parent != i ||
          (k > 0 && c <= node.children[k - 1])) {
        fail(
            fmt::format("nodes[{}].children[{}]: expected ascending ids of nodes whose parent is "
                        "{}, found {}",
                        i, k, i, c));
      }
    }
    for (size_t k = 0; k < node.members.size(); ++k) {
      const int32_t m = node.members[k];
      if (m < 0 || m >= static_cast<int32_t>(segments.size()) ||
          segments[static_cast<size_t>(m)].node != i || (k > 0 && m <= node.members[k - 1])) {
        fail(
            fmt::format("nodes[{}].members[{}]: expected ascending ids of segments whose node is "
                        "{}, found {}",
                        i, k, i, m));
      }
    }
    if (node.model.generalized.cols() != dims) {
      fail(fmt::format("nodes[{}].model: expected {} values per frame (as segment 0), found {}", i,
                       dims, node.model.generalized.cols()));
    }
  }
  for (size_t s = 0; s < segments.size(); ++s) {
    const int32_t node = segments[s].node;
    if (node == kRoot) {
      tree.root_members_.push_back(static_cast<int32_t>(s));
      continue;
    }
    const auto& members = nodes[static_cast<size_t>(node)].members;
    if (!std::binary_search(members.begin(), members.end(), static_cast<int32_t>(s))) {
      fail(fmt::format("segments[{}].node: node {} does not list it among its members", s, node));
    }
  }
  for (const auto& [edge, count] : graph.counts()) {
    if (!in_nodes(edge.first) || !in_nodes(edge.second)) {
      fail(fmt::format("graph edge ({}, {}): expected node ids in [0, {})", edge.first, edge.second,
                       n));
    }
  }
  for (const TreeNode& node : nodes) {
    if (node.parent == kRoot) tree.top_level_.push_back(node.id);
  }
  for (SegmentRecord& s : segments) {
    // Segment 0 starts the first stream anyway: the flag is kept false there
    // so that a file has one form per tree.
    const bool starts = s.starts_stream && !tree.segments_.empty();
    tree.segments_.push_back({.frames = FrameMatrix(0, dims),
                              .model = std::move(s.model),
                              .node = s.node,
                              .starts_stream = starts});
  }
  tree.nodes_ = std::move(nodes);
  tree.graph_ = std::move(graph);
  tree.UpdateReference();
  // Leaves first is not needed: each node's reference reads segments only.
  for (int32_t i = 0; i < n; ++i) tree.UpdateNodeReferences(i);
  return tree;
}

double PrimitiveTree::Threshold(int32_t place) const {
  // A merged node adds no depth: it names a set of primitives, its children
  // keep the thresholds they had as siblings.
  if (options_.relative_cutoff > 0) {
    // Kulic 2008: relative to the distances among the place's segments.
    while (place != kRoot && nodes_[static_cast<size_t>(place)].merged) {
      place = nodes_[static_cast<size_t>(place)].parent;
    }
    const double reference =
        place == kRoot ? reference_distance_ : node_references_[static_cast<size_t>(place)];
    return options_.relative_cutoff * reference;
  }
  // The depth of the level below `place` (0 under the root).
  int depth = 0;
  for (int32_t n = place; n != kRoot; n = nodes_[static_cast<size_t>(n)].parent) {
    if (!nodes_[static_cast<size_t>(n)].merged) ++depth;
  }
  return options_.cutoff * std::pow(options_.depth_factor, depth);
}

double PrimitiveTree::MedianDistance(std::span<const int32_t> segments) {
  // The pairs among the last reference_segments of them: each insert adds at
  // most reference_segments - 1 new distances (the others are cached), and
  // the median ignores the few very far pairs (a pause against a fast motion
  // is thousands of nats per frame away).
  const size_t keep = static_cast<size_t>(options_.reference_segments);
  if (segments.size() > keep) segments = segments.last(keep);
  std::vector<double> d;
  for (size_t a = 0; a < segments.size(); ++a) {
    for (size_t b = a + 1; b < segments.size(); ++b) {
      d.push_back(SegmentDistance(segments[a], segments[b]));
    }
  }
  if (d.empty()) return 0;  // one segment: nothing is similar yet
  const size_t mid = d.size() / 2;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(mid), d.end());
  double median = d[mid];
  if (d.size() % 2 == 0) {
    median =
        (median + *std::max_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(mid))) / 2;
  }
  return median;
}

void PrimitiveTree::UpdateReference() {
  if (options_.relative_cutoff == 0) return;
  std::vector<int32_t> all(segments_.size());
  std::iota(all.begin(), all.end(), 0);
  reference_distance_ = MedianDistance(all);
}

void PrimitiveTree::UpdateNodeReferences(int32_t node) {
  node_references_.resize(nodes_.size(), 0.0);
  if (options_.relative_cutoff == 0) return;
  for (int32_t n = node; n != kRoot; n = nodes_[static_cast<size_t>(n)].parent) {
    if (nodes_[static_cast<size_t>(n)].merged) continue;
    std::vector<int32_t> segments;
    Descendants(n, segments);
    std::sort(segments.begin(), segments.end());
    node_references_[static_cast<size_t>(n)] = MedianDistance(segments);
  }
}

double PrimitiveTree::SegmentDistance(int32_t a, int32_t b) {
  const auto key = std::minmax(a, b);
  const auto it = distances_.find(key);
  if (it != distances_.end()) return it->second;
  const double d = SymmetricKl(segments_[static_cast<size_t>(key.first)].model,
                               segments_[static_cast<size_t>(key.second)].model, options_.kl);
  distances_.emplace(key, d);
  return d;
}

const std::vector<int32_t>& PrimitiveTree::ChildrenOf(int32_t place) const {
  return place == kRoot ? top_level_ : nodes_[static_cast<size_t>(place)].children;
}

std::vector<int32_t>& PrimitiveTree::MembersOf(int32_t place) {
  return place == kRoot ? root_members_ : nodes_[static_cast<size_t>(place)].members;
}

void PrimitiveTree::Descendants(int32_t node, std::vector<int32_t>& segments) const {
  const TreeNode& n = nodes_[static_cast<size_t>(node)];
  segments.insert(segments.end(), n.members.begin(), n.members.end());
  for (const int32_t c : n.children) Descendants(c, segments);
}

PrimitiveModel PrimitiveTree::TrainNode(int32_t node) const {
  const TreeNode& n = nodes_[static_cast<size_t>(node)];
  std::vector<FrameMatrix> data;
  if (n.merged) {
    // Seed 004 section V-A: the generalized outputs of the source nodes.
    for (const int32_t c : n.children)
      data.push_back(nodes_[static_cast<size_t>(c)].model.generalized);
  } else {
    // The members' generated outputs: sequences drawn from their HMMs, so the
    // node keeps the members' spread (a GMR mean alone has none, and the
    // node's variances would fall to the floor). Seeds from segment ids.
    std::vector<int32_t> segments;
    Descendants(node, segments);
    std::sort(segments.begin(), segments.end());
    const size_t keep = static_cast<size_t>(options_.max_training_segments);
    if (segments.size() > keep) segments.erase(segments.begin(), segments.end() - keep);
    for (const int32_t s : segments) {
      const PrimitiveModel& m = segments_[static_cast<size_t>(s)].model;
      const int64_t length = std::max<int64_t>(1, std::llround(m.duration));
      for (int k = 0; k < options_.samples_per_member; ++k) {
        const int restart = s * options_.samples_per_member + k;
        data.push_back(
            models::Sample(m.hmm, length, train::RestartSeed(options_.encode.seed, restart))
                .frames);
      }
    }
  }
  std::vector<ConstFramesView> views;
  for (const auto& x : data) views.push_back(View(x));
  return EncodePrimitive(views, options_.encode);
}

void PrimitiveTree::Retrain(int32_t node) {
  for (int32_t n = node; n != kRoot; n = nodes_[static_cast<size_t>(n)].parent) {
    nodes_[static_cast<size_t>(n)].model = TrainNode(n);
  }
}

void PrimitiveTree::RebuildGraph() {
  graph_ = PrimitiveGraph();
  for (size_t s = 1; s < segments_.size(); ++s) {
    const int32_t a = segments_[s - 1].node, b = segments_[s].node;
    // A new demonstration cuts the chain: its first segment follows nothing.
    if (a != kRoot && b != kRoot && !segments_[s].starts_stream) graph_.Observe(a, b);
  }
}

double PrimitiveTree::NodeDistance(const PrimitiveModel& model, int32_t node) const {
  const TreeNode& n = nodes_[static_cast<size_t>(node)];
  if (!n.merged) return SymmetricKl(model, n.model, options_.kl);
  // A merged node is as close as its closest source: its own model spans
  // primitives that may be far apart (section V-A merges by meaning).
  double best = std::numeric_limits<double>::infinity();
  for (const int32_t c : n.children) best = std::min(best, NodeDistance(model, c));
  return best;
}

int32_t PrimitiveTree::Closest(const PrimitiveModel& model) const {
  int32_t place = kRoot;
  for (;;) {
    const auto& children = ChildrenOf(place);
    int32_t best = kRoot;
    double best_distance = 0;
    for (const int32_t c : children) {
      const double d = NodeDistance(model, c);
      if (best == kRoot || d < best_distance) {
        best = c;
        best_distance = d;
      }
    }
    if (best == kRoot || !(best_distance < Threshold(place))) return place;
    place = best;
  }
}

int32_t PrimitiveTree::Insert(ConstFramesView segment, bool starts_stream) {
  if (segment.rows() < 1 || segment.cols() < 1) {
    throw InvalidArgument(
        fmt::format("segment: expected at least one frame of at least one value, found {} x {}",
                    segment.rows(), segment.cols()));
  }
  if (!segments_.empty() && segment.cols() != segments_.front().frames.cols()) {
    throw InvalidArgument(
        fmt::format("segment: expected {} values per frame (as segment 0), found {}",
                    segments_.front().frames.cols(), segment.cols()));
  }
  if (!segment.allFinite()) {
    throw InvalidArgument("segment: expected finite values, found a NaN or infinity");
  }
  const auto id = static_cast<int32_t>(segments_.size());
  segments_.push_back({.frames = FrameMatrix(segment),
                       .model = EncodePrimitive(std::span(&segment, 1), options_.encode),
                       .node = kRoot,
                       .starts_stream = starts_stream && id > 0});
  // The relative threshold counts the new segment's distances too, so the
  // same segments in the same order give the same thresholds (batch run).
  UpdateReference();
  const int32_t place = Closest(segments_.back().model);
  segments_.back().node = place;
  std::vector<int32_t>& members = MembersOf(place);
  members.push_back(id);

  // A child group: the new segment and the members within the threshold of
  // it and of each other, nearest first (a greedy clique). Every earlier
  // pair was already below the threshold or not, so a new group must hold
  // the new segment: checking it alone keeps the tree equal to a batch run.
  const double threshold = Threshold(place);
  std::vector<std::pair<double, int32_t>> near;
  for (const int32_t m : members) {
    if (m == id) continue;
    const double d = SegmentDistance(id, m);
    if (d < threshold) near.emplace_back(d, m);
  }
  std::sort(near.begin(), near.end());
  std::vector<int32_t> group{id};
  for (const auto& candidate : near) {
    // Not a structured binding: clang 14 cannot capture one in the lambda.
    const int32_t m = candidate.second;
    const bool close_to_all = std::all_of(group.begin(), group.end(), [&](int32_t g) {
      return g == id || SegmentDistance(g, m) < threshold;
    });
    if (close_to_all) group.push_back(m);
  }
  if (static_cast<int>(group.size()) < options_.min_members) {
    if (place != kRoot) Retrain(place);
    if (place != kRoot) UpdateNodeReferences(place);
    if (id > 0 && place != kRoot && !segments_.back().starts_stream &&
        segments_[static_cast<size_t>(id - 1)].node != kRoot) {
      graph_.Observe(segments_[static_cast<size_t>(id - 1)].node, place);
    }
    return place;
  }
  std::sort(group.begin(), group.end());
  const auto node = static_cast<int32_t>(nodes_.size());
  std::erase_if(members,
                [&](int32_t m) { return std::binary_search(group.begin(), group.end(), m); });
  for (const int32_t m : group) segments_[static_cast<size_t>(m)].node = node;
  TreeNode n{.id = node,
             .parent = place,
             .members = group,
             .model = segments_[static_cast<size_t>(id)].model};
  nodes_.push_back(std::move(n));
  (place == kRoot ? top_level_ : nodes_[static_cast<size_t>(place)].children).push_back(node);
  Retrain(node);
  UpdateNodeReferences(node);
  RebuildGraph();
  return node;
}

int32_t PrimitiveTree::NodeOf(int32_t segment) const {
  if (segment < 0 || segment >= num_segments()) {
    throw InvalidArgument(
        fmt::format("segment: expected an id in [0, {}), found {}", num_segments(), segment));
  }
  return segments_[static_cast<size_t>(segment)].node;
}

const PrimitiveModel& PrimitiveTree::SegmentModel(int32_t segment) const {
  NodeOf(segment);  // the range check
  return segments_[static_cast<size_t>(segment)].model;
}

int32_t PrimitiveTree::TopLevel(int32_t node) const {
  if (node < 0 || node >= static_cast<int32_t>(nodes_.size())) {
    throw InvalidArgument(
        fmt::format("node: expected an id in [0, {}), found {}", nodes_.size(), node));
  }
  while (nodes_[static_cast<size_t>(node)].parent != kRoot) {
    node = nodes_[static_cast<size_t>(node)].parent;
  }
  return node;
}

void PrimitiveTree::Label(int32_t node, std::string text) {
  TopLevel(node);  // the range check
  nodes_[static_cast<size_t>(node)].label = std::move(text);
}

int32_t PrimitiveTree::Merge(std::span<const int32_t> sources, std::string label) {
  if (sources.size() < 2) {
    throw InvalidArgument(
        fmt::format("nodes: expected at least 2 nodes to merge, found {}", sources.size()));
  }
  const auto count = static_cast<int32_t>(nodes_.size());
  for (size_t k = 0; k < sources.size(); ++k) {
    const int32_t s = sources[k];
    if (s < 0 || s >= count) {
      throw InvalidArgument(
          fmt::format("nodes[{}]: expected a node id in [0, {}), found {}", k, count, s));
    }
    if (std::find(sources.begin(), sources.begin() + static_cast<std::ptrdiff_t>(k), s) !=
        sources.begin() + static_cast<std::ptrdiff_t>(k)) {
      throw InvalidArgument(fmt::format("nodes[{}]: node {} is given twice", k, s));
    }
    const int32_t parent = nodes_[static_cast<size_t>(s)].parent;
    const int32_t first = nodes_[static_cast<size_t>(sources[0])].parent;
    if (parent != first) {
      throw InvalidArgument(
          fmt::format("nodes[{}]: expected a sibling of node {} (parent {}), found parent {}", k,
                      sources[0], first, parent));
    }
  }
  const int32_t parent = nodes_[static_cast<size_t>(sources[0])].parent;
  std::vector<int32_t> children(sources.begin(), sources.end());
  std::sort(children.begin(), children.end());
  TreeNode merged{.id = count,
                  .parent = parent,
                  .children = children,
                  .model = nodes_[static_cast<size_t>(children[0])].model,
                  .label = std::move(label),
                  .merged = true};
  nodes_.push_back(std::move(merged));
  std::vector<int32_t>& siblings =
      parent == kRoot ? top_level_ : nodes_[static_cast<size_t>(parent)].children;
  std::erase_if(siblings,
                [&](int32_t c) { return std::binary_search(children.begin(), children.end(), c); });
  siblings.push_back(count);
  for (const int32_t c : children) nodes_[static_cast<size_t>(c)].parent = count;
  node_references_.resize(nodes_.size(), 0.0);  // a merged node reads its parent's
  Retrain(count);
  return count;
}

PrimitiveTree BuildTree(std::span<const ConstFramesView> segments, const TreeOptions& options,
                        std::span<const int32_t> stream_starts) {
  std::vector<char> starts(segments.size(), 0);
  for (size_t k = 0; k < stream_starts.size(); ++k) {
    const int32_t s = stream_starts[k];
    if (s < 0 || static_cast<size_t>(s) >= segments.size()) {
      throw InvalidArgument(fmt::format(
          "stream_starts[{}]: expected a segment id in [0, {}), found {}", k, segments.size(), s));
    }
    starts[static_cast<size_t>(s)] = 1;
  }
  PrimitiveTree tree(options);
  for (size_t s = 0; s < segments.size(); ++s) tree.Insert(segments[s], starts[s] != 0);
  return tree;
}

QueryKind ChooseQuery(double p_next, double epsilon) {
  if (!(p_next >= 0 && p_next <= 1)) {
    throw InvalidArgument(
        fmt::format("p_next: expected a probability in [0, 1], found {}", p_next));
  }
  if (!(epsilon >= 0 && epsilon < 1)) {
    throw InvalidArgument(fmt::format("epsilon: expected a value in [0, 1), found {}", epsilon));
  }
  if (p_next == 1.0) return QueryKind::kNone;
  return p_next > epsilon ? QueryKind::kReconfirm : QueryKind::kNeutral;
}

}  // namespace apprentice::assist
