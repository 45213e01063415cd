#ifndef DEMOPLAN_PIPELINE_CLI_COMMON_H_
#define DEMOPLAN_PIPELINE_CLI_COMMON_H_

#include <string>

namespace demoplan {

// The dataset `run` uses when none is given: datasets/wam-touch3 under the
// current folder, else the one in the source tree demoplan was built from.
std::string DefaultDatasetDir();
inline constexpr const char* kDefaultWorkdir = "work";

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_CLI_COMMON_H_
