// SPDX-License-Identifier: Apache-2.0
// `apprentice dataset init|check|cut|import|generate`.

#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/cut.h"
#include "apprentice/core/error.h"
#include "apprentice/demonstrator/seed000.h"
#include "apprentice/demonstrator/seed002.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/importers.h"
#include "apprentice/io/rosbag.h"
#include "context.h"
#include "hmm_options.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

std::string Seconds(double s) { return fmt::format("{:.2f}", s); }

void PrintSummary(const DatasetSummary& s) {
  fmt::print("dataset {}: {} demonstrations, {} subjects, {} frames, {} s",
             s.name.empty() ? "(unnamed)" : s.name, s.demonstrations, s.subjects, s.frames,
             Seconds(s.duration_s));
  fmt::print("{}\n",
             s.missing_values > 0 ? fmt::format(", {} missing values", s.missing_values) : "");
  for (const auto& def : s.streams) {
    std::string names;
    for (const auto& c : def.channels) names += (names.empty() ? "" : ", ") + c.name;
    fmt::print("stream {}: {} channels ({}){}\n", def.name, def.channels.size(), names,
               def.rate_hz ? fmt::format(", {} Hz", *def.rate_hz) : ", timestamped");
  }
  for (const auto& level : s.levels) {
    fmt::print("\nlevel {}:\n", level.level);
    std::vector<std::vector<std::string>> rows;
    for (const auto& l : level.labels) {
      rows.push_back({l.label, fmt::format("{}", l.segments), fmt::format("{}", l.frames),
                      Seconds(l.seconds)});
    }
    rows.push_back({"(unlabelled)", "", fmt::format("{}", level.unlabelled_frames), ""});
    fmt::print("{}", FormatTable({"label", "segments", "frames", "seconds"}, rows));
  }
}

// Refuses a non-empty DIR before the (possibly long) import; SaveDatasetFolder
// checks again when it renames.
void CheckOutputFolder(const std::string& dir, bool force) {
  std::error_code ec;
  if (force || !std::filesystem::exists(dir, ec)) return;
  if (std::filesystem::is_directory(dir, ec) && std::filesystem::is_empty(dir, ec)) return;
  throw InvalidArgument(
      fmt::format("{} exists and is not an empty folder; pass --force to replace it", dir));
}

void WriteImported(const Context& context, const Dataset& d, const std::string& out, bool force,
                   const std::string& extra) {
  io::SaveDatasetFolder(d, out, {.overwrite = force});
  if (context.quiet) return;
  int64_t frames = 0;
  for (const auto& demo : d.demonstrations()) frames += demo.primary_stream().num_frames();
  fmt::print("wrote {}: dataset {}, {} demonstrations{}, {} frames, {} channels\n", out, d.name(),
             d.size(), extra, frames, d.streams().front().channels.size());
}

void AddCutCommand(CLI::App* dataset, Context& context) {
  struct CutArgs {
    std::string data, out;
    CutOptions options;
    bool force = false;
  };
  auto c = std::make_shared<CutArgs>();
  c->options.level = "gesture";
  CLI::App* cut = dataset->add_subcommand(
      "cut", "Cut every demonstration into one demonstration per labelled segment");
  cut->footer(
      R"(One demonstration per maximal run of one label of --level (unlabelled frames are
gaps), for methods that learn from isolated demonstrations with a class (imitate, eval
--method hmm-class): id <source id>_<NNN> (NNN = the segment's position in its source),
subject, trial and metadata of the source, metadata --label-key = the label, source = the
source id, source_begin and source_end = the primary-stream frames [begin, end). The
primary stream is cut at those frames, every other stream by time (its frames recorded
during the segment), every label level with the primary stream. A segment in which some
stream holds fewer than --min-frames frames is skipped (the summary counts them). OUT is
written atomically; an existing non-empty OUT is refused unless --force.

Examples:
  apprentice dataset cut kt --level gesture --out kt-gestures
  apprentice dataset cut kt --out kt-gestures --min-frames 10 --force)");
  cut->add_option("DATASET", c->data, "Dataset folder (with dataset.json)")->required();
  cut->add_option("--level", c->options.level, "Label level whose segments are cut out")
      ->capture_default_str();
  cut->add_option("--out", c->out, "Dataset folder to write (new or empty)")->required();
  cut->add_option("--min-frames", c->options.min_frames,
                  "Skip a segment in which a stream holds fewer frames")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000000}))
      ->capture_default_str();
  cut->add_option("--label-key", c->options.label_key,
                  "Metadata key that receives each segment's label")
      ->capture_default_str();
  cut->add_flag("--force", c->force, "Replace an existing non-empty OUT");
  cut->callback([&context, c] {
    RefuseInputsAsOutputs({{"--out", c->out, true}}, InputFiles(c->data));
    CheckOutputFolder(c->out, c->force);
    const Dataset source = io::LoadDataset(c->data, {.reporter = context.reporter});
    source.vocabulary(c->options.level);  // an unknown level is a usage error
    const CutResult r =
        AsModelInput((std::filesystem::path(c->data) / io::kDatasetIndexFile).string(),
                     [&] { return CutDataset(source, c->options); });
    WriteImported(context, r.dataset, c->out, c->force,
                  fmt::format(" ({} segments of level {}, {} skipped with fewer than {} frames{})",
                              r.segments, c->options.level, r.too_short, c->options.min_frames,
                              r.without_level > 0
                                  ? fmt::format(", {} sources without the level", r.without_level)
                                  : ""));
  });
}

void AddImportCommands(CLI::App* dataset, Context& context) {
  CLI::App* import = dataset->add_subcommand("import",
                                             "Convert a public dataset (JIGSAWS, UEA/UCR .ts, UCI "
                                             "Libras, ICSC-HMM) or a ROS 1 bag into a dataset "
                                             "folder");
  import->footer(
      R"(Each importer validates every input file (errors as file:line:column, exit code 3)
and writes DIR atomically: into DIR.partial, renamed to DIR when complete. An existing
non-empty DIR is refused unless --force.

Examples:
  apprentice dataset import jigsaws ../shared/data/jigsaws --task knot_tying --out kt
  apprentice dataset import ts GunPoint_TRAIN.ts GunPoint_TEST.ts --out gunpoint
  apprentice dataset import libras movement_libras.data --out libras
  apprentice dataset import icsc circular_wiping_dataset.mat --out wiping
  apprentice dataset import rosbag demo.bag --topics /glove,/tracker --out demo)");

  // dataset import jigsaws
  struct JigsawsArgs {
    std::string src, out;
    io::JigsawsImportOptions options;
    bool no_meta = false;
    bool force = false;
  };
  auto j = std::make_shared<JigsawsArgs>();
  CLI::App* jig =
      import->add_subcommand("jigsaws", "Import one task of JIGSAWS, or every task present");
  jig->footer(
      R"(SRC is laid out as the shared copy (kinematics/<task>/*.csv.gz,
transcriptions/<task>/*.txt, meta/meta_file_<Task>.txt) or as the original release
(<Task>/kinematics/AllGestures/*.txt, <Task>/transcriptions/*.txt,
<Task>/meta_file_<Task>.txt); the layout is detected. One demonstration per trial with a
transcription (id <Task>_<S><NNN>, subject S, trial NNN), stream kinematics (76 channels,
30 Hz), label level gesture (1-based inclusive frame ranges; uncovered frames stay
unlabelled), metadata task, skill_level, grs and grs_* from the meta file. A trial
without a transcription (unless --include-unlabelled) or without a kinematics file is
skipped: a warning names it and the summary counts it.

--task all imports every task present under SRC (each in either layout; an absent task
is skipped, a task folder without kinematics is an error) into one dataset jigsaws-all:
ids keep the task prefix, level gesture has one vocabulary over all tasks (G1 is one
label in every task), and level task labels every frame of a trial with its task
(Knot_Tying, Needle_Passing, Suturing). The other options apply to every task.

Examples:
  apprentice dataset import jigsaws ../shared/data/jigsaws --task knot_tying --out kt
  apprentice dataset import jigsaws ../shared/data/jigsaws --task all --out jall
  apprentice dataset import jigsaws JIGSAWS/ --task Suturing --out su --include-unlabelled)");
  jig->add_option("SRC", j->src, "JIGSAWS folder")->required();
  jig->add_option("--task", j->options.task,
                  "knot_tying, needle_passing or suturing (any case, '_' optional), or all "
                  "(every task present, one dataset with levels gesture and task)")
      ->required();
  jig->add_option("--out", j->out, "Dataset folder to write (new or empty)")->required();
  jig->add_flag("--include-unlabelled", j->options.include_unlabelled,
                "Also import trials without a transcription (all frames unlabelled)");
  jig->add_flag("--no-meta", j->no_meta, "Do not require the meta file (no skill/GRS metadata)");
  jig->add_flag("--force", j->force, "Replace an existing non-empty DIR");
  jig->callback([&context, j] {
    RefuseInputsAsOutputs({{"--out", j->out, true}}, TreeFiles(j->src));
    CheckOutputFolder(j->out, j->force);
    std::vector<std::string> skipped, without_kinematics;
    io::JigsawsImportOptions options = j->options;
    options.require_meta = !j->no_meta;
    options.reporter = context.reporter;
    options.skipped = &skipped;
    options.skipped_without_kinematics = &without_kinematics;
    Dataset d = io::ImportJigsaws(j->src, options);
    std::vector<std::string> notes;
    if (!skipped.empty()) {
      notes.push_back(fmt::format("{} trials without a transcription skipped", skipped.size()));
    }
    if (!without_kinematics.empty()) {
      notes.push_back(
          fmt::format("{} transcriptions without kinematics skipped", without_kinematics.size()));
    }
    WriteImported(context, d, j->out, j->force,
                  notes.empty() ? std::string() : fmt::format(" ({})", fmt::join(notes, ", ")));
    if (!context.quiet && d.vocabularies().contains(io::kJigsawsTaskLevel)) {
      // Under --task all: how many trials each task gave, in vocabulary order.
      std::vector<std::string> counts;
      for (const std::string& task : d.vocabulary(io::kJigsawsTaskLevel).names()) {
        counts.push_back(
            fmt::format("{} {}", task, d.Filter({.metadata = {{"task", task}}}).size()));
      }
      fmt::print("tasks: {}\n", fmt::join(counts, ", "));
    }
  });

  // dataset import ts
  struct TsArgs {
    std::vector<std::string> files;
    std::string out;
    double rate = 1.0;
    bool force = false;
  };
  auto t = std::make_shared<TsArgs>();
  CLI::App* ts = import->add_subcommand("ts", "Import UEA/UCR .ts files of one problem");
  ts->footer(
      R"(All FILEs go into one dataset named after @problemName: one demonstration per case,
id <problem>_<split>_<NNNN> (split train/test from a _TRAIN/_TEST file name, else the
file stem), metadata split and class, stream series (channels dim_0..dim_{D-1}).
@timeStamps true is not supported.

Examples:
  apprentice dataset import ts GunPoint_TRAIN.ts GunPoint_TEST.ts --out gunpoint
  apprentice dataset import ts BasicMotions_TRAIN.ts BasicMotions_TEST.ts --rate 10 --out bm)");
  ts->add_option("FILE", t->files, ".ts files (plain or gzip)")->required();
  ts->add_option("--out", t->out, "Dataset folder to write (new or empty)")->required();
  ts->add_option("--rate", t->rate, "Sample rate in Hz (the files store none)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  ts->add_flag("--force", t->force, "Replace an existing non-empty DIR");
  ts->callback([&context, t] {
    RefuseInputsAsOutputs({{"--out", t->out, true}}, t->files);
    CheckOutputFolder(t->out, t->force);
    Dataset d = io::ImportTs(t->files, {.rate_hz = t->rate, .reporter = context.reporter});
    WriteImported(context, d, t->out, t->force, "");
  });

  // dataset import libras
  struct LibrasArgs {
    std::string file, out;
    bool force = false;
  };
  auto l = std::make_shared<LibrasArgs>();
  CLI::App* libras = import->add_subcommand("libras", "Import UCI Libras Movement");
  libras->footer(
      R"(FILE is movement_libras*.data: per row x1,y1,...,x45,y45,class (1-15). One
demonstration per row (id libras_<NNN>), metadata class and class_name, stream trajectory
(channels x, y; 45 frames at 1 Hz).

Example:
  apprentice dataset import libras movement_libras.data --out libras)");
  libras->add_option("FILE", l->file, "movement_libras*.data (plain or gzip)")->required();
  libras->add_option("--out", l->out, "Dataset folder to write (new or empty)")->required();
  libras->add_flag("--force", l->force, "Replace an existing non-empty DIR");
  libras->callback([&context, l] {
    RefuseInputsAsOutputs({{"--out", l->out, true}}, {l->file});
    CheckOutputFolder(l->out, l->force);
    WriteImported(context, io::ImportLibras(l->file), l->out, l->force, "");
  });

  // dataset import icsc
  struct IcscArgs {
    std::string file, out, kind = "auto", channels = "all";
    io::IcscImportOptions options;
    bool force = false;
  };
  auto ic = std::make_shared<IcscArgs>();
  CLI::App* icsc =
      import->add_subcommand("icsc", "Import ICSC-HMM kinesthetic demonstrations (MAT v5)");
  icsc->footer(
      R"(FILE is a MAT v5 file of nbfigueroa/ICSC-HMM test-data: circular_wiping_dataset.mat
and demos_*_processed_data.mat (wiping: proc_data{i} structs), CarrotGrating_*.mat
(grating: Data{i}, T x 7 pose), proc-data-noObj.mat (peeling: Data_noObj{i}, 26 x T, two
arms). One demonstration per cell (id <kind>_<NN>), metadata source, kind, demonstration;
stream robot (wiping at 1/dt of each demonstration, the others at --rate); label level
phase (phase1..phaseK) from True_states / True_states_noObj when present.

Examples:
  apprentice dataset import icsc circular_wiping_dataset.mat --out wiping
  apprentice dataset import icsc circular_wiping_dataset.mat --channels seed004 --out w12)");
  icsc->add_option("FILE", ic->file, "The .mat file (MAT v5; v7.3 is refused)")->required();
  icsc->add_option("--out", ic->out, "Dataset folder to write (new or empty)")->required();
  icsc->add_option("--kind", ic->kind, "wiping, grating, peeling, or auto (by the variable names)")
      ->check(CLI::IsMember({"auto", "wiping", "grating", "peeling"}))
      ->capture_default_str();
  icsc->add_option("--channels", ic->channels,
                   "Wiping: all (26: pose, force, torque, velocities, joints) or seed004 (12: "
                   "position, angular velocity, force, torque)")
      ->check(CLI::IsMember({"all", "seed004"}))
      ->capture_default_str();
  icsc->add_option("--rate", ic->options.rate_hz,
                   "Frame rate in Hz of grating and peeling (their files store no time)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  icsc->add_flag("--force", ic->force, "Replace an existing non-empty DIR");
  icsc->callback([&context, ic] {
    RefuseInputsAsOutputs({{"--out", ic->out, true}}, {ic->file});
    CheckOutputFolder(ic->out, ic->force);
    ic->options.kind = io::ParseIcscKind(ic->kind);
    ic->options.seed004_channels = ic->channels == "seed004";
    WriteImported(context, io::ImportIcsc(ic->file, ic->options), ic->out, ic->force, "");
  });

  // dataset import rosbag
  struct RosbagArgs {
    std::string file, out, topics, time = "header";
    bool force = false;
  };
  auto rb = std::make_shared<RosbagArgs>();
  CLI::App* rosbag = import->add_subcommand(
      "rosbag", "Import a ROS 1 bag (JointState, PoseStamped, WrenchStamped topics)");
  rosbag->footer(
      R"(BAG is a ROS 1 bag (format 2.0; chunks uncompressed, bz2 or lz4), read by the
project's own bounded reader. One demonstration named after the file, one timestamped
stream per topic, the first topic the primary stream: sensor_msgs/JointState gives one
channel per joint name (the positions; velocity and effort are not imported),
geometry_msgs/PoseStamped pos_x, pos_y, pos_z (m), quat_w, quat_x, quat_y, quat_z,
geometry_msgs/WrenchStamped force_x..z (N), torque_x..z (N m). Each topic keeps its own
times (no resampling), in seconds from the earliest selected message (metadata
time_origin); a topic's times must increase. A topic that is not in the bag, or of
another type, is an error naming what was found (exit 3).

Examples:
  apprentice dataset import rosbag demo.bag --out demo
  apprentice dataset import rosbag demo.bag --topics /glove/joints=glove,/tracker/pose=tracker --out demo
  apprentice dataset import rosbag demo.bag --topics /wrench --time receive --out demo)");
  rosbag->add_option("BAG", rb->file, "The .bag file (ROS 1, bag format 2.0)")->required();
  rosbag->add_option("--out", rb->out, "Dataset folder to write (new or empty)")->required();
  rosbag->add_option("--topics", rb->topics,
                     "Comma-separated TOPIC[=STREAM], in stream order (default: every topic of "
                     "a supported type; STREAM default: the topic without its leading '/', "
                     "'/' made '_')");
  rosbag
      ->add_option("--time", rb->time,
                   "Message times: header (header.stamp, the sensor's time) or receive (when "
                   "the recorder received it)")
      ->check(CLI::IsMember({"header", "receive"}))
      ->capture_default_str();
  rosbag->add_flag("--force", rb->force, "Replace an existing non-empty DIR");
  rosbag->callback([&context, rb] {
    RefuseInputsAsOutputs({{"--out", rb->out, true}}, {rb->file});
    CheckOutputFolder(rb->out, rb->force);
    io::RosbagImportOptions options;
    if (!rb->topics.empty()) options.topics = io::ParseRosbagTopics(rb->topics);
    options.time = rb->time == "receive" ? io::RosbagTime::kReceive : io::RosbagTime::kHeader;
    const Dataset d = io::ImportRosbag(rb->file, options);
    WriteImported(context, d, rb->out, rb->force, fmt::format(", {} streams", d.streams().size()));
  });
}

void AddGenerateCommands(CLI::App* dataset, Context& context) {
  CLI::App* generate = dataset->add_subcommand(
      "generate", "Write a dataset folder from a scenario of the built-in demonstrator");
  struct Seed000Args {
    std::string out;
    demonstrator::Seed000Options options;
    bool force = false;
  };
  auto g = std::make_shared<Seed000Args>();
  CLI::App* seed000 = generate->add_subcommand(
      "seed000", "Seed 000 (Patel et al.): six objects, activities over 19 action primitives");
  seed000->footer(
      R"(A person at a table performs POUR, DRINK, SHIFT, HANDOVER, STIR and SHAKE with a mug,
a bottle, a glass, a spoon, a box and a salt shaker, recorded as seed 000's hand-object
tracker reports it (Table 2 at 30 Hz: stream tracking, 24 channels). Label levels
primitive (19 action primitives) and activity (the activities, plus APPRH and RETRT,
which belong to no activity). Per subject, every (activity, object) pair --repetitions
times (trial = repetition, metadata split = train for the first half), then --chains
recordings of --chain-length activities in a row. docs/demonstrator.md describes it.
DIR is written atomically; an existing non-empty DIR is refused unless --force.
Deterministic from --seed.

Examples:
  apprentice dataset generate seed000 --out seed000
  apprentice dataset generate seed000 --out seed000-4u --subjects 4 --chains 4
  apprentice eval seed000 --method hmm-network --level primitive --protocol loso --features all)");
  seed000->add_option("--out", g->out, "Dataset folder to write (new or empty)")->required();
  seed000->add_option("--subjects", g->options.subjects, "Subjects s1 ... sN (seed 000 used one)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  seed000
      ->add_option("--repetitions", g->options.repetitions,
                   "Repetitions of every (activity, object) pair per subject (seed 000: 4)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  seed000
      ->add_option("--chains", g->options.chains,
                   "Per subject, recordings chaining several activities")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  seed000
      ->add_option("--chain-length", g->options.chain_length,
                   "Activities per chain (distinct objects)")
      ->check(CLI::Range(2, 6))
      ->capture_default_str();
  seed000->add_option("--seed", g->options.seed, "Random seed")->capture_default_str();
  seed000->add_flag("--force", g->force, "Replace an existing non-empty DIR");
  seed000->callback([&context, g] {
    CheckOutputFolder(g->out, g->force);
    const Dataset d = demonstrator::GenerateSeed000(g->options);
    WriteImported(context, d, g->out, g->force, fmt::format(", {} subjects", d.subjects().size()));
  });

  struct Seed002Args {
    std::string out;
    demonstrator::Seed002Options options;
    bool force = false;
  };
  auto s2 = std::make_shared<Seed002Args>();
  CLI::App* seed002 = generate->add_subcommand(
      "seed002", "Seed 002 (Calinon and Billard): six arm gestures, joint angles and hand path");
  seed002->footer(
      R"(Subjects with their own arm (a 4-DOF arm: 3 shoulder joints and the elbow; link
lengths drawn per subject), speed, amplitude and style draw the six gestures of seed 002
section 2: the letters A, B and C, waving goodbye (wave), knocking on a door (knock) and
drinking (drink). Two streams per recording: joints (joint_flexion, joint_abduction,
joint_rotation, joint_elbow in deg at 100 Hz, 1.5 deg noise: the x-sens sensors) and hand
(hand_x, hand_y, hand_z in m at 15 Hz, the forward kinematics of the joints plus 10 mm
noise: the stereo vision). Metadata class = the gesture, trial = repetition, split = train
for the first half of the subjects (section 4: train on 4, test on the other 4),
upper_arm_m and forearm_m. --repetitions 1 is section 4's experiment: 24 gestures per
split. docs/demonstrator.md describes it. DIR is written atomically; an existing
non-empty DIR is refused unless --force. Deterministic from --seed.

Examples:
  apprentice dataset generate seed002 --out seed002
  apprentice dataset generate seed002 --out seed002-r5 --repetitions 5 --seed 2
  apprentice dataset check seed002)");
  seed002->add_option("--out", s2->out, "Dataset folder to write (new or empty)")->required();
  seed002->add_option("--subjects", s2->options.subjects, "Subjects s1 ... sN (seed 002: eight)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  seed002
      ->add_option("--repetitions", s2->options.repetitions,
                   "Repetitions of every gesture per subject")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  seed002->add_option("--seed", s2->options.seed, "Random seed")->capture_default_str();
  seed002->add_flag("--force", s2->force, "Replace an existing non-empty DIR");
  seed002->callback([&context, s2] {
    CheckOutputFolder(s2->out, s2->force);
    const Dataset d = demonstrator::GenerateSeed002(s2->options);
    WriteImported(context, d, s2->out, s2->force,
                  fmt::format(", {} subjects", d.subjects().size()));
  });
}

}  // namespace

void AddDatasetCommands(CLI::App& app, Context& context) {
  CLI::App* dataset = app.add_subcommand("dataset", "Index, validate and summarise datasets");
  dataset->footer(
      R"(A dataset folder holds dataset.json (the index) beside its recordings and label files.

Examples:
  apprentice dataset init recordings/ --pattern '{subject}_{trial}.csv'
  apprentice dataset check examples/workbench
  apprentice dataset import jigsaws ../shared/data/jigsaws --task knot_tying --out kt
Run 'apprentice dataset COMMAND --help' for a command's options and examples.)");

  // dataset init
  auto init = std::make_shared<io::InitOptions>();
  auto init_dir = std::make_shared<std::string>();
  auto force = std::make_shared<bool>(false);
  auto label_units = std::make_shared<std::string>("s");
  auto rate = std::make_shared<double>(0.0);
  auto time_column = std::make_shared<std::string>();
  CLI::App* init_cmd = dataset->add_subcommand(
      "init", "Write DIR/dataset.json for the CSV recordings under DIR (recursively)");
  init_cmd->footer(
      R"(One demonstration per CSV (.csv or .csv.gz); labels from <name>.labels.csv where present.
Every file is validated first: if any is invalid, every bad file is named, nothing is
written and the exit code is 3. The timestamps (seconds, strictly increasing) come from a
first column named "time", or from the column --time-column names (any position; a CSV
without it is exit 3), or else from --rate.

Examples:
  apprentice dataset init recordings/ --pattern '{subject}_{trial}.csv'
  apprentice dataset init glove/ --rate 30 --stream glove --level operation
  apprentice dataset init trials/ --time-column timestamp --stream glove
  apprentice dataset init demos/ --pattern '{object}/{subject}-*.csv' --label-units frames)");
  init_cmd->add_option("DIR", *init_dir, "Folder of CSV recordings")->required();
  init_cmd->add_option(
      "--pattern", init->pattern,
      "Fields from file names: {subject}, {trial} (integer), {any_other} (metadata), * (anything)");
  init_cmd->add_option("--rate", *rate, "Sample rate in Hz for CSVs without a time column")
      ->check(CLI::PositiveNumber);
  CLI::Option* time_column_opt = init_cmd->add_option(
      "--time-column", *time_column,
      "Name of the CSVs' column of timestamps in seconds (default: a first column \"time\")");
  init_cmd->add_option("--stream", init->stream, "Stream name of the recordings")
      ->capture_default_str();
  init_cmd->add_option("--level", init->level, "Label level of the .labels.csv files")
      ->capture_default_str();
  init_cmd->add_option("--label-units", *label_units, "Units of start/end in label files")
      ->check(CLI::IsMember({"s", "frames"}))
      ->capture_default_str();
  init_cmd->add_flag("--force", *force, "Overwrite an existing dataset.json");
  init_cmd->callback([&context, init, init_dir, force, label_units, rate, time_column,
                      time_column_opt] {
    const std::string target = (std::filesystem::path(*init_dir) / io::kDatasetIndexFile).string();
    std::error_code ec;
    if (!*force && std::filesystem::exists(target, ec)) {
      throw InvalidArgument(fmt::format("{} exists already; pass --force to overwrite it", target));
    }
    init->label_units = io::ParseLabelUnits(*label_units);
    if (*rate > 0) init->rate_hz = *rate;
    if (time_column_opt->count() > 0) init->time_column = *time_column;
    init->reporter = context.reporter;
    io::DatasetIndex index = io::InitDataset(*init_dir, *init);
    // A dataset.json that is a link to one of the recordings must not replace it.
    std::vector<std::string> inputs;
    for (const auto& d : index.demonstrations) {
      for (const auto& [name, sf] : d.streams)
        inputs.push_back((std::filesystem::path(*init_dir) / sf.file).string());
      for (const auto& [level, lf] : d.labels)
        inputs.push_back((std::filesystem::path(*init_dir) / lf.file).string());
    }
    RefuseInputsAsOutputs({{"the index", target}}, inputs);
    io::WriteDatasetIndex(*init_dir, index);
    if (!context.quiet) {
      size_t labelled = 0;
      for (const auto& d : index.demonstrations) labelled += d.labels.empty() ? 0 : 1;
      fmt::print("wrote {}: {} demonstrations ({} labelled), {} channels\n", target,
                 index.demonstrations.size(), labelled, index.streams.front().channels.size());
    }
  });

  // dataset check
  auto check_dir = std::make_shared<std::string>();
  auto check_json = std::make_shared<std::string>();
  CLI::App* check_cmd = dataset->add_subcommand("check", "Validate a dataset and print a summary");
  check_cmd->footer(
      R"(Reads dataset.json and every stream and label file it names; prints the number of
demonstrations, subjects, frames, the duration and per-label counts and durations.
Invalid files: every problem is printed as file:line:column and the exit code is 3.

Examples:
  apprentice dataset check examples/workbench
  apprentice dataset check data/ --json summary.json
  apprentice dataset check data/ --json - | jq .levels)");
  check_cmd->add_option("DIR", *check_dir, "Dataset folder (with dataset.json)")->required();
  check_cmd->add_option("--json", *check_json,
                        "Also write the summary as JSON to FILE ('-' = stdout only)");
  check_cmd->callback([&context, check_dir, check_json] {
    RefuseInputsAsOutputs({{"--json", *check_json}}, InputFiles(*check_dir));
    Dataset d = io::LoadDataset(*check_dir, {.reporter = context.reporter});
    DatasetSummary summary = Summarize(d);
    if (*check_json != "-") PrintSummary(summary);
    if (!check_json->empty()) WriteJsonOutput(*check_json, io::DatasetSummaryToJson(summary));
  });

  AddCutCommand(dataset, context);
  AddImportCommands(dataset, context);
  AddGenerateCommands(dataset, context);
}

}  // namespace apprentice::cli
