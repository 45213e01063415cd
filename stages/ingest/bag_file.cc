#include "stages/ingest/bag_file.h"

#include <exception>
#include <map>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>

#include "schemas/error.h"
#include "schemas/file_io.h"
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
                       std::uint64_t max_chunk_bytes,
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
      sensor_msgs::JointState::ConstPtr js;
      try {
        js = m.instantiate<sensor_msgs::JointState>();
      } catch (const std::exception& e) {
        throw InputError(at, std::string("the message does not read as sensor_msgs/JointState: ") +
                                 e.what());
      }
      if (!js) throw InputError(at, "the message does not read as sensor_msgs/JointState");
      out.stamp_s = js->header.stamp.toSec();
      out.receive_s = m.getTime().toSec();
      out.name = js->name;
      out.position = js->position;
      if (!visit(out)) return;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(Place(where, out.number), std::string("not a readable ROS bag: ") + e.what());
  }
}

}  // namespace demoplan::ingest
