# Command-line tools: launcher, renderer, benchmark, fault injector,
# tournaments (tools/tournament/ library), training (tools/train/).
file(GLOB TOOL_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
add_library(pitwall_tools STATIC ${TOOL_LIB_SOURCES})
target_compile_options(pitwall_tools PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_tools PUBLIC pitwall_common)
add_subdirectory(tournament)
add_subdirectory(train)
add_subdirectory(view)
add_subdirectory(track)

file(GLOB TOOL_MAINS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pitwall-*.cpp)
foreach(src ${TOOL_MAINS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${PITWALL_WARNINGS})
  target_link_libraries(${name} PRIVATE pitwall_tools pitwall_sim "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>" CLI11::CLI11)
endforeach()
target_link_libraries(pitwall-tournament PRIVATE pitwall_tournament)

# Benchmarks register themselves from tools/bench/bench_*.cpp.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
target_sources(pitwall-bench PRIVATE ${BENCH_SOURCES})
target_compile_definitions(pitwall-bench PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(pitwall-bench PRIVATE pitwall_tournament)

# pitwall-keys (tools/keys/): a race's DDS Security keystore, beside the binaries.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/keys/pitwall-keys ${CMAKE_BINARY_DIR}/bin/pitwall-keys COPYONLY)
