#ifndef DEMOPLAN_STAGES_REGIONS_REGION_POLYGONS_H_
#define DEMOPLAN_STAGES_REGIONS_REGION_POLYGONS_H_

#include "schemas/regions.h"

namespace demoplan {

// Outlines every region of the label grid as CGAL polygons with holes (the
// union of the region's cells, computed exactly on the integer cell
// corners) and stores the rings in regions->ring_*: outer boundaries
// counter-clockwise, holes clockwise.
void TraceRegionPolygons(Regions* regions);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_REGIONS_REGION_POLYGONS_H_
