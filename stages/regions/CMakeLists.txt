demoplan_library(regions
  SOURCES regions.cc region_map.cc region_polygons.cc grid_geometry.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK CGAL::CGAL)
