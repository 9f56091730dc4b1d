# Generates C++ for the public API (vantage/v1) and for grpc.health.v1, whose
# descriptors must be linked into vantaged so that reflection can describe the
# built-in health service (gRPC 1.51 trap, see docs/build.md).
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
set(GRPC_PLUGIN $<TARGET_FILE:gRPC::grpc_cpp_plugin>)

set(PROTO_SRCS)
# vantage_add_proto(<import dir> <relative path without .proto>)
function(vantage_add_proto import_dir rel)
  set(out ${GEN_DIR}/${rel}.pb.cc ${GEN_DIR}/${rel}.pb.h
          ${GEN_DIR}/${rel}.grpc.pb.cc ${GEN_DIR}/${rel}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND protobuf::protoc
      --proto_path=${import_dir}
      --cpp_out=${GEN_DIR}
      --grpc_out=${GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_PLUGIN}
      ${import_dir}/${rel}.proto
    DEPENDS ${import_dir}/${rel}.proto protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${rel}.proto"
    VERBATIM)
  set(PROTO_SRCS ${PROTO_SRCS} ${GEN_DIR}/${rel}.pb.cc ${GEN_DIR}/${rel}.grpc.pb.cc PARENT_SCOPE)
endfunction()

foreach(p common scene job mission server)
  vantage_add_proto(${CMAKE_CURRENT_SOURCE_DIR} vantage/v1/${p})
endforeach()
vantage_add_proto(/usr/share/grpc-proto grpc/health/v1/health)
# Our wire-compatible subset of google.rpc (rich error details).
foreach(p status error_details)
  vantage_add_proto(${CMAKE_CURRENT_SOURCE_DIR} google/rpc/${p})
endforeach()

add_library(vantage_proto STATIC ${PROTO_SRCS})
target_include_directories(vantage_proto SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(vantage_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# Reflection's schema for the integration test's reflection client only:
# libgrpc++_reflection (linked into vantaged) registers the same messages,
# and protobuf aborts on duplicate descriptors, so never link both.
set(PROTO_SRCS)
vantage_add_proto(/usr/share/grpc-proto grpc/reflection/v1alpha/reflection)
add_library(vantage_reflection_client_proto STATIC ${PROTO_SRCS})
target_include_directories(vantage_reflection_client_proto SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(vantage_reflection_client_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
