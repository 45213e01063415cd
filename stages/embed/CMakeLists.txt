demoplan_library(embed
  SOURCES embed.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK TBB::tbb Spectra::Spectra)

demoplan_test(embed embed_test SOURCES embed_test.cc LINK demoplan::embed TBB::tbb)
