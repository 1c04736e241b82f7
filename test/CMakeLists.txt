find_package(GTest REQUIRED)
include(GoogleTest)

set(CLIC_TEST_BIN_DIR ${CMAKE_BINARY_DIR}/test_bin)
# Builds the binaries of the unit label only (scripts/test.sh --quick).
add_custom_target(clic_unit_tests)

# The test binaries' own code (the cases, the simulator-facing helpers, the header templates they
# instantiate) at -O1 in a Release build: 20-30 % less compile time than -O3 per file (the heaviest,
# test_autodiff_twins.cpp 30 -> 24 s, test_robustness.cpp 25 -> 17 s), no effect on what is tested:
# the libraries (clic_core, clic_sim, clic_ros) keep the release flags, and without -ffast-math the
# same IEEE arithmetic comes out of either level. Empty: the build type's flags.
set(CLIC_TEST_OPT_FLAGS "-O1" CACHE STRING "Extra optimization flags of the gtest binaries' own sources in Release builds")

# clic_test_flags(target): what every gtest source compiles with (asserts on, where the shipped
# configs are, CLIC_TEST_OPT_FLAGS, the warnings) -- the binaries and the PCH they share alike.
function(clic_test_flags target)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE CLIC_ENABLE_ASSERTS CLIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(CLIC_TEST_OPT_FLAGS)
    separate_arguments(_clic_test_opt UNIX_COMMAND "${CLIC_TEST_OPT_FLAGS}")
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:${_clic_test_opt}>)
  endif()
  clic_warnings(${target})
endfunction()

# One precompiled header for every gtest binary: the headers most of them include (gtest, Eigen,
# Ceres, the session, the simulator) are 60-70 % of a test file's compile time when parsed anew in
# each of the ~60 files (test_clio.cpp: 20.8 s, of which its includes alone 13.4 s). Built once in
# clic_test_pch with the tests' flags and definitions; GCC falls back to parsing the header text
# wherever the flags differ, so a mismatch costs time, never correctness.
# CLIC_TEST_PCH=OFF: each file parses its own includes (checks that every test includes what it uses).
option(CLIC_TEST_PCH "Build the gtest binaries with one shared precompiled header" ON)
if(CLIC_TEST_PCH)
  add_library(clic_test_pch OBJECT support/pch.cpp)
  clic_test_flags(clic_test_pch)
  target_link_libraries(clic_test_pch PRIVATE clic_core clic_sim GTest::gmock GTest::gtest)
  target_precompile_headers(clic_test_pch PRIVATE
    <algorithm> <cmath> <cstdio> <map> <memory> <random> <string> <vector>
    <gtest/gtest.h> <Eigen/Dense> <ceres/ceres.h>
    [["clic/estimator/options_io.h"]] [["clic/sim/simulator.h"]])
endif()

# clic_add_gtest(name source...): a gtest binary on clic_core, asserts on, each case a CTest test,
# labelled by the folder of its first source: integration/ (simulated sequences through the
# estimator, seconds to a minute each; linked with clic_sim) -> integration; ros/ (the ROS shell)
# -> ros; else unit (no sequence, well under a second each). `scripts/test.sh --quick` runs the unit label.
function(clic_add_gtest name)
  list(GET ARGN 0 first_source)
  if(first_source MATCHES "^integration/")
    set(label integration)
  elseif(first_source MATCHES "^ros/")
    set(label ros)
  else()
    set(label unit)
  endif()
  add_executable(${name} ${ARGN})
  clic_test_flags(${name})
  target_link_libraries(${name} PRIVATE clic_core GTest::gmock GTest::gtest_main)
  if(label STREQUAL "integration")  # a simulated sequence through a shipped config
    target_link_libraries(${name} PRIVATE clic_sim)
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_TEST_BIN_DIR})
  if(CLIC_TEST_PCH)
    target_precompile_headers(${name} REUSE_FROM clic_test_pch)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${label})
  if(label STREQUAL "unit")
    add_dependencies(clic_unit_tests ${name})
  endif()
endfunction()

clic_add_gtest(test_log common/test_log.cpp)
clic_add_gtest(test_config common/test_config.cpp)
clic_add_gtest(test_option_table common/test_option_table.cpp)
clic_add_gtest(test_gyro common/test_gyro.cpp)
clic_add_gtest(test_imu_initializer estimator/test_imu_initializer.cpp)
clic_add_gtest(test_imu_residual_noise estimator/test_imu_residual_noise.cpp)
clic_add_gtest(test_bad_imu estimator/test_bad_imu.cpp)
clic_add_gtest(test_degeneracy_monitor estimator/test_degeneracy_monitor.cpp)
clic_add_gtest(test_message_cache common/test_message_cache.cpp)
clic_add_gtest(test_feature_extractor lidar/test_feature_extractor.cpp)
clic_add_gtest(test_local_map lidar/test_local_map.cpp)
clic_add_gtest(test_free_space lidar/test_free_space.cpp)
target_link_libraries(test_free_space PRIVATE clic_sim)
clic_add_gtest(test_global_map lidar/test_global_map.cpp)
clic_add_gtest(test_deskew lidar/test_deskew.cpp)
clic_add_gtest(test_degeneracy lidar/test_degeneracy.cpp)
clic_add_gtest(test_so3 lie/test_so3.cpp)
clic_add_gtest(test_so3_manifold factor/test_so3_manifold.cpp)
clic_add_gtest(test_basis spline/test_basis.cpp)
clic_add_gtest(test_rd_segment spline/test_rd_segment.cpp)
clic_add_gtest(test_so3_segment spline/test_so3_segment.cpp)
clic_add_gtest(test_trajectory spline/test_trajectory.cpp)
clic_add_gtest(test_fit spline/test_fit.cpp)
clic_add_gtest(test_camera_model visual/test_camera_model.cpp)
clic_add_gtest(test_lidar_factor factor/test_lidar_factor.cpp)
clic_add_gtest(test_imu_factor factor/test_imu_factor.cpp)
clic_add_gtest(test_pose_factors factor/test_pose_factors.cpp)
clic_add_gtest(test_visual_factor factor/test_visual_factor.cpp)
clic_add_gtest(test_marginalization factor/test_marginalization.cpp)
clic_add_gtest(test_autodiff_twins factor/test_autodiff_twins.cpp)
clic_add_gtest(test_factor_blocks factor/test_factor_blocks.cpp)
clic_add_gtest(test_pose_graph loop/test_pose_graph.cpp)
clic_add_gtest(test_spline_correction loop/test_spline_correction.cpp)
clic_add_gtest(test_loop_detector loop/test_loop_detector.cpp)
clic_add_gtest(test_sim_scene sim/test_scene.cpp)
target_link_libraries(test_sim_scene PRIVATE clic_sim)
clic_add_gtest(test_sim_sensors sim/test_sensors.cpp)
target_link_libraries(test_sim_sensors PRIVATE clic_sim)
clic_add_gtest(test_sim_world sim/test_world.cpp)
target_link_libraries(test_sim_world PRIVATE clic_sim)
clic_add_gtest(test_keyframe_window visual/test_keyframe_window.cpp)
clic_add_gtest(test_epipolar visual/test_epipolar.cpp)
clic_add_gtest(test_time_alignment visual/test_time_alignment.cpp)
clic_add_gtest(test_tracker_on_renders visual/test_tracker_on_renders.cpp)
target_link_libraries(test_tracker_on_renders PRIVATE clic_sim)
clic_add_gtest(test_clio integration/test_clio.cpp)
clic_add_gtest(test_visual_outliers integration/test_visual_outliers.cpp)
clic_add_gtest(test_tracker_before_init integration/test_tracker_before_init.cpp)
clic_add_gtest(test_degeneracy_runs integration/test_degeneracy.cpp)
clic_add_gtest(test_moving_objects integration/test_moving_objects.cpp)
clic_add_gtest(test_clic integration/test_clic.cpp)
target_link_libraries(test_clic PRIVATE opencv_imgcodecs)
clic_add_gtest(test_time_offsets integration/test_time_offsets.cpp)
clic_add_gtest(test_odometry integration/test_odometry.cpp)
clic_add_gtest(test_robustness integration/test_robustness.cpp)

if(CLIC_WITH_ROS)
  clic_add_gtest(test_ros_shell ros/test_ros_shell.cpp)
  target_link_libraries(test_ros_shell PRIVATE clic_ros)
  clic_add_gtest(test_pointcloud_conversion ros/test_pointcloud_conversion.cpp)
  target_link_libraries(test_pointcloud_conversion PRIVATE clic_sim_bag)
  # The libFuzzer targets of the conversions (scripts/fuzz) built with gcc and replayed on the seed
  # corpus and fixed-seed mutations of it; --write-seeds DIR re-makes ros/fuzz/corpus/NAME.
  foreach(name pointcloud2 imu)
    add_executable(fuzz_${name}_replay ros/fuzz/replay_main.cpp ros/fuzz/fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name}_replay PRIVATE clic_ros)
    target_compile_definitions(fuzz_${name}_replay PRIVATE CLIC_ENABLE_ASSERTS)
    set_target_properties(fuzz_${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_TEST_BIN_DIR})
    clic_warnings(fuzz_${name}_replay)
    add_test(NAME fuzz_${name}_replay COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/ros/fuzz/corpus/${name})
    set_tests_properties(fuzz_${name}_replay PROPERTIES LABELS ros)
  endforeach()
  clic_add_gtest(test_shipped_configs ros/test_shipped_configs.cpp)
  target_link_libraries(test_shipped_configs PRIVATE clic_ros)
  target_compile_definitions(test_shipped_configs PRIVATE CLIC_OPTIONS_DOC="$<TARGET_FILE:clic_options_doc>")
  add_dependencies(test_shipped_configs clic_options_doc)
  clic_add_gtest(test_image_conversion ros/test_image_conversion.cpp)
  target_link_libraries(test_image_conversion PRIVATE clic_ros opencv_imgcodecs)
  clic_add_gtest(test_sim_bag ros/test_sim_bag.cpp)
  target_link_libraries(test_sim_bag PRIVATE clic_sim_bag opencv_imgcodecs)
endif()

# The ROS-free core must stay ROS-free.
add_test(NAME ros_include_boundary
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_ros_includes.sh ${PROJECT_SOURCE_DIR})
add_test(NAME ros_include_boundary_detects_leaks
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_ros_includes_selftest.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_ros_includes.sh)
set_tests_properties(ros_include_boundary ros_include_boundary_detects_leaks PROPERTIES LABELS lint)

# The demo runs and reports a tight fit on its built-in motion.
add_test(NAME spline_demo_runs COMMAND clic_spline_demo --out ${CMAKE_BINARY_DIR}/spline_demo.tum)
set_tests_properties(spline_demo_runs PROPERTIES LABELS tool
  PASS_REGULAR_EXPRESSION "wrote .*spline_demo.tum")

# The user's entry point works: rosrun finds the demo after sourcing scripts/env.sh. (rosrun skips
# executables under <package>/build/, hence the default build directory _build/.)
if(CLIC_WITH_ROS)
  add_test(NAME rosrun_finds_demo
    COMMAND env CLIC_BUILD_DIR=${CMAKE_BINARY_DIR} bash -c
            "source ${PROJECT_SOURCE_DIR}/scripts/env.sh && rosrun clic clic_spline_demo --dt 0.05")
  set_tests_properties(rosrun_finds_demo PROPERTIES LABELS tool PASS_REGULAR_EXPRESSION "fit residual")
endif()

# Python tools (scripts/evaluate, scripts/benchmark).
add_subdirectory(scripts)

# OpenCV cross-checks of the camera models (the test only; clic_core does not use OpenCV).
find_package(OpenCV REQUIRED COMPONENTS core calib3d ccalib)
target_link_libraries(test_camera_model PRIVATE ${OpenCV_LIBS})
target_include_directories(test_camera_model SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(test_camera_model PRIVATE CLIC_TEST_WITH_OPENCV)

# The simulator's command line: help, clear errors, and a complete output folder.
if(CLIC_WITH_ROS)
  add_test(NAME simulate_cli_help COMMAND clic_simulate --help)
  add_test(NAME simulate_cli_rejects_unknown_layout
    COMMAND clic_simulate --layout kitti --scene hall --motion drone --out ${CMAKE_BINARY_DIR}/sim_bad)
  add_test(NAME simulate_cli_rejects_missing_option COMMAND clic_simulate --layout lvi --scene hall)
  add_test(NAME simulate_cli_writes_a_dataset
    COMMAND env CLIC_BUILD_DIR=${CMAKE_BINARY_DIR} bash -c
      "rm -rf sim_cli && bash ${PROJECT_SOURCE_DIR}/scripts/simulate --layout lvi --scene open_field --motion vehicle --duration 3 --no-camera --out sim_cli && ls sim_cli && bash ${PROJECT_SOURCE_DIR}/scripts/evaluate sim_cli/ground_truth.tum sim_cli/ground_truth.tum"
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(simulate_cli_help PROPERTIES LABELS tool PASS_REGULAR_EXPRESSION "--layout VALUE")
  set_tests_properties(simulate_cli_rejects_unknown_layout PROPERTIES LABELS tool
    PASS_REGULAR_EXPRESSION "unknown layout 'kitti' \\(expected lvi, viral or ncd\\)")
  set_tests_properties(simulate_cli_rejects_missing_option PROPERTIES LABELS tool
    PASS_REGULAR_EXPRESSION "missing required option --motion")
  set_tests_properties(simulate_cli_writes_a_dataset PROPERTIES LABELS tool
    PASS_REGULAR_EXPRESSION "calibration.yaml.*ground_truth.tum.*sequence.bag.*simulation.yaml.*translation rmse +0.0000 m")
endif()

# clic_offline end to end on a short simulated bag (outputs, APE, error messages).
if(CLIC_WITH_ROS)
  add_test(NAME offline_end_to_end
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/offline_end_to_end.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
            ${CMAKE_BINARY_DIR}/offline_e2e)
  set_tests_properties(offline_end_to_end PROPERTIES LABELS integration TIMEOUT 600)
endif()

# clic_node live with its own roscore: rates, path, tf, live == offline, Ctrl-C outputs.
if(CLIC_WITH_ROS)
  add_test(NAME node_live
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ros/node_live_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
            ${CMAKE_BINARY_DIR}/node_live)
  set_tests_properties(node_live PROPERTIES LABELS "integration;ros" TIMEOUT 600)
endif()
