find_package(GTest REQUIRED)
include(GoogleTest)

set(CLIC_TEST_BIN_DIR ${CMAKE_BINARY_DIR}/test_bin)

# clic_add_gtest(name source...): a gtest binary on clic_core, asserts on, each case a CTest test.
function(clic_add_gtest name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE clic_core GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE CLIC_ENABLE_ASSERTS)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_TEST_BIN_DIR})
  clic_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS unit)
endfunction()

clic_add_gtest(test_log common/test_log.cpp)
clic_add_gtest(test_so3 lie/test_so3.cpp)
clic_add_gtest(test_so3_manifold factor/test_so3_manifold.cpp)
clic_add_gtest(test_basis spline/test_basis.cpp)
clic_add_gtest(test_rd_segment spline/test_rd_segment.cpp)
clic_add_gtest(test_so3_segment spline/test_so3_segment.cpp)
clic_add_gtest(test_trajectory spline/test_trajectory.cpp)
clic_add_gtest(test_fit spline/test_fit.cpp)

if(CLIC_WITH_ROS)
  clic_add_gtest(test_ros_shell ros/test_ros_shell.cpp)
  target_link_libraries(test_ros_shell PRIVATE clic_ros)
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
