# Physics (Box2D) and the simulation library (referee + race simulation)
# shared by the server, the benchmarks and headless training; and the server.
add_library(pitwall_physics STATIC ${CMAKE_CURRENT_SOURCE_DIR}/physics.cpp)
target_compile_options(pitwall_physics PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_physics PUBLIC pitwall_common box2d::box2d)

file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER SIM_SOURCES EXCLUDE REGEX ".*/(main|physics)\\.cpp$")
add_library(pitwall_sim STATIC ${SIM_SOURCES})
target_compile_options(pitwall_sim PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_sim PUBLIC pitwall_physics)

add_executable(pitwall-server main.cpp)
target_compile_options(pitwall-server PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall-server PRIVATE pitwall_sim CLI11::CLI11)
