demoplan_library(embed
  SOURCES embed.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK TBB::tbb Spectra::Spectra)
