// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The seed 003 system functionalities of section 3.2.2 over an information system
/// folder: training (Fig. 5: the Markov models of every operation),
/// calibration (Fig. 6: the leave-one-out confusion matrix and the optimised
/// variable weights and orders), recognition (Fig. 7) and the evaluation of
/// section 4 with its metrics, under the seed's protocol and with held-out subjects.
/// The CLI's `pbd` commands are thin front-ends over these functions.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apprentice/core/provenance.h"
#include "apprentice/core/reporter.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/metrics.h"
#include "apprentice/pbd/object_model.h"
#include "apprentice/pbd/optimise.h"
#include "apprentice/pbd/process.h"
#include "apprentice/pbd/segmentation.h"

namespace apprentice::pbd {

/// Recordings in memory by recording folder (RecordingEntry::folder): the
/// recogniser's view of every recording re-extracted from its raw streams
/// (threshold tuning, pbd/tuning.h).
using RecordingsByFolder = std::map<std::string, PrimitiveRecording>;

/// Which recordings one training or evaluation uses.
struct SubjectFilter {
  /// Only recordings of these subjects (empty = all) ...
  std::vector<std::string> include;
  /// ... except these.
  std::vector<std::string> exclude;

  bool Accepts(const std::string& subject) const;
};

struct SystemOptions {
  /// train.variables: TrainInformationSystem and the evaluations model
  /// SetUpVariables(system.config.streams, train.variables), the variables
  /// the information system's sensors give (recording.h), over the
  /// information system's vocabularies (ForSetUp sets train.vocabulary_sizes).
  TrainOptions train;
  OptimiseOptions optimise;
  /// Run the section 3.2.2 weight/order optimisation (false: equal weights, order
  /// TrainOptions::initial_order).
  bool optimise_settings = true;
  SegmentOptions segment;
  ClassifyOptions classify;
  /// Objects to process; empty = all of the information system.
  std::vector<std::string> objects;
  /// Threads for the parallel loops (0 = OpenMP's default). Results do not
  /// depend on it.
  int threads = 0;
  Reporter* reporter = nullptr;
  /// Read recordings from here instead of their folders' primitive files
  /// (null = the files); must hold every recording loaded.
  const RecordingsByFolder* recordings = nullptr;
  /// Held-out subjects: only these subjects' recordings take part (the
  /// folds, their training and their tests; default: every subject).
  SubjectFilter subjects;
  /// Held-out subjects: when set, called with each fold's held-out subject
  /// before the fold; the fold reads its recordings from the result (threshold
  /// tuning on the fold's training subjects, pbd/tuning.h). Called on the
  /// calling thread.
  std::function<std::shared_ptr<const RecordingsByFolder>(const std::string& held_out)>
      fold_recordings;
};

/// A trained and calibrated object: its models with the optimised settings,
/// the confusion matrix of seed 003 Algorithm 2 and the optimisation trace.
struct ObjectSystem {
  ObjectModel model;
  ConfusionMatrix confusion;
  OptimiseResult optimisation;
};

/// `options` for the information system's set-up: train.variables become
/// SetUpVariables(system.config.streams, train.variables) (no model of a
/// variable without its sensor) and train.vocabulary_sizes the sizes of
/// system.vocabularies (demo_long over primitives::MergedVariables of the
/// configured streams). Every training and evaluation entry point applies it.
SystemOptions ForSetUp(const InformationSystem& system, SystemOptions options);

/// Loads every demonstration of the object's operations that passes the
/// filter, as recordings (index = operation).
std::vector<std::vector<PrimitiveRecording>> LoadDemonstrations(const InformationSystem& system,
                                                                const ObjectEntry& object,
                                                                const SubjectFilter& filter,
                                                                const SystemOptions& options);
/// The processes that pass the filter, with their recordings, in folder order.
struct LoadedProcess {
  const ProcessEntry* entry = nullptr;
  PrimitiveRecording recording;
  /// The process the demonstrator was asked to perform (recording.json's
  /// metadata "process"; the folder name lists what was performed,
  /// regrasps included), else the folder's process name.
  std::string intended;
  /// The intended steps' locations (metadata "locations"), empty if unknown.
  std::vector<std::string> intended_locations;
  /// Which repeated configuration it belongs to (metadata "configuration").
  std::string configuration;
};
std::vector<LoadedProcess> LoadProcesses(const InformationSystem& system, const ObjectEntry& object,
                                         const SubjectFilter& filter, const SystemOptions& options);

/// Training + calibration of one object (Figs. 5 and 6): models from the
/// demonstrations, the leave-one-out confusion matrix, and (if enabled) the
/// coordinate search of the settings maximising P over `processes`.
ObjectSystem TrainObject(const ObjectSpec& object,
                         const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
                         const std::vector<LoadedProcess>& processes, const Workbench& workbench,
                         const SystemOptions& options);

/// One process demonstration through Algorithms 1 and 2.
struct ProcessResult {
  Segmentation segmentation;
  ProcessClassification classification;
  ProcessOutcome outcome;
};
ProcessResult RunProcess(const ObjectSystem& system, const ObjectSpec& object,
                         const Workbench& workbench, const LoadedProcess& process,
                         const SystemOptions& options);

/// One process recognised from one or more demonstrations of it: seed 003
/// Algorithm 1 on each recording, Algorithm 2 on each segmentation, averaged
/// over the demonstrations when there are several (section 3.2.4), and the
/// action plan. What `pbd classify` and the Python module's pbd.classify run.
struct RecognisedProcess {
  std::vector<Segmentation> segmentations;             ///< One per recording.
  std::vector<ProcessClassification> classifications;  ///< One per recording.
  ProcessClassification classification;                ///< The one, or the average.
  /// One recording: its segmentation's times and actuation points; several:
  /// the averaged classification's operations and locations, no times.
  ActionPlan plan;
};
/// `system` is `object`'s trained system (LoadObjectSystem); `recordings` read
/// with its model's variables; options.segment and options.classify apply.
/// @throws InvalidArgument for no recording; as SegmentProcess,
///   ClassifyProcess and MakeActionPlan.
RecognisedProcess RecognizeProcess(const ObjectSystem& system, const ObjectSpec& object,
                                   const Workbench& workbench,
                                   const std::vector<PrimitiveRecording>& recordings,
                                   const SystemOptions& options);

/// The performance P of section 4.2 of `model` over `processes` (segmentation only),
/// as the weight search evaluates it.
double SegmentationPerformance(const ObjectModel& model, const ObjectSpec& object,
                               const Workbench& workbench,
                               const std::vector<LoadedProcess>& processes,
                               const SystemOptions& options);

/// Writes the trained object into the information system: per operation
/// `<OP>/models/markov.json` (kind "pbd-operation-model"), and
/// `configuration/confusion.json` ("pbd-confusion") and
/// `configuration/settings.json` ("pbd-settings": settings, performance and
/// the optimisation trace), each atomically with provenance.
void SaveObjectSystem(const InformationSystem& system, const ObjectEntry& object,
                      const ObjectSystem& trained, const Provenance& provenance);
/// The models' vocabulary sizes must be the set-up's (ForSetUp).
/// @throws IoError / InputError naming the missing or malformed file (e.g.
///   "run `apprentice pbd train` first"), or a model over another vocabulary
///   (asking to retrain).
ObjectSystem LoadObjectSystem(const InformationSystem& system, const ObjectEntry& object);

/// Validates one of the files SaveObjectSystem writes (any of its three
/// kinds) completely and returns a one-line description of what it holds,
/// for `apprentice model check`. A lone file names no set-up: demo_long's
/// vocabulary size (which follows primitives.json) is checked by
/// LoadObjectSystem, the other variables' fixed vocabularies here.
/// @throws InputError at the file and JSON pointer of the first problem.
std::string DescribeSystemFile(const std::string& path);

/// Trains every selected object (in parallel over objects) and saves it.
/// Returns the trained objects by name.
std::map<std::string, ObjectSystem> TrainInformationSystem(const InformationSystem& system,
                                                           const SystemOptions& options,
                                                           const Provenance& provenance);

/// An operation a held-out-subjects fold could not evaluate: no other subject
/// demonstrated it, so the fold's models were trained without it.
struct LeftOutOperation {
  std::string operation;  ///< Its code.
  /// The held-out subject's demonstrations of it (not recognised).
  int64_t demonstrations = 0;
  /// The held-out subject's processes that need it (not segmented or classified).
  int64_t processes = 0;
};

/// One fold of the held-out-subjects protocol of one object.
struct FoldEvaluation {
  std::string subject;  ///< The held-out subject.
  /// false: no operation had training demonstrations without the subject,
  /// nothing of the fold was evaluated (every operation is in left_out).
  bool evaluated = true;
  std::vector<LeftOutOperation> left_out;  ///< In ObjectSpec::operations order.
  int64_t demonstrations = 0;              ///< Held-out demonstrations recognised.
  int64_t correct = 0;                     ///< Of them, recognised as their operation.
  int64_t processes = 0;                   ///< Held-out processes evaluated.
  int64_t left_out_processes = 0;          ///< Held-out processes needing a left-out operation.
};

/// Evaluation results of one object under one protocol.
struct ObjectEvaluation {
  std::string object;
  ConfusionMatrix operations;  ///< Single-operation recognition (LOO or held-out subject).
  ProcessMetrics metrics;
  std::vector<ProcessOutcome> outcomes;  ///< One per evaluated process.
  OptimiseResult optimisation;           ///< The settings search of (the first fold of) training.
  /// One process's seed 003 Algorithm 1 data for the report's timeline figure.
  std::optional<ProcessResult> example;
  std::string example_id;
  std::vector<std::string> example_truth;  ///< "G@L1" ... of the example.
  double seconds = 0;                      ///< Wall time spent on this object.
  /// Held-out subjects: one per subject, in subject order (empty for "seed").
  std::vector<FoldEvaluation> folds;
};

struct Evaluation {
  std::string protocol;  ///< "seed" or "subjects".
  std::vector<ObjectEvaluation> objects;
  ProcessMetrics overall;         ///< Over every process of every object.
  double operation_accuracy = 0;  ///< Mean of the objects' single-operation accuracies.
};

/// section 4 under the seed's protocol: the trained models in the information
/// system; single operations by leave-one-out; processes segmented and
/// classified with the settings optimised on the same processes (as the
/// seed reports them).
Evaluation EvaluateSeedProtocol(const InformationSystem& system, const SystemOptions& options);
/// Held-out subjects: for every subject, train and calibrate on the others'
/// demonstrations and processes, evaluate on that subject's; pooled. An
/// operation no other subject demonstrated is left out of that fold: the
/// fold's models, candidates and processes are those of the object without it
/// (training processes needing it are left out of the settings search), and
/// the subject's demonstrations of it and processes needing it are counted in
/// ObjectEvaluation::folds instead of evaluated. A fold with no trainable
/// operation evaluates nothing; an object with no evaluated fold has metrics
/// without cases (null).
Evaluation EvaluateHeldOutSubjects(const InformationSystem& system, const SystemOptions& options);

/// The metrics pooled over the objects of `evaluation` except `excluded`
/// (seed 003 section 4.2 states its averages without the screwdriver): op_, loc_
/// and proc_ metrics over the pooled processes, the "5" metrics weighted by
/// each object's groups.
ProcessMetrics PooledMetrics(const Evaluation& evaluation, std::string_view excluded = "");

/// Metrics JSON of evaluations ({"format": "apprentice-pbd-evaluation", ...}).
nlohmann::ordered_json EvaluationToJson(const std::vector<Evaluation>& evaluations,
                                        const Provenance& provenance);

/// The seed's published figures (section 4): single-operation recognition ~ 76.4 %,
/// perfect segmentation ~ 40 %, op_100 ~ 70 %, op_50 > 95 %, process
/// classification > 70 %, ~ 90 % with five demonstrations, ... (metric name ->
/// fraction; the "excluding the screwdriver" averages, as the seed states them).
const std::map<std::string, double>& PublishedFigures();

}  // namespace apprentice::pbd
