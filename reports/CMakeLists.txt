# The report: panels and series over PLplot (PNG and SVG through cairo),
# the figures, the HTML page, and the report stage.
demoplan_library(reports
  SOURCES plot.cc figures.cc html.cc report.cc report_assessment.cc sweep_figure.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK PLplot::plplot)

demoplan_test(reports plot_test SOURCES plot_test.cc
  LINK demoplan::reports opencv_imgproc opencv_imgcodecs)
demoplan_test(reports figures_test SOURCES figures_test.cc
  LINK demoplan::testing opencv_imgproc opencv_imgcodecs)
demoplan_test(reports report_test SOURCES report_test.cc
  LINK demoplan::testing opencv_imgproc opencv_imgcodecs)
demoplan_test(reports sweep_figure_test SOURCES sweep_figure_test.cc
  LINK demoplan::reports opencv_imgproc opencv_imgcodecs)
# Headless Chromium opens a report (apt-get install chromium).
demoplan_test(reports report_browser_test SOURCES report_browser_test.cc
  LINK demoplan::testing opencv_imgproc opencv_imgcodecs)
# The tests decode the figures' PNGs with OpenCV to count pixels.
foreach(test plot_test figures_test report_test sweep_figure_test report_browser_test)
  if(TARGET reports_${test})
    target_include_directories(reports_${test} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
endforeach()
