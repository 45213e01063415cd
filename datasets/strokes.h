#ifndef DEMOPLAN_DATASETS_STROKES_H_
#define DEMOPLAN_DATASETS_STROKES_H_

#include <string>
#include <vector>

#include "datasets/simulator.h"

namespace demoplan {

// The shapes of the `strokes` scenario.
const std::vector<std::string>& StrokeShapes();

// The `strokes` scenario: 2-D handwriting-like pen strokes of one shape
// (options.shape), options.stroke_sessions demonstrations, every one ending
// at the same goal point (the origin). Human variation: where along the
// shape and how far off it the stroke starts, the speed profile (a
// minimum-jerk sweep under a random time warp), pauses, and tremor that
// fades as the pen lands on the goal. Channels pen_x, pen_y (m); no robot
// model (the ball model plans on them).
SimulateResult SimulateStrokes(const SimulateOptions& options, const std::string& out_dir);

}  // namespace demoplan

#endif  // DEMOPLAN_DATASETS_STROKES_H_
