// The ROS 1 bag reader on arbitrary bytes: the topics a bag lists, and the
// JointState sessions on each.
#include "stages/ingest/ingest.h"
#include "stages/ingest/session_log.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demoplan;
  const std::string path = fuzz::WriteInput("session.bag", data, size);
  IngestOptions options;
  options.max_samples = 100000;
  fuzz::ExpectOnlyInputErrors([&] {
    int read = 0;
    for (const BagTopic& topic : BagTopics(path, options)) {
      if (topic.type != "sensor_msgs/JointState") continue;
      if (read++ == 2) break;
      ReadBagSession(path, topic.name, {}, options);
    }
  });
  return 0;
}
