#ifndef DEMOPLAN_STAGES_INGEST_MANIFEST_H_
#define DEMOPLAN_STAGES_INGEST_MANIFEST_H_

// dataset.yaml as ingest reads it. Internal to stages/ingest.

#include <limits>
#include <string>
#include <vector>

namespace demoplan {

struct IngestOptions;

struct Manifest {
  std::string path;  // dataset.yaml
  std::string name;
  // Declared channels; `joints[k]` is the robot joint (or bag joint name)
  // channel k reads, its own name unless the manifest maps it (`joint:`).
  std::vector<std::string> channels, units, joints;
  std::vector<std::string> channel_places;  // "dataset.yaml:line:column" of each
  bool has_channels = false;
  std::string robot_urdf;  // absolute, "" when none
  std::vector<std::string> skill_levels;  // lowest first; empty when none
  std::string topic = "/joint_states";    // ROS bags: the JointState topic
  struct Entry {
    std::string file, id, demonstrator, skill, task, notes, topic;
    double rating = std::numeric_limits<double>::quiet_NaN();
    int demo = -1;  // HDF5: one demo; -1 all of the file's demos
    long line = 0;
    std::string place, what;  // "dataset.yaml:line:column", "sessions[i]"
  };
  std::vector<Entry> sessions;
  bool inferred = false;  // no dataset.yaml: InferredManifestYaml's
};

// Reads and checks `dataset`/dataset.yaml, or infers the manifest of a
// folder without one or of a single session file; every problem is an
// InputError naming the manifest's line and column.
Manifest ReadManifest(const std::string& dataset, const IngestOptions& options,
                      const std::vector<std::string>& allow_read);

// A session file named by the manifest, resolved and confined to the
// dataset folder (after following symbolic links).
std::string SessionPath(const std::string& dataset_dir, const std::string& file,
                        const std::string& mention);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_INGEST_MANIFEST_H_
