# Unit tests: one doctest executable per tests/unit/test_*.cpp.
# Integration tests (real processes over DDS): tests/integration/test_*.cpp.
include(doctest)
# Tests of lower layers link only those layers, so each builds on its own.
set(LIBS_test_track pitwall_common)
set(LIBS_test_rules pitwall_common)
set(LIBS_test_physics pitwall_physics)
set(LIBS_test_referee pitwall_sim)
set(LIBS_ALL pitwall_sim "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>" pitwall_tools)

file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp)
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(${name} PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(DEFINED LIBS_${name})
    target_link_libraries(${name} PRIVATE ${LIBS_${name}} doctest::doctest)
  else()
    target_link_libraries(${name} PRIVATE ${LIBS_ALL} doctest::doctest)
  endif()
  doctest_discover_tests(${name} TEST_PREFIX "unit.${name}.")
endforeach()

file(GLOB INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_*.cpp)
foreach(src ${INTEGRATION_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp)
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(${name} PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PITWALL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE pitwall_tools pitwall_sim doctest::doctest)
  doctest_discover_tests(${name} TEST_PREFIX "integration.${name}." PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
endforeach()
