find_package(benchmark REQUIRED)

# Benchmarks print figures; they are never CTest tests (no gate on wall time). Not in `all`: the
# target clic_benchmarks builds them (scripts/build.sh with no --target does; the test command
# does not).
add_custom_target(clic_benchmarks)
function(clic_add_benchmark name)
  add_executable(${name} EXCLUDE_FROM_ALL ${ARGN})
  add_dependencies(clic_benchmarks ${name})
  target_link_libraries(${name} PRIVATE clic_core benchmark::benchmark)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(${name})
endfunction()

clic_add_benchmark(clic_bench_spline bench_spline.cpp)

# Analytic factors against their automatic-differentiation twins (which live in test/ only).
clic_add_benchmark(clic_bench_factors bench_factors.cpp)
target_include_directories(clic_bench_factors PRIVATE ${PROJECT_SOURCE_DIR}/test)
