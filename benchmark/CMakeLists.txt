find_package(benchmark REQUIRED)

# Benchmarks print figures; they are never CTest tests (no gate on wall time).
function(clic_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE clic_core benchmark::benchmark)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CLIC_BIN_DIR})
  clic_warnings(${name})
endfunction()

clic_add_benchmark(clic_bench_spline bench_spline.cpp)
