demoplan_library(embed
  SOURCES embed.cc block_krylov.cc packed_paths.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK TBB::tbb)

demoplan_test(embed embed_test SOURCES embed_test.cc LINK demoplan::embed TBB::tbb)
demoplan_test(embed block_krylov_test SOURCES block_krylov_test.cc LINK demoplan::embed)
demoplan_test(embed packed_paths_test SOURCES packed_paths_test.cc LINK demoplan::embed)
