# pitwall-view: the live web view and human driver (cpp-httplib, Debian's
# libcpp-httplib-dev) and its library, tested by tests/unit/view/ and
# tests/browser/. The page (web/) is copied beside the binary.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(pitwall_view STATIC drive.cpp sse.cpp page_data.cpp replay_frames.cpp live.cpp http.cpp)
target_compile_options(pitwall_view PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_view PUBLIC pitwall_sim pitwall_common PkgConfig::HTTPLIB)

add_executable(pitwall-view main.cpp)
target_compile_options(pitwall-view PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall-view PRIVATE pitwall_view CLI11::CLI11)

add_custom_target(pitwall-view-web ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/web ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/web
  COMMENT "copying web/ beside pitwall-view")
add_dependencies(pitwall-view pitwall-view-web)
