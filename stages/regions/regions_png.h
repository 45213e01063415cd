#ifndef DEMOPLAN_STAGES_REGIONS_REGIONS_PNG_H_
#define DEMOPLAN_STAGES_REGIONS_REGIONS_PNG_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/regions.h"

namespace demoplan {

// A debug picture of a decomposition (not the report's figure): each
// region in its own colour, the goal red, unsafe cells white, cells not
// connected to the goal grey, exit boundaries darkened, the demonstrations'
// end points black, and optional paths drawn as polylines. `scale` pixels
// per cell; y grows upward as in the planning space.
void WriteRegionsPng(const Regions& regions, const std::string& path, int scale = 3,
                     const std::vector<std::vector<Eigen::Vector2d>>& paths = {});

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_REGIONS_REGIONS_PNG_H_
