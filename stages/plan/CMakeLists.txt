demoplan_library(plan
  SOURCES plan.cc
  PUBLIC_LINK demoplan::schemas demoplan::lift demoplan::regions Eigen3::Eigen)

demoplan_test(plan plan_test SOURCES plan_test.cc LINK demoplan::plan)
