# Embedding and residual variance against scikit-learn and brute force.
demoplan_test(oracle isomap_oracle_test SOURCES isomap_oracle_test.cc
  LINK demoplan::embed demoplan::residual demoplan::neighbours)
demoplan_test(oracle landmark_accuracy_test SOURCES landmark_accuracy_test.cc
  LINK demoplan::embed demoplan::residual demoplan::neighbours)
demoplan_test(oracle default_dataset_test SOURCES default_dataset_test.cc
  LINK demoplan::ingest demoplan::denoise demoplan::neighbours demoplan::embed demoplan::residual)
demoplan_test(oracle stisomap_geodesics_test SOURCES stisomap_geodesics_test.cc
  LINK demoplan::embed demoplan::neighbours)
demoplan_test(oracle assess_oracle_test SOURCES assess_oracle_test.cc
  LINK demoplan::assess demoplan_skill_sweep nlohmann_json::nlohmann_json)
demoplan_test(oracle st_definition_test SOURCES st_definition_test.cc
  LINK demoplan::datasets demoplan::ingest demoplan::denoise demoplan::neighbours TBB::tbb)
