# pitwall-c-agent: an outside agent in C on Cyclone's C API and protobuf-c
# (Debian libprotobuf-c-dev, protobuf-c-compiler). It shares nothing with the
# project but the schemas: the envelope type from proto/frame.idl (idlc, the
# pitwall_frame library) and C code generated here from proto/*.proto.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PROTOBUF_C REQUIRED IMPORTED_TARGET libprotobuf-c)
find_program(PROTOC_C protoc-c REQUIRED)

set(C_AGENT_PROTOS control event world track raceline track_info limits)
set(C_AGENT_SOURCES)
set(C_AGENT_PROTO_FILES)
foreach(p ${C_AGENT_PROTOS})
  list(APPEND C_AGENT_PROTO_FILES ${PROJECT_SOURCE_DIR}/proto/${p}.proto)
  list(APPEND C_AGENT_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/proto/${p}.pb-c.c)
endforeach()
# limits.proto (the ranges of track fields, imported by track.proto) extends
# protobuf's descriptor.proto, which protobuf-c does not ship compiled.
list(APPEND C_AGENT_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/google/protobuf/descriptor.pb-c.c)
find_path(PROTOBUF_DESCRIPTOR_DIR google/protobuf/descriptor.proto REQUIRED)
add_custom_command(
  OUTPUT ${C_AGENT_SOURCES}
  COMMAND ${PROTOC_C} -I ${PROJECT_SOURCE_DIR} -I ${PROTOBUF_DESCRIPTOR_DIR} --c_out=${CMAKE_CURRENT_BINARY_DIR}
          ${C_AGENT_PROTO_FILES} google/protobuf/descriptor.proto
  DEPENDS ${C_AGENT_PROTO_FILES}
  COMMENT "protoc-c: C messages for the example agent")

add_executable(pitwall-c-agent agent.c ${C_AGENT_SOURCES})
set_target_properties(pitwall-c-agent PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
set_source_files_properties(agent.c PROPERTIES COMPILE_OPTIONS "${PITWALL_WARNINGS}")
target_include_directories(pitwall-c-agent PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pitwall-c-agent PRIVATE pitwall_frame PkgConfig::PROTOBUF_C m)
