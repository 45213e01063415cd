#include "stages/ingest/bag_file.h"

#include <cstring>
#include <exception>
#include <map>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <ros/serialization.h>
#include <sensor_msgs/JointState.h>

#include "common/error.h"
#include "common/file_io.h"
#include "stages/ingest/bag_layout.h"

namespace demoplan::ingest {
namespace {

// rosbag_storage trusts the file's framing: CheckBagLayout refuses what it
// would read out of bounds before the bag is opened.
void OpenBag(rosbag::Bag* bag, const std::string& path, std::uint64_t max_chunk_bytes) {
  BagLayoutLimits limits;
  limits.max_chunk_bytes = max_chunk_bytes;
  CheckBagLayout(path, limits);
  try {
    bag->open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw InputError(path, std::string("not a readable ROS bag: ") + e.what());
  }
}

// ROS's deserialiser sizes each array from the count the message states, so
// a corrupt count allocates whatever it names before the read runs out. The
// serialised JointState (header: seq, stamp, frame_id; then name[],
// position[], velocity[], effort[]; each array a uint32 count before its
// elements, each string a uint32 length before its bytes) is walked here
// first, and every count checked against the bytes that remain.
class JointStateBytes {
 public:
  JointStateBytes(const std::vector<std::uint8_t>& bytes, std::string at)
      : bytes_(bytes), at_(std::move(at)) {}

  void Check(std::uint64_t max_joints) {
    Skip(12, "the header's sequence number and stamp");
    String("the header's frame_id");
    const std::uint64_t names = Count(4, "name[]");
    if (names > max_joints) {
      throw InputError(at_, "names " + std::to_string(names) + " joints, more than ingest.max_channels = " +
                                std::to_string(max_joints));
    }
    for (std::uint64_t i = 0; i < names; ++i) String("name[" + std::to_string(i) + "]");
    for (const char* field : {"position[]", "velocity[]", "effort[]"}) Skip(8 * Count(8, field), field);
    if (offset_ != bytes_.size()) {
      throw InputError(at_, "the message holds " + std::to_string(bytes_.size() - offset_) +
                                " bytes after its last field (" + std::to_string(bytes_.size()) +
                                " in all): not a sensor_msgs/JointState");
    }
  }

 private:
  std::uint32_t Uint32(const std::string& field) {
    if (bytes_.size() - offset_ < 4) Truncated(field);
    std::uint32_t v;
    std::memcpy(&v, bytes_.data() + offset_, 4);  // little-endian, as ROS serialises
    offset_ += 4;
    return v;
  }

  // An array's element count, each element taking at least `element_bytes`.
  std::uint64_t Count(std::uint64_t element_bytes, const std::string& field) {
    const std::uint64_t n = Uint32(field);
    if (n * element_bytes > bytes_.size() - offset_) {
      throw InputError(at_, field + " states " + std::to_string(n) + " elements, more than the " +
                                std::to_string(bytes_.size() - offset_) + " bytes left in the message hold");
    }
    return n;
  }

  void String(const std::string& field) { Skip(Count(1, field), field); }

  void Skip(std::uint64_t n, const std::string& field) {
    if (bytes_.size() - offset_ < n) Truncated(field);
    offset_ += n;
  }

  [[noreturn]] void Truncated(const std::string& field) const {
    throw InputError(at_, "the message ends inside " + field + " (" + std::to_string(bytes_.size()) +
                              " bytes): not a sensor_msgs/JointState");
  }

  const std::vector<std::uint8_t>& bytes_;
  const std::string at_;
  std::size_t offset_ = 0;
};

}  // namespace

std::vector<BagTopicInfo> ListBagTopics(const std::string& path, std::uint64_t max_chunk_bytes) {
  rosbag::Bag bag;
  OpenBag(&bag, path, max_chunk_bytes);
  std::map<std::string, BagTopicInfo> topics;
  try {
    rosbag::View view(bag);
    for (const rosbag::ConnectionInfo* c : view.getConnections()) {
      BagTopicInfo& t = topics[c->topic];
      t.name = c->topic;
      t.type = c->datatype;
    }
    for (auto& [name, info] : topics) {
      info.messages = static_cast<long>(rosbag::View(bag, rosbag::TopicQuery(name)).size());
    }
  } catch (const std::exception& e) {
    throw InputError(path, std::string("not a readable ROS bag: ") + e.what());
  }
  std::vector<BagTopicInfo> out;
  for (auto& [name, info] : topics) out.push_back(std::move(info));
  return out;
}

void ForEachJointState(const std::string& path, const std::string& topic,
                       std::uint64_t max_chunk_bytes, std::uint64_t max_joints,
                       const std::function<bool(const JointStateMessage&)>& visit) {
  rosbag::Bag bag;
  OpenBag(&bag, path, max_chunk_bytes);
  const std::string where = path + ":" + topic;
  JointStateMessage out;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& m : view) {
      ++out.number;
      const std::string at = Place(where, out.number);
      if (!m.isType<sensor_msgs::JointState>()) {
        throw InputError(at, "holds a " + Excerpt(m.getDataType()) +
                                 " message, expected sensor_msgs/JointState" +
                                 (m.getDataType() == "sensor_msgs/JointState"
                                      ? " (its definition differs: md5 " + Excerpt(m.getMD5Sum()) + ")"
                                      : ""));
      }
      // The record's data length was bounded by CheckBagLayout.
      std::vector<std::uint8_t> bytes(m.size());
      sensor_msgs::JointState js;
      try {
        ros::serialization::OStream raw(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
        m.write(raw);
        JointStateBytes(bytes, at).Check(max_joints);
        ros::serialization::IStream in(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
        ros::serialization::deserialize(in, js);
      } catch (const InputError&) {
        throw;
      } catch (const std::exception& e) {
        throw InputError(at, std::string("the message does not read as sensor_msgs/JointState: ") +
                                 e.what());
      }
      out.stamp_s = js.header.stamp.toSec();
      out.receive_s = m.getTime().toSec();
      out.name = std::move(js.name);
      out.position = std::move(js.position);
      if (!visit(out)) return;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(Place(where, out.number), std::string("not a readable ROS bag: ") + e.what());
  }
}

}  // namespace demoplan::ingest
