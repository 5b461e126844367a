# Protobuf schemas (wire messages, configs, tracks, replays, results) and the
# DDS envelope (IDL). Generated headers are included as "proto/<name>.pb.h"
# and "frame.h".
file(GLOB PITWALL_PROTOS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
set(PROTO_SOURCES)
set(PROTO_FILES)
foreach(rel ${PITWALL_PROTOS})
  list(APPEND PROTO_FILES ${PROJECT_SOURCE_DIR}/${rel})
endforeach()
foreach(rel ${PITWALL_PROTOS})
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  set(out_cc ${PROJECT_BINARY_DIR}/${stem}.pb.cc)
  set(out_h ${PROJECT_BINARY_DIR}/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${out_cc} ${out_h}
    COMMAND protobuf::protoc -I ${PROJECT_SOURCE_DIR} --cpp_out=${PROJECT_BINARY_DIR} ${rel}
    DEPENDS ${PROTO_FILES}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "protoc ${rel}")
  list(APPEND PROTO_SOURCES ${out_cc})
endforeach()
add_library(pitwall_proto STATIC ${PROTO_SOURCES})
target_include_directories(pitwall_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(pitwall_proto PUBLIC protobuf::libprotobuf)

# idlc_generate's interface target would compile frame.c into every consumer;
# compile it once here instead.
idlc_generate(TARGET pitwall_frame_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/frame.idl)
add_library(pitwall_frame STATIC ${CMAKE_CURRENT_BINARY_DIR}/frame.c)
add_dependencies(pitwall_frame pitwall_frame_idl_generate)
target_include_directories(pitwall_frame PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pitwall_frame PUBLIC CycloneDDS::ddsc)
