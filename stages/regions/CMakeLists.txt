demoplan_library(regions
  SOURCES regions.cc region_map.cc region_polygons.cc grid_geometry.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK CGAL::CGAL)

demoplan_test(regions regions_test SOURCES regions_test.cc regions_png.cc
  LINK demoplan::regions demoplan::safeset opencv_core opencv_imgproc opencv_imgcodecs)

# Debug pictures of a stored decomposition (not installed; the report draws
# the real figures).
if(DEMOPLAN_BUILD_TESTS)
  add_executable(demoplan_regions_png regions_png_main.cc regions_png.cc)
  target_link_libraries(demoplan_regions_png PRIVATE demoplan::regions opencv_core
    opencv_imgproc opencv_imgcodecs)
endif()
