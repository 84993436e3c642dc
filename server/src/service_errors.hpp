#pragma once
// Errors the service maps onto gRPC status codes (InputError is INVALID_ARGUMENT).
#include <stdexcept>

namespace muons::server {

struct NotFoundError : std::runtime_error {  // NOT_FOUND
  using std::runtime_error::runtime_error;
};
struct DamagedError : std::runtime_error {  // DATA_LOSS
  using std::runtime_error::runtime_error;
};
struct ConflictError : std::runtime_error {  // ABORTED: the map moved on (an update's expected version)
  using std::runtime_error::runtime_error;
};
struct LimitError : std::runtime_error {  // RESOURCE_EXHAUSTED
  using std::runtime_error::runtime_error;
};

}  // namespace muons::server
