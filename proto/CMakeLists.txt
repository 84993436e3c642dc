# Generated C++ for the muons API and for the standard gRPC protos the server serves
# (health, and reflection v1 and v1alpha, which the server implements itself so that every
# service is describable and the bearer token guards reflection too).
set(MUONS_GRPC_PROTO_DIR /usr/share/grpc-proto CACHE PATH "Where Debian's grpc-proto puts the standard gRPC protos")
set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen})

set(proto_srcs)
function(muons_add_proto root rel)
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  set(outs ${gen}/${stem}.pb.cc ${gen}/${stem}.pb.h ${gen}/${stem}.grpc.pb.cc ${gen}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc --cpp_out=${gen} --grpc_out=${gen}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            -I ${root} ${root}/${rel}
    DEPENDS ${root}/${rel} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${rel}")
  set(proto_srcs ${proto_srcs} ${gen}/${stem}.pb.cc ${gen}/${stem}.grpc.pb.cc PARENT_SCOPE)
endfunction()

muons_add_proto(${CMAKE_CURRENT_SOURCE_DIR} muons/v1/planning.proto)
muons_add_proto(${CMAKE_CURRENT_SOURCE_DIR} muons/sim/v1/campaign.proto)
muons_add_proto(${MUONS_GRPC_PROTO_DIR} grpc/health/v1/health.proto)
muons_add_proto(${MUONS_GRPC_PROTO_DIR} grpc/reflection/v1alpha/reflection.proto)
muons_add_proto(${MUONS_GRPC_PROTO_DIR} grpc/reflection/v1/reflection.proto)

add_library(muons_proto STATIC ${proto_srcs})
target_include_directories(muons_proto SYSTEM PUBLIC ${gen})
target_link_libraries(muons_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
target_compile_options(muons_proto PRIVATE -w)

# The same protos as a descriptor set with their comments (source info), embedded in the
# server so that reflection (grpcurl describe) shows the documentation. Generated code
# carries no comments.
set(desc ${gen}/muons_descriptors.pb)
add_custom_command(
  OUTPUT ${desc}
  COMMAND protobuf::protoc --include_imports --include_source_info --descriptor_set_out=${desc}
          -I ${CMAKE_CURRENT_SOURCE_DIR} -I ${MUONS_GRPC_PROTO_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/muons/v1/planning.proto
          ${MUONS_GRPC_PROTO_DIR}/grpc/health/v1/health.proto
          ${MUONS_GRPC_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto
          ${MUONS_GRPC_PROTO_DIR}/grpc/reflection/v1/reflection.proto
  DEPENDS muons/v1/planning.proto protobuf::protoc
  COMMENT "protoc descriptor set with source info")
add_custom_command(
  OUTPUT ${gen}/muons_descriptors.cpp
  COMMAND ${CMAKE_COMMAND} -DIN=${desc} -DOUT=${gen}/muons_descriptors.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${desc} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake)
add_library(muons_descriptors STATIC ${gen}/muons_descriptors.cpp)
