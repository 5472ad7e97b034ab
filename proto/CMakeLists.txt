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
target_include_directories(coevo_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${COEVO_PROTO_GEN}>)
target_link_libraries(coevo_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to lint.
target_compile_options(coevo_proto PRIVATE -w)

# The gRPC service: its messages and stubs, linked only by api/ and clients/ (the engine and the
# optimizers never see gRPC).
set(COEVO_SERVICE_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/coevo/v1/service.proto)
set(_service_out
  ${COEVO_PROTO_GEN}/coevo/v1/service.pb.cc ${COEVO_PROTO_GEN}/coevo/v1/service.pb.h
  ${COEVO_PROTO_GEN}/coevo/v1/service.grpc.pb.cc ${COEVO_PROTO_GEN}/coevo/v1/service.grpc.pb.h)
add_custom_command(
  OUTPUT ${_service_out}
  COMMAND protobuf::protoc --cpp_out=${COEVO_PROTO_GEN} --grpc_out=${COEVO_PROTO_GEN}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          -I ${CMAKE_CURRENT_SOURCE_DIR} ${COEVO_SERVICE_PROTO}
  DEPENDS ${COEVO_SERVICE_PROTO} ${COEVO_PROTO_FILES} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "Generating C++ and gRPC stubs of the coevo service"
  VERBATIM)
add_library(coevo_service_proto ${COEVO_PROTO_GEN}/coevo/v1/service.pb.cc
                                ${COEVO_PROTO_GEN}/coevo/v1/service.grpc.pb.cc)
target_link_libraries(coevo_service_proto PUBLIC coevo_proto gRPC::grpc++)
target_compile_options(coevo_service_proto PRIVATE -w)

# Message files (JSON and text format), atomic writes, history.csv and the check that a message read
# holds no NaN or infinity, shared by every layer.
add_library(coevo_io io/finite.cc io/history_csv.cc io/message_file.cc)
target_include_directories(coevo_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(coevo_io PUBLIC coevo_proto absl::status absl::statusor absl::strings)
