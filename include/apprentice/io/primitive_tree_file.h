// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The model file of kind "primitive-tree" (docs/formats.md, schema
/// docs/schemas/model-primitive-tree.schema.json): seed 004's online learner
/// as `apprentice assist learn` leaves it -- the learner options needed to
/// reuse it, the channels it learned on, every node of the primitive tree
/// with its PrimitiveModel, every segment's encoding (so learning can go on
/// after a reload) and the graph's transition counts. The reader checks every
/// value (shapes, finite numbers, stochastic rows, positive variances,
/// positive definite joint covariances, references between nodes and
/// segments in range and acyclic) and fails at the JSON Pointer.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/assist/online_learner.h"
#include "apprentice/assist/primitive_tree.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/json.h"
#include "apprentice/io/model_file.h"

namespace apprentice::io {

/// The newest "primitive-tree" model-file version this build writes and reads.
inline constexpr int kPrimitiveTreeModelVersion = 1;

/// What a "primitive-tree" file holds besides its envelope.
struct PrimitiveTreeModel {
  /// The channels of the dataset the learner saw, in frame order (one per
  /// value of LearnerOptions::scale).
  std::vector<std::string> channels;
  /// The frame rate the learner saw, Hz (0: the dataset's own rate).
  double rate = 0;
  /// options.tree is the tree's options.
  assist::LearnerOptions options;
  std::vector<assist::TreeNode> nodes;
  std::vector<assist::PrimitiveTree::SegmentRecord> segments;
  assist::PrimitiveGraph graph;
};

/// The model of a learner's state.
PrimitiveTreeModel PrimitiveTreeModelOf(const assist::OnlineLearner& learner,
                                        std::vector<std::string> channels, double rate);

/// The file's JSON. @throws InvalidArgument for a non-finite value.
Json PrimitiveTreeModelToJson(const PrimitiveTreeModel& model, const Provenance& provenance);

struct PrimitiveTreeModelFile {
  ModelHeader header;
  PrimitiveTreeModel model;
};

/// Parses and validates a model file's text.
/// @throws InputError naming file and JSON Pointer (`tree.json:/nodes/3/parent: ...`).
PrimitiveTreeModelFile ParsePrimitiveTreeModel(std::string_view text, std::string file);
PrimitiveTreeModelFile ReadPrimitiveTreeModel(const std::string& path);
/// Writes atomically.
void WritePrimitiveTreeModel(const std::string& path, const PrimitiveTreeModel& model,
                             const Provenance& provenance);

/// A learner holding the file's tree and graph; `learn` sets
/// LearnerOptions::learn (false: the tree stays as in the file).
std::unique_ptr<assist::OnlineLearner> MakeLearner(const PrimitiveTreeModel& model, bool learn);

/// What `apprentice model check --json` says of a valid file: file, kind,
/// version, channels, rate, states, nodes (id, parent, label, members,
/// merged, duration), segments, top_level, graph_edges, provenance.
Json PrimitiveTreeModelDescription(const std::string& path, const PrimitiveTreeModelFile& file);

}  // namespace apprentice::io
