#ifndef DEMOPLAN_SCHEMAS_TRAJECTORIES_H_
#define DEMOPLAN_SCHEMAS_TRAJECTORIES_H_

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// One logged demonstration.
struct Session {
  std::string id;            // unique within the dataset
  std::string file;          // the log it came from, relative to the dataset
  std::string demonstrator;  // who demonstrated
  std::string skill;         // skill label from the manifest, "" when none
  double rating = std::numeric_limits<double>::quiet_NaN();  // manifest `rating:`, NaN when none
  std::string task;
  std::string notes;
  Eigen::VectorXd time_s;    // strictly increasing
  Eigen::MatrixXd q;         // samples x channels
};

// The `trajectories` artifact: every session of a dataset, in a common
// channel order. Written by ingest, rewritten by denoise.
struct Trajectories {
  static constexpr const char* kType = "trajectories";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  std::string dataset_name;
  std::vector<std::string> channel_names;
  std::vector<std::string> channel_units;
  // Per channel; NaN where the robot model gives none.
  Eigen::VectorXd lower, upper, velocity_limit;
  std::string robot_urdf;  // absolute path of the robot model, "" when none
  // The manifest's `skill_levels`, lowest first; empty when it has none.
  std::vector<std::string> skill_levels;
  std::vector<Session> sessions;
  // What the producing stage did, for the run output and the report.
  std::string summary;
  nlohmann::json processing = nlohmann::json::object();

  int channels() const { return static_cast<int>(channel_names.size()); }
  int TotalSamples() const;
  // All samples stacked in session order (rows), and where each session
  // starts: offsets[s] .. offsets[s+1].
  Eigen::MatrixXd Stacked() const;
  std::vector<int> SessionOffsets() const;
  // Session index of every stacked sample.
  std::vector<int> SessionOfSample() const;

  Artifact ToArtifact() const;
  static Trajectories FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_TRAJECTORIES_H_
