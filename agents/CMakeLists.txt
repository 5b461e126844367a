# Agent runtime (planner + control threads), controller registry and the
# controllers; and the agent process.
file(GLOB_RECURSE AGENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER AGENT_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(pitwall_agents STATIC ${AGENT_SOURCES})
target_compile_options(pitwall_agents PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_agents PUBLIC pitwall_common)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(pitwall-agent main.cpp)
  target_compile_options(pitwall-agent PRIVATE ${PITWALL_WARNINGS})
  # Controllers register themselves from static initialisers: keep them all.
  target_link_libraries(pitwall-agent PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>" CLI11::CLI11)
endif()
