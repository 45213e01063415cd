# Embedding and residual variance against scikit-learn and brute force.
demoplan_test(oracle isomap_oracle_test SOURCES isomap_oracle_test.cc
  LINK demoplan::embed demoplan::residual demoplan::neighbours)
demoplan_test(oracle landmark_accuracy_test SOURCES landmark_accuracy_test.cc
  LINK demoplan::embed demoplan::residual demoplan::neighbours)
