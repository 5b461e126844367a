# Generic Monte Carlo tree search (UCT, max^n backup) over any turn-based
# game satisfying pitwall::mcts::Game. Knows nothing of racing.
add_library(pitwall_mcts STATIC rng.cpp)
target_compile_options(pitwall_mcts PRIVATE ${PITWALL_WARNINGS})
target_include_directories(pitwall_mcts PUBLIC ${PROJECT_SOURCE_DIR})
