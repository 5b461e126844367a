# Shared library of the platform: track model and rule functions, configs,
# replays, DDS transport, logging.
file(GLOB COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pitwall_common STATIC ${COMMON_SOURCES})
target_include_directories(pitwall_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(pitwall_common PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_common PUBLIC pitwall_proto pitwall_frame Eigen3::Eigen spdlog::spdlog Threads::Threads
                      OpenSSL::Crypto)
# Cyclone's DDS Security plugins (Debian ships them beside libddsc, in a
# folder of their own): loaded by races with a keystore (common/dds_security.h).
find_path(PITWALL_DDS_SECURITY_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
                /usr/local/lib NO_DEFAULT_PATH)
if(NOT PITWALL_DDS_SECURITY_DIR)
  message(FATAL_ERROR "Cyclone DDS security plugins (libdds_security_auth.so) not found")
endif()
set_source_files_properties(dds_security.cpp PROPERTIES COMPILE_DEFINITIONS
                            PITWALL_DDS_SECURITY_DIR="${PITWALL_DDS_SECURITY_DIR}")
