demoplan_library(denoise
  SOURCES denoise.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK SuiteSparse::CHOLMOD TBB::tbb)

demoplan_test(denoise denoise_test SOURCES denoise_test.cc LINK demoplan::denoise)
