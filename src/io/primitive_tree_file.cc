// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/primitive_tree_file.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <regex>
#include <utility>

#include <Eigen/Cholesky>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

namespace apprentice::io {
namespace {

// Frame dimensions and states a file may hold: far above seed 004's 12-D
// input and 15 states, low enough that a hostile size is refused at once
// (docs/formats.md, "primitive-tree").
constexpr int64_t kMaxDimensions = 1000;
constexpr int64_t kMaxStates = 1000;
// Rows and columns of a probability vector or matrix sum to 1 within this.
constexpr double kSumTolerance = 1e-6;

constexpr std::pair<std::string_view, assist::WindowPolicy> kPolicies[] = {
    {"halves", assist::WindowPolicy::kHalves},
    {"full", assist::WindowPolicy::kFull},
    {"current-and-next", assist::WindowPolicy::kCurrentAndNext}};
constexpr std::pair<std::string_view, assist::TwistSource> kTwists[] = {
    {"differenced", assist::TwistSource::kDifferenced}, {"direct", assist::TwistSource::kDirect}};

template <class E, size_t N>
std::string NameOf(const std::pair<std::string_view, E> (&table)[N], E value) {
  for (const auto& [name, v] : table) {
    if (v == value) return std::string(name);
  }
  return {};
}

template <class E, size_t N>
E ReadName(const JsonValue& v, const std::pair<std::string_view, E> (&table)[N]) {
  const std::string s = v.String();
  std::string names;
  for (const auto& [name, value] : table) {
    if (name == s) return value;
    names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", name);
  }
  v.Fail(fmt::format("expected one of {}, found {}", names, QuoteFound(s)));
}

uint64_t ReadSeed(const JsonValue& v) {
  if (v.raw().is_number_unsigned()) return v.raw().get<uint64_t>();
  return static_cast<uint64_t>(v.Int(0));
}

Json ModelToJson(const assist::PrimitiveModel& m) {
  const auto& e = m.hmm.emission();
  Json joint = Json::object();
  joint["priors"] = VectorToJson(m.joint.priors, "joint priors");
  Json means = Json::array(), covariances = Json::array();
  for (const auto& x : m.joint.means) means.push_back(VectorToJson(x, "joint mean"));
  for (const auto& x : m.joint.covariances) covariances.push_back(MatrixToJson(x, "joint cov"));
  joint["means"] = std::move(means);
  joint["covariances"] = std::move(covariances);
  return {{"hmm",
           {{"initial", VectorToJson(m.hmm.chain().initial(), "initial")},
            {"transitions", MatrixToJson(m.hmm.chain().transitions(), "transitions")},
            {"means", MatrixToJson(e.means(), "means")},
            {"variances", MatrixToJson(e.variances(), "variances")}}},
          {"joint", std::move(joint)},
          {"duration", FiniteNumber(m.duration, "duration")},
          {"generalized", MatrixToJson(m.generalized, "generalized")}};
}

// One PrimitiveModel of `dims` values per frame (dims < 0: any, the first
// model read fixes it).
assist::PrimitiveModel ReadModel(const JsonValue& v, Eigen::Index* dims) {
  v.CheckKeys({"hmm", "joint", "duration", "generalized"});
  const JsonValue h = v.At("hmm");
  h.CheckKeys({"initial", "transitions", "means", "variances"});
  const JsonValue means_v = h.At("means");
  const auto n = static_cast<Eigen::Index>(means_v.ArraySize());
  if (n < 1 || n > kMaxStates) {
    means_v.Fail(fmt::format("expected 1 to {} states (rows), found {}", kMaxStates, n));
  }
  if (*dims < 0) {
    const auto d = static_cast<Eigen::Index>(means_v.At(size_t{0}).ArraySize());
    if (d < 1 || d > kMaxDimensions) {
      means_v.At(size_t{0}).Fail(
          fmt::format("expected 1 to {} values per frame, found {}", kMaxDimensions, d));
    }
    *dims = d;
  }
  const Eigen::Index d = *dims;
  const Eigen::VectorXd initial = h.At("initial").ProbabilityVector(n, kSumTolerance);
  const JsonValue trans_v = h.At("transitions");
  const Eigen::MatrixXd transitions = trans_v.StochasticMatrix(n, n, kSumTolerance);
  // Left-to-right (seed 004 section III-B): no transition back.
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < i; ++j) {
      if (transitions(i, j) != 0) {
        trans_v.At(static_cast<size_t>(i))
            .At(static_cast<size_t>(j))
            .Fail(fmt::format("expected 0 (a left-to-right chain), found {}", transitions(i, j)));
      }
    }
  }
  Eigen::MatrixXd means = means_v.Matrix(n, d);
  Eigen::MatrixXd variances = h.At("variances").PositiveMatrix(n, d);

  assist::PrimitiveModel m{
      .hmm = models::Hmm<models::GaussianDiagEmission>(
          models::StateChain(initial, transitions),
          models::GaussianDiagEmission(std::move(means), std::move(variances)))};
  const JsonValue j = v.At("joint");
  j.CheckKeys({"priors", "means", "covariances"});
  const JsonValue priors_v = j.At("priors");
  m.joint.priors = priors_v.Vector(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    if (m.joint.priors(k) < 0) {
      priors_v.At(static_cast<size_t>(k))
          .Fail(fmt::format("expected a weight >= 0, found {}", m.joint.priors(k)));
    }
  }
  if (!(m.joint.priors.sum() > 0)) priors_v.Fail("expected weights of a positive sum, found 0");
  const JsonValue jm = j.At("means"), jc = j.At("covariances");
  jm.ArraySize(static_cast<size_t>(n));
  jc.ArraySize(static_cast<size_t>(n));
  for (size_t k = 0; k < static_cast<size_t>(n); ++k) {
    m.joint.means.push_back(jm.At(k).Vector(d + 1));
    Eigen::MatrixXd c = jc.At(k).Matrix(d + 1, d + 1);
    const double tol = 1e-9 * c.diagonal().cwiseAbs().maxCoeff();
    if (!((c - c.transpose()).cwiseAbs().maxCoeff() <= tol) ||
        Eigen::LLT<Eigen::MatrixXd>(c).info() != Eigen::Success) {
      jc.At(k).Fail("expected a symmetric positive definite covariance, found one that is not");
    }
    m.joint.covariances.push_back(std::move(c));
  }
  const JsonValue duration_v = v.At("duration");
  m.duration = duration_v.Number();
  if (!(m.duration >= 1)) {
    duration_v.Fail(fmt::format("expected a duration >= 1 frame, found {}", m.duration));
  }
  const JsonValue g = v.At("generalized");
  const size_t rows = g.ArraySize();
  if (rows < 1) g.Fail("expected at least one frame, found none");
  m.generalized = g.Matrix(static_cast<Eigen::Index>(rows), d);
  return m;
}

Json OptionsToJson(const assist::LearnerOptions& o) {
  const auto& s = o.segmentation;
  const auto& t = o.tree;
  const auto& p = o.predict;
  Json twist = Json::array();
  for (const Eigen::Index k : p.twist_dimensions) twist.push_back(k);
  return {{"scale", VectorToJson(o.scale, "scale")},
          {"segmentation",
           {{"expected_run_length", FiniteNumber(s.expected_run_length, "expected_run_length")},
            {"kappa0", FiniteNumber(s.kappa0, "kappa0")},
            {"alpha0", FiniteNumber(s.alpha0, "alpha0")},
            {"beta0", FiniteNumber(s.beta0, "beta0")},
            {"prune_below", FiniteNumber(s.prune_below, "prune_below")},
            {"max_run_length", s.max_run_length},
            {"min_segment_frames", s.min_segment_frames},
            {"confirm_probability", FiniteNumber(s.confirm_probability, "confirm_probability")},
            {"confirm_frames", s.confirm_frames}}},
          {"tree",
           {{"encode",
             {{"states", t.encode.states},
              {"iterations", t.encode.iterations},
              {"tolerance", FiniteNumber(t.encode.tolerance, "tolerance")},
              {"relative_variance_floor", FiniteNumber(t.encode.relative_variance_floor, "floor")},
              {"absolute_variance_floor", FiniteNumber(t.encode.absolute_variance_floor, "floor")},
              {"time_variance_floor", FiniteNumber(t.encode.time_variance_floor, "floor")},
              {"seed", t.encode.seed}}},
            {"kl", {{"samples", t.kl.samples}, {"length", t.kl.length}, {"seed", t.kl.seed}}},
            {"min_members", t.min_members},
            {"cutoff", FiniteNumber(t.cutoff, "cutoff")},
            {"depth_factor", FiniteNumber(t.depth_factor, "depth_factor")},
            {"samples_per_member", t.samples_per_member},
            {"max_training_segments", t.max_training_segments}}},
          {"window", {{"policy", NameOf(kPolicies, o.window.policy)}}},
          {"predict",
           {{"window", p.window},
            {"horizon", FiniteNumber(p.horizon, "horizon")},
            {"twist_dimensions", std::move(twist)},
            {"twist_source", NameOf(kTwists, p.twist_source)},
            {"velocity_frames", p.velocity_frames},
            {"min_velocity_factor", FiniteNumber(p.min_velocity_factor, "min_velocity_factor")},
            {"max_velocity_factor", FiniteNumber(p.max_velocity_factor, "max_velocity_factor")},
            {"min_twist", FiniteNumber(p.min_twist, "min_twist")}}},
          {"recognition_window", o.recognition_window},
          {"min_recognition_frames", o.min_recognition_frames},
          {"transition_pseudocount", FiniteNumber(o.transition_pseudocount, "pseudocount")},
          {"query_epsilon", FiniteNumber(o.query_epsilon, "query_epsilon")},
          {"max_segment_frames", o.max_segment_frames}};
}

int IntOf(const JsonValue& v, std::string_view key) {
  return static_cast<int>(v.At(key).Int(INT32_MIN, INT32_MAX));
}

// The ranges are checked by LearnerOptions::Validate and the constructors
// (ParsePrimitiveTreeModel reports them at /options); here the types.
assist::LearnerOptions ReadOptions(const JsonValue& v) {
  v.CheckKeys({"scale", "segmentation", "tree", "window", "predict", "recognition_window",
               "min_recognition_frames", "transition_pseudocount", "query_epsilon",
               "max_segment_frames", "channel_units"});
  assist::LearnerOptions o;
  const JsonValue scale = v.At("scale");
  const size_t d = scale.ArraySize();
  if (d < 1 || d > static_cast<size_t>(kMaxDimensions)) {
    scale.Fail(fmt::format("expected 1 to {} scales, found {}", kMaxDimensions, d));
  }
  o.scale = scale.Vector(static_cast<Eigen::Index>(d));
  const JsonValue s = v.At("segmentation");
  s.CheckKeys({"expected_run_length", "kappa0", "alpha0", "beta0", "prune_below", "max_run_length",
               "min_segment_frames", "confirm_probability", "confirm_frames"});
  o.segmentation.expected_run_length = s.At("expected_run_length").Number();
  o.segmentation.kappa0 = s.At("kappa0").Number();
  o.segmentation.alpha0 = s.At("alpha0").Number();
  o.segmentation.beta0 = s.At("beta0").Number();
  o.segmentation.prune_below = s.At("prune_below").Number();
  o.segmentation.max_run_length = s.At("max_run_length").Int();
  o.segmentation.min_segment_frames = s.At("min_segment_frames").Int();
  o.segmentation.confirm_probability = s.At("confirm_probability").Number();
  o.segmentation.confirm_frames = s.At("confirm_frames").Int();
  const JsonValue t = v.At("tree");
  t.CheckKeys({"encode", "kl", "min_members", "cutoff", "depth_factor", "samples_per_member",
               "max_training_segments", "relative_cutoff", "reference_segments"});
  const JsonValue e = t.At("encode");
  e.CheckKeys({"states", "iterations", "tolerance", "relative_variance_floor",
               "absolute_variance_floor", "time_variance_floor", "seed"});
  o.tree.encode.states = IntOf(e, "states");
  o.tree.encode.iterations = IntOf(e, "iterations");
  o.tree.encode.tolerance = e.At("tolerance").Number();
  o.tree.encode.relative_variance_floor = e.At("relative_variance_floor").Number();
  o.tree.encode.absolute_variance_floor = e.At("absolute_variance_floor").Number();
  o.tree.encode.time_variance_floor = e.At("time_variance_floor").Number();
  o.tree.encode.seed = ReadSeed(e.At("seed"));
  const JsonValue kl = t.At("kl");
  kl.CheckKeys({"samples", "length", "seed"});
  o.tree.kl.samples = IntOf(kl, "samples");
  o.tree.kl.length = kl.At("length").Int();
  o.tree.kl.seed = ReadSeed(kl.At("seed"));
  o.tree.min_members = IntOf(t, "min_members");
  o.tree.cutoff = t.At("cutoff").Number();
  o.tree.depth_factor = t.At("depth_factor").Number();
  o.tree.samples_per_member = IntOf(t, "samples_per_member");
  o.tree.max_training_segments = IntOf(t, "max_training_segments");
  // Optional: files written before the relative threshold used `cutoff`.
  const auto relative = t.Find("relative_cutoff");
  o.tree.relative_cutoff = relative ? relative->Number() : 0.0;
  if (const auto r = t.Find("reference_segments")) {
    o.tree.reference_segments = static_cast<int>(r->Int(INT32_MIN, INT32_MAX));
  }
  const JsonValue w = v.At("window");
  w.CheckKeys({"policy"});
  o.window.policy = ReadName(w.At("policy"), kPolicies);
  const JsonValue p = v.At("predict");
  p.CheckKeys({"window", "horizon", "twist_dimensions", "twist_source", "direct_twist_dimensions",
               "direct_twist_scale", "velocity_frames", "min_velocity_factor",
               "max_velocity_factor", "min_twist", "anchor"});
  o.predict.window = p.At("window").Int();
  o.predict.horizon = p.At("horizon").Number();
  const JsonValue twist = p.At("twist_dimensions");
  for (size_t k = 0; k < twist.ArraySize(); ++k) {
    o.predict.twist_dimensions.push_back(twist.At(k).Int(0, static_cast<int64_t>(d) - 1));
  }
  o.predict.twist_source = ReadName(p.At("twist_source"), kTwists);
  // Optional: files written before the mixed twist have neither key.
  if (const auto direct = p.Find("direct_twist_dimensions")) {
    for (size_t k = 0; k < direct->ArraySize(); ++k) {
      o.predict.direct_twist_dimensions.push_back(
          direct->At(k).Int(0, static_cast<int64_t>(d) - 1));
    }
  }
  if (const auto ds = p.Find("direct_twist_scale")) o.predict.direct_twist_scale = ds->Number();
  o.predict.velocity_frames = p.At("velocity_frames").Int();
  o.predict.min_velocity_factor = p.At("min_velocity_factor").Number();
  o.predict.max_velocity_factor = p.At("max_velocity_factor").Number();
  o.predict.min_twist = p.At("min_twist").Number();
  // Optional: files written before the anchor predicted by eq. 2 as written.
  const auto anchor = p.Find("anchor");
  o.predict.anchor =
      anchor ? ReadName(*anchor, assist::kPredictionAnchorNames) : assist::PredictionAnchor::kModel;
  o.recognition_window = v.At("recognition_window").Int();
  o.min_recognition_frames = v.At("min_recognition_frames").Int();
  o.transition_pseudocount = v.At("transition_pseudocount").Number();
  o.query_epsilon = v.At("query_epsilon").Number();
  o.max_segment_frames = v.At("max_segment_frames").Int();
  // Optional: files written before the channel units encoded in the frames'
  // own units; the tree of the file keeps encoding as it did.
  const auto units = v.Find("channel_units");
  o.channel_units = units.has_value() && units->Bool();
  if (o.channel_units) o.tree.encode.channel_scale = o.scale;
  return o;
}

// PrimitiveTree::Restore names a problem "nodes[3].members[0]: ...": the
// same place as a JSON Pointer ("/nodes/3/members/0").
[[noreturn]] void FailAtMember(const std::string& file, const std::string& message) {
  static const std::regex member(R"(^((?:nodes|segments)\[\d+\](?:\.\w+(?:\[\d+\])?)*): (.*)$)");
  std::smatch m;
  Location where{.file = file};
  if (std::regex_match(message, m, member)) {
    where.json_pointer =
        "/" + std::regex_replace(std::regex_replace(m[1].str(), std::regex(R"(\[(\d+)\])"), "/$1"),
                                 std::regex(R"(\.)"), "/");
    ThrowInputError(std::move(where), m[2].str());
  }
  where.json_pointer = "/";
  ThrowInputError(std::move(where), message);
}

}  // namespace

PrimitiveTreeModel PrimitiveTreeModelOf(const assist::OnlineLearner& learner,
                                        std::vector<std::string> channels, double rate) {
  PrimitiveTreeModel m{.channels = std::move(channels),
                       .rate = rate,
                       .options = learner.options(),
                       .nodes = learner.tree().nodes(),
                       .segments = learner.tree().Segments(),
                       .graph = learner.graph()};
  m.options.tree = learner.tree().options();
  return m;
}

Json PrimitiveTreeModelToJson(const PrimitiveTreeModel& model, const Provenance& provenance) {
  Json j = ModelEnvelope("primitive-tree", kPrimitiveTreeModelVersion, provenance);
  j["channels"] = model.channels;
  j["rate"] = FiniteNumber(model.rate, "rate");
  j["options"] = OptionsToJson(model.options);
  // The mixed twist is written only when set, so files of the all-differenced
  // twist stay as before (the golden file of version 1).
  const assist::PredictOptions& predict = model.options.predict;
  if (!predict.direct_twist_dimensions.empty() || predict.direct_twist_scale != 1.0) {
    Json direct = Json::array();
    for (const Eigen::Index k : predict.direct_twist_dimensions) direct.push_back(k);
    j["options"]["predict"]["direct_twist_dimensions"] = std::move(direct);
    j["options"]["predict"]["direct_twist_scale"] =
        FiniteNumber(predict.direct_twist_scale, "direct_twist_scale");
  }
  // Written only when not eq. 2's literal anchor: files written before the
  // option read as "model", the prediction they were made with.
  if (predict.anchor != assist::PredictionAnchor::kModel) {
    j["options"]["predict"]["anchor"] = std::string(assist::PredictionAnchorName(predict.anchor));
  }
  // Written only when set, as the twist above: older files read as false.
  if (model.options.channel_units) j["options"]["channel_units"] = true;
  const assist::TreeOptions& tree = model.options.tree;
  if (tree.relative_cutoff > 0) {
    j["options"]["tree"]["relative_cutoff"] = FiniteNumber(tree.relative_cutoff, "relative_cutoff");
    j["options"]["tree"]["reference_segments"] = tree.reference_segments;
  }
  Json nodes = Json::array();
  for (const auto& n : model.nodes) {
    nodes.push_back({{"id", n.id},
                     {"parent", n.parent},
                     {"children", n.children},
                     {"members", n.members},
                     {"label", n.label},
                     {"merged", n.merged},
                     {"model", ModelToJson(n.model)}});
  }
  j["nodes"] = std::move(nodes);
  Json segments = Json::array();
  for (const auto& s : model.segments) {
    Json segment = {{"node", s.node}, {"model", ModelToJson(s.model)}};
    // Written only when true, so that a one-demonstration tree's file is as
    // version 1 wrote it and version 1 files read unchanged.
    if (s.starts_stream) segment["starts_stream"] = true;
    segments.push_back(std::move(segment));
  }
  j["segments"] = std::move(segments);
  Json graph = Json::array();
  for (const auto& [edge, count] : model.graph.counts()) {
    graph.push_back({{"from", edge.first}, {"to", edge.second}, {"count", count}});
  }
  j["graph"] = std::move(graph);
  return j;
}

PrimitiveTreeModelFile ParsePrimitiveTreeModel(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  const JsonValue root = doc.root();
  PrimitiveTreeModelFile out;
  out.header = ReadModelHeader(root, "primitive-tree", kPrimitiveTreeModelVersion);
  root.CheckKeys({"format", "version", "kind", "provenance", "channels", "rate", "options", "nodes",
                  "segments", "graph"});
  PrimitiveTreeModel& m = out.model;
  m.options = ReadOptions(root.At("options"));
  const Eigen::Index dims = m.options.scale.size();
  const JsonValue channels = root.At("channels");
  channels.ArraySize(static_cast<size_t>(dims));
  for (size_t k = 0; k < static_cast<size_t>(dims); ++k)
    m.channels.push_back(channels.At(k).Name());
  const JsonValue rate = root.At("rate");
  m.rate = rate.Number();
  if (m.rate < 0)
    rate.Fail(fmt::format("expected a rate >= 0 Hz (0: the data's), found {}", m.rate));

  Eigen::Index d = dims;
  const JsonValue segments = root.At("segments");
  const size_t num_segments = segments.ArraySize();
  for (size_t s = 0; s < num_segments; ++s) {
    const JsonValue v = segments.At(s);
    v.CheckKeys({"node", "model", "starts_stream"});
    const std::optional<JsonValue> starts = v.Find("starts_stream");
    m.segments.push_back({.model = ReadModel(v.At("model"), &d),
                          .node = static_cast<int32_t>(v.At("node").Int(-1, INT32_MAX)),
                          .starts_stream = starts && starts->Bool()});
  }
  const JsonValue nodes = root.At("nodes");
  const size_t num_nodes = nodes.ArraySize();
  const auto ids = [](const JsonValue& a, int64_t lo, int64_t hi) {
    std::vector<int32_t> list;
    for (size_t k = 0; k < a.ArraySize(); ++k)
      list.push_back(static_cast<int32_t>(a.At(k).Int(lo, hi)));
    return list;
  };
  const auto last_node = static_cast<int64_t>(num_nodes) - 1;
  for (size_t i = 0; i < num_nodes; ++i) {
    const JsonValue v = nodes.At(i);
    v.CheckKeys({"id", "parent", "children", "members", "label", "merged", "model"});
    assist::TreeNode n{.id = static_cast<int32_t>(
                           v.At("id").Int(static_cast<int64_t>(i), static_cast<int64_t>(i))),
                       .parent = static_cast<int32_t>(v.At("parent").Int(-1, last_node)),
                       .children = ids(v.At("children"), 0, last_node),
                       .members = ids(v.At("members"), 0, static_cast<int64_t>(num_segments) - 1),
                       .model = ReadModel(v.At("model"), &d),
                       .label = v.At("label").String(),
                       .merged = v.At("merged").Bool()};
    m.nodes.push_back(std::move(n));
  }
  const JsonValue graph = root.At("graph");
  std::map<std::pair<int32_t, int32_t>, int64_t> counts;
  for (size_t k = 0; k < graph.ArraySize(); ++k) {
    const JsonValue e = graph.At(k);
    e.CheckKeys({"from", "to", "count"});
    const auto from = static_cast<int32_t>(e.At("from").Int(0, last_node));
    const auto to = static_cast<int32_t>(e.At("to").Int(0, last_node));
    if (!counts.emplace(std::pair{from, to}, e.At("count").Int(1)).second) {
      e.Fail(fmt::format("edge ({}, {}) appears twice", from, to));
    }
  }
  m.graph = assist::PrimitiveGraph::FromCounts(counts);
  // The cross-references (parents, children, members, cycles) and the
  // options' ranges: the library's own checks, located.
  try {
    MakeLearner(m, false);
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    if (what.rfind("nodes[", 0) == 0 || what.rfind("segments[", 0) == 0)
      FailAtMember(doc.file(), what);
    root.At("options").Fail(what);
  }
  return out;
}

PrimitiveTreeModelFile ReadPrimitiveTreeModel(const std::string& path) {
  return ParsePrimitiveTreeModel(ReadInputFile(path, JsonReadLimits()), path);
}

void WritePrimitiveTreeModel(const std::string& path, const PrimitiveTreeModel& model,
                             const Provenance& provenance) {
  WriteJsonFile(path, PrimitiveTreeModelToJson(model, provenance));
}

std::unique_ptr<assist::OnlineLearner> MakeLearner(const PrimitiveTreeModel& model, bool learn) {
  assist::LearnerOptions options = model.options;
  options.learn = learn;
  return std::make_unique<assist::OnlineLearner>(
      std::move(options),
      assist::PrimitiveTree::Restore(model.options.tree, model.nodes, model.segments, model.graph));
}

Json PrimitiveTreeModelDescription(const std::string& path, const PrimitiveTreeModelFile& file) {
  const PrimitiveTreeModel& m = file.model;
  Json j;
  j["file"] = path;
  j["kind"] = file.header.kind;
  j["version"] = file.header.version;
  j["channels"] = m.channels;
  j["rate"] = m.rate;
  j["states"] = m.options.tree.encode.states;
  Json nodes = Json::array(), top = Json::array();
  for (const auto& n : m.nodes) {
    nodes.push_back({{"id", n.id},
                     {"parent", n.parent},
                     {"label", n.label},
                     {"members", n.members.size()},
                     {"merged", n.merged},
                     {"duration", n.model.duration}});
    if (n.parent < 0) top.push_back(n.id);
  }
  j["nodes"] = std::move(nodes);
  j["top_level"] = std::move(top);
  j["segments"] = m.segments.size();
  j["graph_edges"] = m.graph.counts().size();
  j["provenance"] = ProvenanceToJson(file.header.provenance);
  return j;
}

}  // namespace apprentice::io
