demoplan_library(residual
  SOURCES residual.cc
  PUBLIC_LINK demoplan::schemas demoplan::embed
  PRIVATE_LINK TBB::tbb)

demoplan_test(residual residual_test SOURCES residual_test.cc LINK demoplan::residual)
