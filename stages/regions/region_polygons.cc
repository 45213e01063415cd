#include "stages/regions/region_polygons.h"

#include <vector>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

namespace demoplan {

namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = Kernel::Point_2;
using Polygon = CGAL::Polygon_2<Kernel>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<Kernel>;
using PolygonSet = CGAL::Polygon_set_2<Kernel>;

Polygon Rectangle(int x0, int y0, int x1, int y1) {
  Polygon p;
  p.push_back(Point(x0, y0));
  p.push_back(Point(x1, y0));
  p.push_back(Point(x1, y1));
  p.push_back(Point(x0, y1));
  return p;
}

}  // namespace

void TraceRegionPolygons(Regions* regions) {
  const PlanningGrid& grid = regions->grid;
  const int count = regions->count();
  // Horizontal runs of equal labels, per region, in cell-corner coordinates.
  std::vector<std::vector<Polygon>> runs(count);
  for (int y = 0; y < grid.ny; ++y) {
    int x = 0;
    while (x < grid.nx) {
      const int label = regions->labels[grid.Index(x, y)];
      int end = x + 1;
      while (end < grid.nx && regions->labels[grid.Index(end, y)] == label) ++end;
      if (label >= 0) runs[label].push_back(Rectangle(x, y, end, y + 1));
      x = end;
    }
  }
  std::vector<Eigen::Vector2d> vertices;
  regions->ring_offsets.assign(1, 0);
  regions->ring_region.clear();
  regions->ring_hole.clear();
  const auto add_ring = [&](const Polygon& ring, int region, bool hole) {
    for (auto v = ring.vertices_begin(); v != ring.vertices_end(); ++v) {
      vertices.push_back(grid.origin +
                         grid.cell * Eigen::Vector2d(CGAL::to_double(v->x()),
                                                     CGAL::to_double(v->y())));
    }
    regions->ring_offsets.push_back(static_cast<std::int64_t>(vertices.size()));
    regions->ring_region.push_back(region);
    regions->ring_hole.push_back(hole ? 1 : 0);
  };
  for (int r = 0; r < count; ++r) {
    if (runs[r].empty()) continue;
    PolygonSet set;
    set.join(runs[r].begin(), runs[r].end());
    std::vector<PolygonWithHoles> parts;
    set.polygons_with_holes(std::back_inserter(parts));
    for (const auto& part : parts) {
      Polygon outer = part.outer_boundary();
      if (outer.orientation() != CGAL::COUNTERCLOCKWISE) outer.reverse_orientation();
      add_ring(outer, r, false);
      for (auto h = part.holes_begin(); h != part.holes_end(); ++h) {
        Polygon hole = *h;
        if (hole.orientation() != CGAL::CLOCKWISE) hole.reverse_orientation();
        add_ring(hole, r, true);
      }
    }
  }
  regions->ring_vertices.resize(static_cast<Eigen::Index>(vertices.size()), 2);
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    regions->ring_vertices.row(static_cast<Eigen::Index>(i)) = vertices[i].transpose();
  }
}

}  // namespace demoplan
