# Unit tests: one doctest executable per tests/unit/test_*.cpp.
# Integration tests (real processes over DDS): tests/integration/test_*.cpp.
include(doctest)
# doctest's main, compiled once and linked into every test executable.
add_library(pitwall_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(pitwall_doctest_main PUBLIC doctest::doctest)
# ctest's time limits, in seconds, grow with the sanitizers' slowdown (ASan
# and UBSan about 3x, TSan up to 10x); no assertion of a test changes.
if(PITWALL_SANITIZE MATCHES "thread")
  set(PITWALL_TIMEOUT_SCALE 10)
elseif(PITWALL_SANITIZE)
  set(PITWALL_TIMEOUT_SCALE 3)
else()
  set(PITWALL_TIMEOUT_SCALE 1)
endif()
math(EXPR INTEGRATION_TIMEOUT "300 * ${PITWALL_TIMEOUT_SCALE}")
# Tests of lower layers link only those layers, so each builds on its own.
set(LIBS_test_track pitwall_common)
set(LIBS_test_track_author pitwall_common)
set(LIBS_test_track_generator pitwall_common)
set(LIBS_test_polyline_contact pitwall_common)
set(LIBS_test_rules pitwall_common)
set(LIBS_test_physics pitwall_physics)
set(LIBS_test_referee pitwall_sim)
set(LIBS_test_track_info pitwall_common)
set(LIBS_test_integrity pitwall_common)
set(LIBS_test_dds_security pitwall_common)
set(LIBS_test_fuzz_inputs pitwall_fuzz_targets)  # it brings the whole agent side once
set(LIBS_test_reject_notices pitwall_sim)
set(LIBS_test_control_desk pitwall_sim)
set(LIBS_test_agent_watch pitwall_sim)
set(LIBS_test_recorder pitwall_sim)
set(LIBS_test_scheduling pitwall_common)
set(LIBS_test_enum_names pitwall_common)
set(LIBS_test_cli pitwall_common)
set(LIBS_ALL pitwall_sim "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>" pitwall_tools)

file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(${name} PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(DEFINED LIBS_${name})
    target_link_libraries(${name} PRIVATE ${LIBS_${name}} pitwall_doctest_main)
  else()
    target_link_libraries(${name} PRIVATE ${LIBS_ALL} pitwall_doctest_main)
  endif()
  # Label `layers`: the tests below the agent side (test_fuzz_inputs's targets bring it in).
  if(DEFINED LIBS_${name} AND NOT name STREQUAL "test_fuzz_inputs")
    doctest_discover_tests(${name} TEST_PREFIX "unit.${name}." PROPERTIES LABELS layers)
    list(APPEND LAYER_TESTS ${name})
  else()
    doctest_discover_tests(${name} TEST_PREFIX "unit.${name}.")
  endif()
  list(APPEND TEST_EXECUTABLES ${name})
endforeach()

# tests/unit/<lib>/test_*.cpp link only pitwall_<lib> (the library of that folder).
file(GLOB LIB_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*/test_*.cpp)
foreach(src ${LIB_TESTS})
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(lib ${dir} NAME)
  set(name "${lib}_${name}")
  if(NOT TARGET pitwall_${lib})
    message(WARNING "${src}: no library pitwall_${lib}; test skipped")
    continue()
  endif()
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(${name} PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE pitwall_${lib} pitwall_doctest_main)
  list(APPEND TEST_EXECUTABLES ${name})
  if(lib STREQUAL "train" OR lib STREQUAL "poca")  # these link the whole agent side (and libtorch)
    doctest_discover_tests(${name} TEST_PREFIX "unit.${lib}.${name}.")
  else()
    doctest_discover_tests(${name} TEST_PREFIX "unit.${lib}.${name}." PROPERTIES LABELS layers)
    list(APPEND LAYER_TESTS ${name})
  endif()
endforeach()

file(GLOB INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_*.cpp)
foreach(src ${INTEGRATION_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(${name} PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PITWALL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE pitwall_tools pitwall_sim pitwall_doctest_main)
  add_dependencies(${name} pitwall-server pitwall-agent pitwall-inject pitwall-render)
  doctest_discover_tests(${name} TEST_PREFIX "integration.${name}." PROPERTIES RUN_SERIAL TRUE TIMEOUT ${INTEGRATION_TIMEOUT})
  list(APPEND TEST_EXECUTABLES ${name})
endforeach()

# doctest_discover_tests reads the test case names as a CMake list, so a
# name with ';' becomes two tests that match no case and pass without running
# it: such names are refused here (',' is escaped and works).
foreach(src ${UNIT_TESTS} ${LIB_TESTS} ${INTEGRATION_TESTS})
  file(STRINGS ${src} names_with_semicolon REGEX "TEST_CASE\\(\"[^\"]*;")
  if(names_with_semicolon)
    message(FATAL_ERROR "${src}: a TEST_CASE name has ';', which ctest would never run: ${names_with_semicolon}")
  endif()
endforeach()

target_link_libraries(test_tournament PRIVATE pitwall_tournament "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>")
add_dependencies(test_tournament pitwall-tournament)
add_dependencies(test_generalise pitwall-generalise)
target_link_libraries(test_tournament_metrics PRIVATE pitwall_tournament)
target_link_libraries(test_tournament_schedule PRIVATE pitwall_tournament)
target_link_libraries(test_slurm PRIVATE pitwall_tournament)

# The web view in a real browser (tests/browser/).
add_subdirectory(browser)
if(TARGET test_view)
  add_dependencies(test_view pitwall-view)
endif()
if(TARGET test_outside_agent)
  add_dependencies(test_outside_agent pitwall-race pitwall-tournament pitwall-c-agent)
endif()
if(TARGET test_limits)
  target_link_libraries(test_limits PRIVATE pitwall_tournament)
endif()

# Everything ctest runs and nothing more (tools/test.sh builds only this in
# its ASan + UBSan folder): every test executable, the programs the
# integration tests start (their add_dependencies above) and those the
# browser test starts.
add_custom_target(pitwall-tests)
add_dependencies(pitwall-tests ${TEST_EXECUTABLES})
foreach(program pitwall-server pitwall-agent pitwall-view)
  if(TARGET ${program})
    add_dependencies(pitwall-tests ${program})
  endif()
endforeach()
# The unit tests of the layers below the agent side (each links only its
# own libraries: LIBS_test_* above and tests/unit/<lib>/), ctest label
# `layers`: CI's default sanitizer pass (tools/test.sh) builds and runs these.
add_custom_target(pitwall-tests-layers)
add_dependencies(pitwall-tests-layers ${LAYER_TESTS})
