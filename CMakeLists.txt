cmake_minimum_required(VERSION 3.16)
project(clic VERSION 0.1.0 LANGUAGES CXX)

# Release by default; an explicit CMAKE_BUILD_TYPE (Debug, RelWithDebInfo, ...) is respected.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CLIC_WITH_ROS "Build the ROS shell (clic_ros, nodes); needs catkin and the ROS packages" ON)
option(CLIC_BUILD_TESTS "Build the gtest suite and register it with CTest" ON)
option(CLIC_BUILD_BENCHMARKS "Build the benchmark executables (google-benchmark)" ON)
option(CLIC_SANITIZE "Instrument every target with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/sanitize.sh)" OFF)

# The sanitizers must cover every target of the project (core, sim, ROS shell, nodes, tests,
# benchmarks), including those added later, hence directory-wide options set before any target.
# RelWithDebInfo becomes -O1 -g1: a bearable speed, and line tables enough for the reports' stacks
# (full -g costs 20-70 % more compile time per file); NDEBUG is kept, so the code under test is the
# shipped code plus the checks. Other build types keep their own flags.
if(CLIC_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "CLIC_SANITIZE needs GCC or Clang (got ${CMAKE_CXX_COMPILER_ID})")
  endif()
  set(CLIC_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_compile_options(${CLIC_SANITIZE_FLAGS})
  add_link_options(${CLIC_SANITIZE_FLAGS})
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1 -DNDEBUG")
  string(TOUPPER "${CMAKE_BUILD_TYPE}" _clic_config)
  message(STATUS "clic: ASan + UBSan on; ${CMAKE_BUILD_TYPE} flags: ${CMAKE_CXX_FLAGS_${_clic_config}}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video)

# ---------------------------------------------------------------- catkin (the ROS shell only)
set(CLIC_CATKIN_COMPONENTS roscpp rosbag std_msgs std_srvs sensor_msgs geometry_msgs nav_msgs tf2_ros visualization_msgs)
if(CLIC_WITH_ROS)
  find_package(catkin REQUIRED COMPONENTS ${CLIC_CATKIN_COMPONENTS})
  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES clic_core clic_ros
    CATKIN_DEPENDS ${CLIC_CATKIN_COMPONENTS}
  )
  set(CLIC_BIN_DIR ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  enable_testing()
  set(CLIC_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
endif()

# Warnings are set per target.
function(clic_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endfunction()

# ---------------------------------------------------------------- clic_core: ROS-free
add_library(clic_core
  src/core/common/cli.cpp
  src/core/common/config.cpp
  src/core/common/log.cpp
  src/core/factor/imu_factor.cpp
  src/core/factor/lidar_factor.cpp
  src/core/factor/loss.cpp
  src/core/factor/marginalization.cpp
  src/core/factor/pose_factors.cpp
  src/core/factor/visual_factor.cpp
  src/core/estimator/health_monitor.cpp
  src/core/estimator/image_front_end.cpp
  src/core/estimator/imu_buffer.cpp
  src/core/estimator/imu_initializer.cpp
  src/core/estimator/lidar_buffer.cpp
  src/core/estimator/pose_output.cpp
  src/core/estimator/scan_mapper.cpp
  src/core/estimator/time_offset_calibrator.cpp
  src/core/estimator/imu_residual_noise.cpp
  src/core/estimator/degeneracy_monitor.cpp
  src/core/estimator/estimator.cpp
  src/core/estimator/visual_update.cpp
  src/core/estimator/visual_back_end.cpp
  src/core/estimator/window.cpp
  src/core/estimator/options_io.cpp
  src/core/estimator/output_files.cpp
  src/core/estimator/session.cpp
  src/core/estimator/sensor_clocks.cpp
  src/core/estimator/odometry_predictor.cpp
  src/core/estimator/loop_closer.cpp
  src/core/estimator/loop_update.cpp
  src/core/lidar/degeneracy.cpp
  src/core/lidar/deskew.cpp
  src/core/lidar/feature_extractor.cpp
  src/core/lidar/global_map.cpp
  src/core/lidar/free_space.cpp
  src/core/lidar/local_map.cpp
  src/core/spline/fit.cpp
  src/core/visual/camera_model.cpp
  src/core/visual/epipolar.cpp
  src/core/visual/feature_tracker.cpp
  src/core/visual/image_codec.cpp
  src/core/visual/keyframe_window.cpp
  src/core/visual/time_alignment.cpp
  src/core/visual/triangulation.cpp
  src/core/loop/loop_closure.cpp
  src/core/loop/loop_detector.cpp
  src/core/loop/pose_graph.cpp
  src/core/loop/spline_correction.cpp
)
target_include_directories(clic_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>
)
target_link_libraries(clic_core PUBLIC Eigen3::Eigen Ceres::ceres yaml-cpp PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_video)
target_include_directories(clic_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(clic_core PUBLIC $<$<CONFIG:Debug>:EIGEN_INITIALIZE_MATRICES_BY_NAN>)
set_target_properties(clic_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
clic_warnings(clic_core)
# Eigen and Ceres, precompiled once for the core and the simulator: 2-3 s of parsing each in every
# one of their ~60 files otherwise. The headers are only declarations and templates: the code made
# from each file is the same (a bag's trajectory is cmp-identical with and without).
option(CLIC_CORE_PCH "Build clic_core and clic_sim with one precompiled header of Eigen and Ceres" ON)
set(CLIC_CORE_PCH_HEADERS <algorithm> <cmath> <memory> <string> <vector> <Eigen/Dense> <ceres/ceres.h>)
if(CLIC_CORE_PCH)
  target_precompile_headers(clic_core PRIVATE ${CLIC_CORE_PCH_HEADERS})
endif()

# clic_sim: the dataset simulator (ROS-free; the bag writer is in the ROS shell).
add_library(clic_sim STATIC
  src/sim/camera.cpp
  src/sim/geometry.cpp
  src/sim/imu.cpp
  src/sim/layout.cpp
  src/sim/lidar.cpp
  src/sim/motion.cpp
  src/sim/scene.cpp
  src/sim/simulator.cpp
  src/sim/texture.cpp
)
target_link_libraries(clic_sim PUBLIC clic_core)
find_package(Threads REQUIRED)
target_link_libraries(clic_sim PRIVATE Threads::Threads)
set_target_properties(clic_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
clic_warnings(clic_sim)
if(CLIC_CORE_PCH)  # its own: clic_core's is made with clic_core_EXPORTS defined
  target_precompile_headers(clic_sim PRIVATE ${CLIC_CORE_PCH_HEADERS})
endif()

# ROS-free tools (each main() short).
add_executable(clic_spline_demo src/tools/spline_demo.cpp)
target_link_libraries(clic_spline_demo PRIVATE clic_core)
set_target_properties(clic_spline_demo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
clic_warnings(clic_spline_demo)

# ---------------------------------------------------------------- clic_ros: the ROS shell
if(CLIC_WITH_ROS)
  add_library(clic_ros
    src/ros/clic_node.cpp
    src/ros/heap_policy.cpp
    src/ros/image_conversion.cpp
    src/ros/offline_runner.cpp
    src/ros/pointcloud_conversion.cpp
    src/ros/rosconsole_sink.cpp
    src/ros/sensor_setup.cpp
  )
  target_include_directories(clic_ros PUBLIC ${catkin_INCLUDE_DIRS})
  target_link_libraries(clic_ros PUBLIC clic_core ${catkin_LIBRARIES} PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
  clic_warnings(clic_ros)

  # clic_sim_bag: the simulator's bag writer (clic_simulate and the tests; not the estimator's programs).
  add_library(clic_sim_bag STATIC src/ros/sim_bag_writer.cpp)
  target_link_libraries(clic_sim_bag PUBLIC clic_ros clic_sim PRIVATE opencv_core opencv_imgcodecs)
  set_target_properties(clic_sim_bag PROPERTIES POSITION_INDEPENDENT_CODE ON)
  clic_warnings(clic_sim_bag)

  add_executable(clic_node src/nodes/node_main.cpp)
  target_link_libraries(clic_node PRIVATE clic_ros)
  set_target_properties(clic_node PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(clic_node)

  add_executable(clic_offline src/nodes/offline_main.cpp)
  target_link_libraries(clic_offline PRIVATE clic_ros)
  set_target_properties(clic_offline PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(clic_offline)

  # docs/configuration.md, from the options' declarations (a test keeps the file up to date).
  add_executable(clic_options_doc src/nodes/options_doc_main.cpp)
  target_link_libraries(clic_options_doc PRIVATE clic_ros)
  set_target_properties(clic_options_doc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(clic_options_doc)

  add_executable(clic_simulate src/nodes/simulate_main.cpp)
  target_link_libraries(clic_simulate PRIVATE clic_sim_bag yaml-cpp)
  set_target_properties(clic_simulate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(clic_simulate)
endif()

# ---------------------------------------------------------------- tests and benchmarks
if(CLIC_BUILD_TESTS)
  add_subdirectory(test)
endif()
if(CLIC_BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()

# ---------------------------------------------------------------- install
if(CLIC_WITH_ROS)
  install(TARGETS clic_core clic_ros
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(TARGETS clic_spline_demo clic_simulate clic_offline clic_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY include/clic/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()
