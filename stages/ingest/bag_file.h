#ifndef DEMOPLAN_STAGES_INGEST_BAG_FILE_H_
#define DEMOPLAN_STAGES_INGEST_BAG_FILE_H_

// The calls into rosbag_storage and sensor_msgs, behind plain types. ROS 1's
// generated message headers predate C++20 (they rebind std::allocator<void>),
// so this file's implementation is built as C++17 in a target of its own.
// Internal to stages/ingest.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace demoplan::ingest {

struct BagTopicInfo {
  std::string name, type;
  long messages = 0;
};

// One sensor_msgs/JointState message as the bag holds it.
struct JointStateMessage {
  long number = 0;        // 1-based, in the bag's receive order on its topic
  double stamp_s = 0;     // header.stamp; 0 when the publisher set none
  double receive_s = 0;   // the bag's receive time
  std::vector<std::string> name;
  std::vector<double> position;
};

// The topics of a bag, with their message types and counts. Opens the bag
// with rosbag_storage after CheckBagLayout; every failure is an InputError
// naming `path`.
std::vector<BagTopicInfo> ListBagTopics(const std::string& path, std::uint64_t max_chunk_bytes);

// Calls `visit` with each message on `topic`, in receive order, until it
// returns false. A message that is not a sensor_msgs/JointState, does not
// deserialise as one, or names more than `max_joints` joints is an
// InputError naming the file, topic and message.
void ForEachJointState(const std::string& path, const std::string& topic,
                       std::uint64_t max_chunk_bytes, std::uint64_t max_joints,
                       const std::function<bool(const JointStateMessage&)>& visit);

}  // namespace demoplan::ingest

#endif  // DEMOPLAN_STAGES_INGEST_BAG_FILE_H_
