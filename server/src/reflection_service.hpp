#pragma once
// gRPC server reflection (grpc.reflection.v1 and v1alpha) over the descriptors compiled into
// this binary, so grpcurl can list, describe and call every service without .proto files.
// Implemented here rather than through gRPC's plugin so that it describes the health
// service too and honours the bearer token like every other RPC.
#include <grpcpp/grpcpp.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace muons::server {

using AuthCheck = std::function<grpc::Status(grpc::ServerContext*)>;

std::vector<std::unique_ptr<grpc::Service>> make_reflection_services(std::vector<std::string> service_names,
                                                                     AuthCheck auth);

}  // namespace muons::server
