// SPDX-License-Identifier: Apache-2.0
// Seed 001 section 5.3's experiment on the built-in demonstrator's screwdriver
// processes (docs/recognition.md section 6): operations = primitives, processes =
// actions; the held-out process G-SL-SS-P uses only operations that occur in
// other processes. It lives in bench/ because it needs the demonstrator and
// pbd modules, which the recognition module does not depend on. The frame
// classifier is classify::Svm (`svm`) or a stand-in that corrupts the truth in
// runs (recognition::CorruptLabels).
//
//   new_action_demo fixed|free MEAN_RUN HIT [svm]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/classify/svm.h"
#include "apprentice/demonstrator/generator.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/recognition/new_action.h"

using namespace apprentice;

namespace {

std::string PathName(const std::vector<int32_t>& path, const std::vector<std::string>& names) {
  std::string s;
  for (const int32_t p : path) s += (s.empty() ? "" : "-") + names[static_cast<size_t>(p)];
  return s;
}

void PrintConfusion(const char* title, const Eigen::MatrixXi& m,
                    const std::vector<std::string>& names) {
  fmt::print("\n{} (rows = truth, columns = recognised, % of row; n per row)\n\n| |", title);
  for (const auto& n : names) fmt::print(" {} |", n);
  fmt::print(" n |\n|---|");
  for (size_t i = 0; i <= names.size(); ++i) fmt::print("---|");
  fmt::print("\n");
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const int total = m.row(i).sum();
    fmt::print("| {} |", names[static_cast<size_t>(i)]);
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const double pct = total > 0 ? 100.0 * m(i, j) / total : 0.0;
      if (i == j) {
        fmt::print(" **{:.1f}** |", pct);
      } else {
        fmt::print(" {:.1f} |", pct);
      }
    }
    fmt::print(" {} |\n", total);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool free_ends = argc > 1 && std::string(argv[1]) == "free";
  const bool use_svm = argc > 4 && std::string(argv[4]) == "svm";
  const double mean_run = argc > 2 ? std::stod(argv[2]) : 10.0;
  const double hit = argc > 3 ? std::stod(argv[3]) : 0.7;
  const auto t0 = std::chrono::steady_clock::now();
  const demonstrator::DemonstratorConfig config = demonstrator::DefaultConfig();
  const pbd::Catalogue& catalogue = pbd::DefaultCatalogue();
  const pbd::ObjectSpec* object = nullptr;
  for (const auto& o : catalogue.objects) {
    if (o.name == "screwdriver") object = &o;
  }
  // 8 processes x 4 subjects x 2 configurations x 5 repetitions: every
  // subject performs every process 10 times.
  const auto recordings = demonstrator::GenerateProcesses(config, catalogue, *object,
                                                          {.processes_per_object = 320, .seed = 1});
  const auto t1 = std::chrono::steady_clock::now();

  std::vector<std::string> primitives;
  std::map<std::string, int32_t> primitive_id;
  for (const auto& op : object->operations) {
    primitive_id[op.code] = static_cast<int32_t>(primitives.size());
    primitives.push_back(op.code);
  }
  std::vector<std::string> actions;
  std::vector<std::vector<int32_t>> paths;
  std::map<std::string, int32_t> action_id;
  for (const auto& proc : object->processes) {
    std::vector<int32_t> path;
    std::string name;
    for (const auto& code : proc) {
      path.push_back(primitive_id.at(code));
      name += (name.empty() ? "" : "-") + code;
    }
    action_id[name] = static_cast<int32_t>(actions.size());
    actions.push_back(name);
    paths.push_back(path);
  }
  const int32_t new_action = action_id.at("G-SL-SS-P");
  // The stand-in classifier: right with probability `hit`, otherwise any
  // other operation evenly, one draw per run of mean `mean_run` frames.
  const auto k = static_cast<Eigen::Index>(primitives.size());
  Eigen::MatrixXd standin =
      Eigen::MatrixXd::Constant(k, k, (1.0 - hit) / static_cast<double>(k - 1));
  standin.diagonal().setConstant(hit);

  std::vector<recognition::ActionDemonstration> demos;
  int64_t frames = 0;
  for (size_t r = 0; r < recordings.size(); ++r) {
    const auto& rec = recordings[r];
    const TimeSeries& ts = rec.demonstration.primary_stream();
    recognition::ActionDemonstration d;
    d.action = action_id.at(rec.demonstration.metadata.at("process"));
    d.subject = std::stoi(rec.demonstration.metadata.at("subject").substr(1));
    // Per-frame truth from the TruthSegments; the rests before the first and
    // after the last operation (no operation) are cropped.
    for (int64_t t = 0; t < ts.num_frames(); ++t) {
      const double time = ts.Time(t);
      for (const auto& seg : rec.truth) {
        if (time >= seg.start_s && time < seg.end_s) {
          d.truth.push_back(primitive_id.at(seg.operation));
          break;
        }
      }
    }
    d.outputs = recognition::CorruptLabels(d.truth, standin, mean_run, 1000 + r);
    frames += static_cast<int64_t>(d.truth.size());
    demos.push_back(std::move(d));
  }
  if (use_svm) {
    // Per-frame features: glove (bend, pressure, quaternion) and tracker
    // position, NaN carried forward (dropped frames), plus the position's
    // frame-to-frame velocity; z-scored over all frames (unsupervised).
    std::vector<FrameMatrix> features(recordings.size());
    for (size_t r = 0; r < recordings.size(); ++r) {
      const auto& demo = recordings[r].demonstration;
      const TimeSeries& glove = demo.primary_stream();
      const TimeSeries* tracker = nullptr;
      for (const auto& [name, ts] : demo.streams) {
        if (name == "tracker") tracker = &ts;
      }
      const Eigen::Index dg = glove.num_channels(), dt = tracker->num_channels();
      FrameMatrix f =
          FrameMatrix::Zero(static_cast<Eigen::Index>(demos[r].truth.size()), dg + 2 * dt);
      Eigen::RowVectorXd last = Eigen::RowVectorXd::Zero(dg + dt);
      Eigen::RowVectorXd prev_pos = Eigen::RowVectorXd::Zero(dt);
      Eigen::Index row = 0;
      for (int64_t t = 0; t < glove.num_frames(); ++t) {
        Eigen::RowVectorXd x(dg + dt);
        x << glove.frames().row(t),
            tracker->frames().row(std::min<int64_t>(t, tracker->num_frames() - 1));
        for (Eigen::Index c = 0; c < x.size(); ++c) {
          if (std::isnan(x(c))) x(c) = last(c);
        }
        const Eigen::RowVectorXd pos = x.tail(dt);
        const Eigen::RowVectorXd vel =
            t == 0 ? Eigen::RowVectorXd::Zero(dt) : Eigen::RowVectorXd(pos - prev_pos);
        last = x;
        prev_pos = pos;
        const double time = glove.Time(t);
        bool active = false;
        for (const auto& seg : recordings[r].truth)
          active = active || (time >= seg.start_s && time < seg.end_s);
        if (!active) continue;
        f.row(row).head(dg + dt) = x;
        f.row(row).tail(dt) = vel;
        ++row;
      }
      features[r] = f;
    }
    const Eigen::Index d = features[0].cols();
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(d), sq = Eigen::RowVectorXd::Zero(d);
    double n = 0;
    for (const auto& f : features) {
      mean += f.colwise().sum();
      sq += f.array().square().matrix().colwise().sum();
      n += static_cast<double>(f.rows());
    }
    mean /= n;
    Eigen::RowVectorXd sd = (sq / n - mean.array().square().matrix()).cwiseSqrt();
    for (Eigen::Index c = 0; c < d; ++c)
      if (!(sd(c) > 1e-12)) sd(c) = 1.0;
    for (auto& f : features) f = ((f.rowwise() - mean).array().rowwise() / sd.array()).matrix();
    // Leave-one-subject-out SVM, trained on the known actions only (every
    // 6th frame), C = 10, gamma = 1 / D on z-scored features.
    for (int32_t s = 1; s <= 4; ++s) {
      classify::SvmTrainingSet set;
      std::vector<Eigen::RowVectorXd> rows;
      for (size_t r = 0; r < demos.size(); ++r) {
        if (demos[r].subject == s || demos[r].action == new_action) continue;
        for (size_t t = 0; t < demos[r].truth.size(); t += 6) {
          rows.push_back(features[r].row(static_cast<Eigen::Index>(t)));
          set.labels.push_back(demos[r].truth[t]);
          set.groups.push_back(demos[r].subject);
        }
      }
      set.features.resize(static_cast<Eigen::Index>(rows.size()), d);
      for (size_t i = 0; i < rows.size(); ++i)
        set.features.row(static_cast<Eigen::Index>(i)) = rows[i];
      set.num_classes = static_cast<int32_t>(k);
      const classify::Svm svm =
          classify::TrainSvm(set, {.c = 10.0, .gamma = 1.0 / static_cast<double>(d)});
      for (size_t r = 0; r < demos.size(); ++r) {
        if (demos[r].subject != s) continue;
        const Eigen::VectorXi p =
            svm.Predict(ConstFramesView(features[r].data(), features[r].rows(), d));
        demos[r].outputs.assign(p.data(), p.data() + p.size());
      }
    }
  }
  recognition::NewActionExperimentOptions options{.new_action = new_action};
  if (!free_ends) {
    options.search.first = primitive_id.at("G");
    options.search.last = primitive_id.at("P");
  }
  const auto result =
      recognition::RunNewActionExperiment(primitives, actions, paths, demos, options);
  const auto t2 = std::chrono::steady_clock::now();

  fmt::print(
      "screwdriver: {} processes, {} active frames, held out {}; classifier: {}; search {}\n",
      demos.size(), frames, actions[static_cast<size_t>(new_action)],
      use_svm ? std::string("RBF SVM, leave-one-subject-out, C = 10, gamma = 1/D, every 6th frame")
              : fmt::format("stand-in, hit {}, mean run {} frames", hit, mean_run),
      free_ends ? "free (all 3- and 4-state paths)" : "first = G, last = P");
  fmt::print("\nPrimitive confusion of the classifier (known actions, %):\n\n| |");
  for (const auto& n : primitives) fmt::print(" {} |", n);
  fmt::print("\n|---|");
  for (size_t i = 0; i < primitives.size(); ++i) fmt::print("---|");
  fmt::print("\n");
  for (Eigen::Index i = 0; i < k; ++i) {
    fmt::print("| {} |", primitives[static_cast<size_t>(i)]);
    for (Eigen::Index j = 0; j < k; ++j)
      fmt::print(" {:.1f} |", 100 * result.primitive_confusion(i, j));
    fmt::print("\n");
  }
  PrintConfusion("Before the new action exists", result.before, actions);
  fmt::print(
      "\nStructure search on all {} demonstrations of {} (log10 p, Baum-Welch updates)\n\n"
      "| rank | path | log10 p | updates |\n|---|---|---|---|\n",
      result.before.row(new_action).sum(), actions[static_cast<size_t>(new_action)]);
  int rank = 1;
  for (const auto& c : result.search_all.ranked) {
    fmt::print("| {} | {} | {:.2f} | {} |\n", rank++, PathName(c.path, primitives),
               c.log10_likelihood, c.updates);
  }
  PrintConfusion("After embedding the best path of each fold", result.after, actions);
  fmt::print("\nBest path per fold:");
  for (size_t f = 0; f < result.fold_subjects.size(); ++f) {
    fmt::print(" s{}: {};", result.fold_subjects[f],
               PathName(result.fold_best_paths[f], primitives));
  }
  fmt::print("\n\nTime: generation {:.1f} s, experiment {:.1f} s\n",
             std::chrono::duration<double>(t1 - t0).count(),
             std::chrono::duration<double>(t2 - t1).count());
  return 0;
}
