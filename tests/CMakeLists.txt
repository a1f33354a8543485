# Tests. Labels: kind (unit, mpi, gpu, validation) and area (deck, io, fluid, solid, ...).
# Serial unit tests: one Catch2 binary built from tests/unit/*.cpp, each TEST_CASE tagged
# with its area, e.g. [fluid]; catch_discover_tests turns tags into ctest labels.
find_package(Catch2 2 REQUIRED)

file(GLOB AMALGAM_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(amalgam_unit_tests ${AMALGAM_UNIT_TESTS} ${CMAKE_CURRENT_SOURCE_DIR}/main_serial.cpp)
target_link_libraries(amalgam_unit_tests PRIVATE amalgam::core Catch2::Catch2)
target_compile_definitions(amalgam_unit_tests PRIVATE
  AMALGAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AMALGAM_BINARY_DIR="${CMAKE_BINARY_DIR}"
  AMALGAM_EXE="$<TARGET_FILE:amalgam>")
add_dependencies(amalgam_unit_tests amalgam)

# One ctest entry per area tag, labelled `unit` and the area, so `ctest -L fluid` picks it.
# Every TEST_CASE must carry exactly one of these area tags; `unit.untagged` fails otherwise.
set(AMALGAM_TEST_AREAS deck io fluid solid phasefield thermal petsc study stability core)
foreach(area ${AMALGAM_TEST_AREAS})
  add_test(NAME unit.${area} COMMAND amalgam_unit_tests "[${area}]"
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set_tests_properties(unit.${area} PROPERTIES LABELS "unit;${area}" TIMEOUT 600)
endforeach()
set(_amalgam_not_areas "")
foreach(area ${AMALGAM_TEST_AREAS})
  string(APPEND _amalgam_not_areas "~[${area}]")
endforeach()
add_test(NAME unit.untagged COMMAND amalgam_unit_tests "${_amalgam_not_areas}" --list-test-names-only)
set_tests_properties(unit.untagged PROPERTIES LABELS unit FAIL_REGULAR_EXPRESSION "[A-Za-z]")

# Shell/Python driven tests (validation runs, pvpython checks) live in tests/*.cmake files.
file(GLOB AMALGAM_TEST_MODULES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(m ${AMALGAM_TEST_MODULES})
  include(${m})
endforeach()
