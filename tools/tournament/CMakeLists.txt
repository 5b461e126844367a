# Tournaments: schedule, metrics, local / Slurm runners, reports (pitwall-tournament).
# The metrics' shadow planner (shadow.cpp) calls MctsPlanner of pitwall_agents,
# which every program links whole ($<LINK_LIBRARY:WHOLE_ARCHIVE,...>: the
# controllers register themselves); CMake refuses the same library with and
# without that feature in one link, so the consumers of this library link
# pitwall_agents themselves, whole, as they all already do.
file(GLOB TOURNAMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pitwall_tournament STATIC ${TOURNAMENT_SOURCES})
target_compile_options(pitwall_tournament PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_tournament PUBLIC pitwall_tools pitwall_parts pitwall_racing_game Threads::Threads)
