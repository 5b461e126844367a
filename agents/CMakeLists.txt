# Agent side. Planning and control libraries, each in its own folder and
# knowing nothing of the agent process:
#   mcts/         generic Monte Carlo tree search over any turn-based game
#   racing_game/  the paper's discrete racing game (a game for mcts/)
#   lq/           N-player feedback Nash LQ game solver (matrices only)
#   lq_game/      the paper's low-level LQ racing game (karts -> matrices)
#   parts/        controller parts: the plan reader, target sources
# and the agent runtime (planner + control threads), the controller registry,
# the controllers (controllers/) and the agent process.
foreach(lib mcts racing_game lq lq_game parts policy)
  add_subdirectory(${lib})
endforeach()

file(GLOB AGENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cpp)
list(FILTER AGENT_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(pitwall_agents STATIC ${AGENT_SOURCES})
target_compile_options(pitwall_agents PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_agents PUBLIC pitwall_common)
# Trained policies (mcts-rl, fixed-rl, e2e) are looked up here unless a param or
# $PITWALL_POLICY_DIR says otherwise.
target_compile_definitions(pitwall_agents PRIVATE PITWALL_POLICY_DIR="${PROJECT_SOURCE_DIR}/policies")
target_link_libraries(pitwall_agents PUBLIC pitwall_mcts pitwall_racing_game pitwall_lq pitwall_lq_game pitwall_parts pitwall_policy)

add_executable(pitwall-agent main.cpp)
target_compile_options(pitwall-agent PRIVATE ${PITWALL_WARNINGS})
# Controllers register themselves from static initialisers: keep them all.
target_link_libraries(pitwall-agent PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,pitwall_agents>" CLI11::CLI11)
