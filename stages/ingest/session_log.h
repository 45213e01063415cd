#ifndef DEMOPLAN_STAGES_INGEST_SESSION_LOG_H_
#define DEMOPLAN_STAGES_INGEST_SESSION_LOG_H_

// The readers of session logs, one per format, each in its own file
// (csv_reader.cc, hdf5_reader.cc, bag_reader.cc). A reader turns one log
// into a SessionLog and checks what the format itself says (numbers,
// monotonic times, sizes within the ingest limits); mapping channels onto
// the dataset's is the ingest stage's. Every problem is an InputError that
// names the file and, where there is one, the row and column or the
// HDF5 path or bag message.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace demoplan {

struct IngestOptions;

// One session's samples as read from its log, before any processing.
struct SessionLog {
  std::vector<std::string> channels;  // as the log names them
  Eigen::VectorXd time_s;             // as logged
  Eigen::MatrixXd values;             // samples x channels
  std::vector<long> rows;             // CSV: the file row of each sample
  // Where a sample came from, for messages: "file:row" or the HDF5 path.
  std::string where;
  // What the reader decided that the user should hear about (joints
  // dropped, receive times used for missing stamps).
  std::vector<std::string> notes;
};

// --- CSV -------------------------------------------------------------------

// Reads a CSV session: a header row `time` then channel names, then one
// row per sample. The delimiter (',', ';' or tab) is the one the header
// uses; fields may be quoted (RFC 4180); a UTF-8 byte-order mark is
// skipped. Errors name `path`, the row and the column (1-based; the header
// is row 1).
SessionLog ReadCsvSession(const std::string& path, const IngestOptions& options);
// The channel names of a CSV session's header (after `time`), read and
// checked as ReadCsvSession reads them.
std::vector<std::string> CsvChannels(const std::string& path, const IngestOptions& options);

// --- HDF5 (robot-learning layout, data/demo_<i>/obs/<key>) -----------------

// HDF5 session files are read in a child process: ReadHdf5Isolated in
// hdf5_isolation.h lists a file's demos and reads them. A demo's log is
// data/demo_<i>/obs/<key>, the key ingest.hdf5_key or, for "auto", the first
// of kHdf5AutoKeys present; HDF5 observations carry no channel names, so a
// log's `channels` is left empty.
extern const std::vector<std::string> kHdf5AutoKeys;

// robomimic's operator masks: mask/<level>_operator_<k> lists the demos
// ("demo_3") one operator gave. Per demo index, the operator
// ("better_operator_1") and level ("better"); empty when the file has no
// such masks.
struct Hdf5Operator {
  std::string name, level;
};
// robomimic's levels, lowest first.
extern const std::vector<std::string> kRobomimicLevels;

// --- ROS 1 bags (sensor_msgs/JointState) -----------------------------------

// Reads the JointState messages on `topic` of a bag. `joints` names the
// joints wanted, in the order they become channels; empty: the first
// message's, in its order. A message holding none of them is skipped (a
// gripper's on the same topic); one holding some but not all is an error
// naming the joint missing; other joints are dropped, and a note says so.
// Header stamps give the time; where a stamp is zero or stamps do not
// increase, the session uses the bag's receive times, and a note says so.
SessionLog ReadBagSession(const std::string& path, const std::string& topic,
                          const std::vector<std::string>& joints, const IngestOptions& options);

// What a bag holds: each topic with its message type and count.
struct BagTopic {
  std::string name, type;
  long messages = 0;
};
std::vector<BagTopic> BagTopics(const std::string& path, const IngestOptions& options);
// The joint names of the first JointState message on `topic`.
std::vector<std::string> BagJointNames(const std::string& path, const std::string& topic,
                                       const IngestOptions& options);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_INGEST_SESSION_LOG_H_
