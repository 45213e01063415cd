#ifndef DEMOPLAN_STAGES_INGEST_INGEST_H_
#define DEMOPLAN_STAGES_INGEST_INGEST_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/trajectories.h"
#include "stages/ingest/session_log.h"

namespace demoplan {

constexpr int kIngestStageVersion = 3;

struct IngestOptions {
  // HDF5 sessions (robot-learning layout data/demo_<i>/obs/<key>): the
  // observation that holds the channels, samples x channels; "auto" tries
  // robomimic's robot0_joint_pos, then the names other converters use.
  std::string hdf5_key = "auto";
  // The observation with each sample's time stamp (s); "" means the samples
  // are uniform at hdf5_rate_hz.
  std::string hdf5_time_key = "";
  double hdf5_rate_hz = 20.0;
  // A session HDF5 file is read in a child process (hdf5_isolation.h): its
  // wall-clock limit (s, per 100 MB of file, at least once) and its memory
  // (MB of address space). Exceeding one is an input error.
  double hdf5_read_s = 30.0;
  int hdf5_read_mb = 4096;
  // Datasets without dataset.yaml: a regular expression whose first group
  // (or whole match) in a session file's name is its demonstrator; "": one
  // demonstrator per file.
  std::string demonstrator_pattern = "";
  // A session with fewer samples than this is refused.
  int min_samples = 10;
  // With a robot model whose joints the channels are: values beyond a
  // joint's limits by more than limit_tolerance (channel units) are an
  // "error" or a "warn"ing.
  std::string limit_violation = "error";
  double limit_tolerance = 0.05;
  // What one input may hold, checked before it is read into memory: the
  // size of any file (manifest, session, robot model), the samples of one
  // session and its channels.
  int max_file_mb = 1024;
  int max_samples = 5000000;
  int max_channels = 1000;

  bool Check(std::string* error) const;
};

const ParamTable<IngestOptions>& IngestParams();

// Whether `dataset` is a folder with a dataset.yaml.
bool HasManifest(const std::string& dataset);
// The folder sessions are read from and confined to: `dataset`, or for a
// single session file its folder.
std::string DatasetFolder(const std::string& dataset);
// The dataset.yaml ingest infers for a folder of session logs (CSV, HDF5,
// bags) or one session file without a manifest: one session per file or
// HDF5 demo, the demonstrator from ingest.demonstrator_pattern or
// robomimic's operator masks, the channels from the first log's header.
std::string InferredManifestYaml(const std::string& dataset, const IngestOptions& options);

// The ingest stage: reads `dataset_dir`/dataset.yaml and every session it
// names, checks them, and returns them in the manifest's channel order,
// times starting at 0. Throws InputError for anything wrong with the input.
// Session files must resolve inside the dataset folder; the robot model
// inside RobotModelRoots(dataset_dir, allow_read).
Trajectories IngestDataset(const std::string& dataset_dir, const IngestOptions& options,
                           Reporter& reporter, const std::vector<std::string>& allow_read = {});

// The files IngestDataset reads (the manifest, every session file, the robot
// model), resolved and checked as IngestDataset checks them; for the cache
// key.
std::vector<std::string> IngestInputFiles(const std::string& dataset_dir,
                                          const IngestOptions& options,
                                          const std::vector<std::string>& allow_read = {});

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_INGEST_INGEST_H_
