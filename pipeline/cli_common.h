#ifndef DEMOPLAN_PIPELINE_CLI_COMMON_H_
#define DEMOPLAN_PIPELINE_CLI_COMMON_H_

#include <string>

namespace demoplan {

// The dataset `run` uses when none is given: datasets/wam-touch3 under the
// current folder, else the one in the source tree demoplan was built from.
std::string DefaultDatasetDir();
inline constexpr const char* kDefaultWorkdir = "work";

struct RunRequest;
// For a dataset without dataset.yaml: prints the manifest ingest infers and
// writes it to <workdir>/dataset.inferred.yaml.
void ShowInferredManifest(const RunRequest& request);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_CLI_COMMON_H_
