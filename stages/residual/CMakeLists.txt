demoplan_library(residual
  SOURCES residual.cc
  PUBLIC_LINK demoplan::schemas demoplan::embed
  PRIVATE_LINK TBB::tbb)

demoplan_test(residual residual_test SOURCES residual_test.cc LINK demoplan::residual)
# AddChunk's sums give the same bytes on every vector unit: no contraction
# of a * b + c into one rounding, and sqrt without errno so that it vectorises.
target_compile_options(demoplan_residual PRIVATE -ffp-contract=off -fno-math-errno)
