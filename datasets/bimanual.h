#ifndef DEMOPLAN_DATASETS_BIMANUAL_H_
#define DEMOPLAN_DATASETS_BIMANUAL_H_

#include <string>

#include "datasets/simulator.h"

namespace demoplan {

// bimanual-transfer: the tool tips of two instruments (left_x, left_y,
// left_z, right_x, right_y, right_z in m; no robot model) in a bench-top
// transfer task of four sub-tasks: the right tool picks an object up,
// carries it to a hand-over point, the left tool takes it there while the
// right one retreats, and the left tool sets it down at the place site and
// returns. One tool moves at a time. The groups' traits are drawn by the
// seed (DrawSkillTraits, tool-tip units); each session carries a rating.
SimulateResult SimulateBimanual(const SimulateOptions& options, const std::string& out_dir);

}  // namespace demoplan

#endif  // DEMOPLAN_DATASETS_BIMANUAL_H_
