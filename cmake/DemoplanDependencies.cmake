# All find_package calls of the project. Targets below link what they use.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
find_package(SuiteSparse REQUIRED COMPONENTS CHOLMOD)
find_package(urdfdom REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(octomap REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nanoflann REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(assimp REQUIRED)

# PLplot (the report's figures, through its cairo devices) ships a
# pkg-config file only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET GLOBAL plplot)
add_library(PLplot::plplot ALIAS PkgConfig::PLPLOT)

# Spectra is header-only and ships no CMake config on Debian 12.
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsSolver.h REQUIRED)
add_library(demoplan_spectra INTERFACE)
target_include_directories(demoplan_spectra SYSTEM INTERFACE ${SPECTRA_INCLUDE_DIR})
target_link_libraries(demoplan_spectra INTERFACE Eigen3::Eigen)
add_library(Spectra::Spectra ALIAS demoplan_spectra)

# HDF5's FindHDF5 exports variables on older CMake; wrap them in one target.
add_library(demoplan_hdf5 INTERFACE)
target_include_directories(demoplan_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(demoplan_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(demoplan_hdf5 INTERFACE ${HDF5_DEFINITIONS} ${HDF5_C_DEFINITIONS})
add_library(HDF5::C ALIAS demoplan_hdf5)

# urdfdom exports plain variables.
add_library(demoplan_urdfdom INTERFACE)
target_include_directories(demoplan_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(demoplan_urdfdom INTERFACE ${urdfdom_LIBRARIES})
add_library(urdfdom::urdfdom ALIAS demoplan_urdfdom)

# octomap exports plain variables.
add_library(demoplan_octomap INTERFACE)
target_include_directories(demoplan_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(demoplan_octomap INTERFACE ${OCTOMAP_LIBRARIES})
add_library(octomap::octomap ALIAS demoplan_octomap)

if(DEMOPLAN_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_program(DEMOPLAN_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
endif()

# ROS 1 bags: rosbag_storage with the sensor_msgs message headers. Their
# catkin configs pull in ROS 2's ament through pluginlib, so the headers
# and libraries are found directly.
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_path(SENSOR_MSGS_INCLUDE_DIR sensor_msgs/JointState.h REQUIRED)
find_path(PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib REQUIRED)
find_path(CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader REQUIRED)
find_path(RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils REQUIRED)
find_path(RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils REQUIRED)
find_path(AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp REQUIRED)
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4 bz2)
  find_library(DEMOPLAN_LIB_${lib} ${lib} REQUIRED)
  list(APPEND DEMOPLAN_ROSBAG_LIBRARIES ${DEMOPLAN_LIB_${lib}})
endforeach()
add_library(demoplan_rosbag INTERFACE)
target_include_directories(demoplan_rosbag SYSTEM INTERFACE
  ${ROSBAG_INCLUDE_DIR} ${SENSOR_MSGS_INCLUDE_DIR} ${PLUGINLIB_INCLUDE_DIR}
  ${CLASS_LOADER_INCLUDE_DIR} ${RCPPUTILS_INCLUDE_DIR} ${RCUTILS_INCLUDE_DIR}
  ${AMENT_INDEX_INCLUDE_DIR})
target_link_libraries(demoplan_rosbag INTERFACE ${DEMOPLAN_ROSBAG_LIBRARIES})
add_library(demoplan::rosbag ALIAS demoplan_rosbag)
