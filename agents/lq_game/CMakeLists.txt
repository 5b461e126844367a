# The paper's low-level LQ racing game: karts -> matrices for pitwall_lq.
add_library(pitwall_lq_game STATIC racing_lq.cpp cost_terms.cpp)
target_compile_options(pitwall_lq_game PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_lq_game PUBLIC pitwall_lq pitwall_common)
