# The paper's discrete racing game (a game for agents/mcts) and the tactical
# planner that solves it with MCTS and turns the answer into a proto::Plan.
add_library(pitwall_racing_game STATIC game.cpp from_state.cpp planner.cpp section_times.cpp)
target_compile_options(pitwall_racing_game PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_racing_game PUBLIC pitwall_common pitwall_mcts)
