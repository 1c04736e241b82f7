# Python tool tests (scripts/evaluate, scripts/benchmark): one CTest test per unittest module, run
# with the project's Python (scripts/env.sh: CLIC_PYTHON sees evo and Debian's ROS modules).
foreach(module evaluate benchmark drift)
  add_test(NAME py_${module}
    COMMAND env CLIC_BUILD_DIR=${CMAKE_BINARY_DIR} bash -c
            "source \"${PROJECT_SOURCE_DIR}/scripts/env.sh\" && exec \"$CLIC_PYTHON\" -m unittest -v test_${module}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(py_${module} PROPERTIES LABELS tool TIMEOUT 300)
endforeach()
