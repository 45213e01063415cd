# The report: a small plotting library over OpenCV, the figures, the HTML
# page, and the report stage.
demoplan_library(reports
  SOURCES plot.cc figures.cc html.cc report.cc report_assessment.cc
  PUBLIC_LINK demoplan::schemas opencv_core
  PRIVATE_LINK opencv_imgproc opencv_imgcodecs)
target_include_directories(demoplan_reports SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

if(DEMOPLAN_BUILD_TESTS)
  # A made-up run the report's tests draw from.
  demoplan_library(reports_testing SOURCES synthetic_world.cc PUBLIC_LINK demoplan::reports)
endif()
demoplan_test(reports plot_test SOURCES plot_test.cc
  LINK demoplan::reports opencv_imgproc opencv_imgcodecs)
demoplan_test(reports figures_test SOURCES figures_test.cc
  LINK demoplan::reports_testing opencv_imgproc opencv_imgcodecs)
demoplan_test(reports report_test SOURCES report_test.cc
  LINK demoplan::reports_testing opencv_imgcodecs)
