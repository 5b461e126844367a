# Fuzz targets (targets.h): the target functions as a library, built in every
# build (tests/unit/test_fuzz_inputs.cpp runs the committed corpora and
# regression inputs through them), and with -DPITWALL_FUZZ=ON one libFuzzer
# executable per target, fuzz_<name> (tools/fuzz.sh runs them).
add_library(pitwall_fuzz_targets STATIC targets.cpp text_targets.cpp file_targets.cpp wire_targets.cpp)
target_compile_options(pitwall_fuzz_targets PRIVATE ${PITWALL_WARNINGS})
target_compile_definitions(pitwall_fuzz_targets PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(pitwall_fuzz_targets PUBLIC pitwall_tournament pitwall_view pitwall_sim pitwall_tools
                      "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>")

set(PITWALL_FUZZ_TARGETS race_config track tournament_spec replay replay_view record server_wire agent_wire)
if(PITWALL_FUZZ)
  foreach(t ${PITWALL_FUZZ_TARGETS})
    add_executable(fuzz_${t} main.cpp)
    target_compile_options(fuzz_${t} PRIVATE ${PITWALL_WARNINGS})
    target_compile_definitions(fuzz_${t} PRIVATE PITWALL_FUZZ_TARGET=${t})
    target_link_libraries(fuzz_${t} PRIVATE pitwall_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    list(APPEND fuzz_executables fuzz_${t})
  endforeach()
  add_custom_target(fuzz DEPENDS ${fuzz_executables})
endif()
