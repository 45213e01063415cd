demoplan_library(robot
  SOURCES robot_model.cc
  PUBLIC_LINK Eigen3::Eigen fcl
  PRIVATE_LINK demoplan::common urdfdom::urdfdom assimp::assimp)

demoplan_test(robot robot_model_test SOURCES robot_model_test.cc
  LINK demoplan::robot demoplan::common)
# The project's own robot models (datasets/robots) are always readable.
target_compile_definitions(demoplan_robot PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
