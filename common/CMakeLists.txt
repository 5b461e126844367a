# Shared library of the platform: track model and rule functions, configs,
# replays, DDS transport, logging.
file(GLOB COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pitwall_common STATIC ${COMMON_SOURCES})
target_include_directories(pitwall_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(pitwall_common PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_common PUBLIC pitwall_proto pitwall_frame Eigen3::Eigen spdlog::spdlog Threads::Threads
                      OpenSSL::Crypto)
