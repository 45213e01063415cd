#ifndef DEMOPLAN_STAGES_INGEST_INGEST_H_
#define DEMOPLAN_STAGES_INGEST_INGEST_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/params.h"
#include "schemas/reporter.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kIngestStageVersion = 2;

struct IngestOptions {
  // HDF5 sessions (robot-learning layout data/demo_<i>/obs/<key>): the
  // observation that holds the channels, samples x channels.
  std::string hdf5_key = "joint_pos";
  // The observation with each sample's time stamp (s); "" means the samples
  // are uniform at hdf5_rate_hz.
  std::string hdf5_time_key = "";
  double hdf5_rate_hz = 20.0;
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

// One session's samples as read from its log, before any processing.
struct SessionLog {
  std::vector<std::string> channels;  // as the log names them
  Eigen::VectorXd time_s;             // as logged
  Eigen::MatrixXd values;             // samples x channels
  std::vector<long> rows;             // CSV: the file row of each sample
};

// Reads a CSV session: a header row `time` then channel names, then one
// row per sample. Every problem is an InputError naming `path`, the row and
// the column (1-based; the header is row 1).
SessionLog ReadCsvSession(const std::string& path, const IngestOptions& options = {});

// Reads one demonstration of an HDF5 session file (data/demo_<demo>/obs/...).
SessionLog ReadHdf5Session(const std::string& path, int demo, const IngestOptions& options);
// The demo indices an HDF5 session file holds (data/demo_<i>), ascending.
std::vector<int> Hdf5Demos(const std::string& path);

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
