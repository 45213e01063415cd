demoplan_library(assess
  SOURCES assess.cc features.cc model.cc score_sessions.cc statistics.cc supervised.cc
  PUBLIC_LINK demoplan::schemas demoplan::neighbours demoplan::embed demoplan::residual demoplan::denoise
  PRIVATE_LINK TBB::tbb nanoflann::nanoflann Spectra::Spectra)

demoplan_test(assess assess_test SOURCES assess_test.cc
  LINK demoplan::assess demoplan::ingest demoplan::denoise)
demoplan_test(assess features_test SOURCES features_test.cc LINK demoplan::assess)
