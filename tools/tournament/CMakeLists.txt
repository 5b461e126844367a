# Tournaments: schedule, metrics, local / Slurm runners, reports (pitwall-tournament).
file(GLOB TOURNAMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pitwall_tournament STATIC ${TOURNAMENT_SOURCES})
target_compile_options(pitwall_tournament PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_tournament PUBLIC pitwall_tools pitwall_parts Threads::Threads)
