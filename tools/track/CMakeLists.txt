# pitwall-track: check, close, describe and draw track files; generate circuits.
add_executable(pitwall-track main.cpp describe.cpp)
target_compile_options(pitwall-track PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall-track PRIVATE pitwall_tools CLI11::CLI11)
