demoplan_library(assess
  SOURCES assess.cc
  PUBLIC_LINK demoplan::schemas demoplan::neighbours demoplan::embed demoplan::residual)

demoplan_test(assess assess_test SOURCES assess_test.cc
  LINK demoplan::assess demoplan::ingest demoplan::denoise)
