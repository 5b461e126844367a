# N-player feedback Nash LQ game solver (matrices only; depends on Eigen).
add_library(pitwall_lq STATIC nash.cpp)
target_include_directories(pitwall_lq PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(pitwall_lq PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_lq PUBLIC Eigen3::Eigen)
