# The one schema. Generated C++ is its own library (as gRPC's route_guide does), linked by
# every layer above.
set(COEVO_PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/coevo/v1/robot.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/coevo/v1/sim.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/coevo/v1/optimizer.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/coevo/v1/experiment.proto
)
set(COEVO_PROTO_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${COEVO_PROTO_GEN})
set(_srcs)
set(_hdrs)
foreach(_proto ${COEVO_PROTO_FILES})
  file(RELATIVE_PATH _rel ${CMAKE_CURRENT_SOURCE_DIR} ${_proto})
  string(REGEX REPLACE "\\.proto$" "" _base ${_rel})
  list(APPEND _srcs ${COEVO_PROTO_GEN}/${_base}.pb.cc)
  list(APPEND _hdrs ${COEVO_PROTO_GEN}/${_base}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${_srcs} ${_hdrs}
  COMMAND protobuf::protoc --cpp_out=${COEVO_PROTO_GEN} -I ${CMAKE_CURRENT_SOURCE_DIR} ${COEVO_PROTO_FILES}
  DEPENDS ${COEVO_PROTO_FILES} protobuf::protoc
  COMMENT "Generating C++ from coevo protos"
  VERBATIM)
add_library(coevo_proto ${_srcs})
target_include_directories(coevo_proto SYSTEM PUBLIC ${COEVO_PROTO_GEN})
target_link_libraries(coevo_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to lint.
target_compile_options(coevo_proto PRIVATE -w)

# Message files (JSON and text format) and atomic writes, shared by every layer.
add_library(coevo_io io/message_file.cc)
target_include_directories(coevo_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coevo_io PUBLIC coevo_proto absl::status absl::strings)
