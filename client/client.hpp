#pragma once
// What every muons-client command shares: the channel and its call settings, JSON output,
// RPC errors as exit codes, and the vehicle flags (--vehicle NAME|FILE and per-field ones).
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "cli_args.hpp"
#include "muons/v1/planning.grpc.pb.h"

namespace muons::client {

namespace v1 = muons::v1;

struct Client {
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::PlanningService::Stub> stub;
  std::string token;
  double timeout_s = 600;
  bool json = false;

  void prepare(grpc::ClientContext& ctx) const {
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(timeout_s)));
  }
};

std::string to_json(const google::protobuf::Message& m);
// Prints the status and returns 64 + its code (as grpcurl does).
int rpc_failed(const grpc::Status& st);

// A profile file as the service's message: read and validated by the planner library (unset
// fields filled in as a stored profile's would be), then every field written.
v1::VehicleProfile profile_file(const std::string& path);
bool is_file(const std::string& path);

// --vehicle NAME (the server's profile) or FILE (all its fields sent), then the per-field
// flags, each overriding one VehicleLimits field (the flag's name in snake_case). Returns the
// file's profile when --vehicle named one (its planner settings are the caller's to send).
template <class Request>
std::optional<v1::VehicleProfile> choose_vehicle(const cli::Args& a, Request& req) {
  v1::VehicleLimits* limits = req.mutable_vehicle();
  std::optional<v1::VehicleProfile> from_file;
  if (auto v = a.get("vehicle")) {
    if (!is_file(*v)) {
      req.set_vehicle_profile(*v);  // the server knows the operators' profiles
    } else {
      from_file = profile_file(*v);
      req.set_vehicle_profile("husky-paper");  // every field below is set: the base is moot
      *limits = from_file->vehicle();
    }
  }
  const auto* desc = limits->GetDescriptor();
  const auto* refl = limits->GetReflection();
  for (const cli::VehicleFlag& f : cli::vehicle_flags()) {
    auto v = a.get(f.flag);
    if (!v) continue;
    std::string name = f.flag;
    for (char& ch : name) ch = ch == '-' ? '_' : ch;
    refl->SetDouble(limits, desc->FindFieldByName(name), cli::parse_double(std::string("--") + f.flag, *v));
  }
  return from_file;
}

// Progress of a file sent in chunks, on stderr: a line that updates on a terminal, every 25 %
// otherwise; silent for files of 4 MB or less.
class SendProgress {
 public:
  SendProgress(std::string what, std::size_t total);
  void sent(std::size_t bytes);  // so far
  void done();                   // ends the terminal's line
 private:
  std::string what_;
  std::size_t total_;
  int last_pct_ = -1;
  bool tty_;
};

// A point-cloud or DEM file's format: `given` (the --format value) or else its extension.
v1::MapFormat file_format(const std::string& path, const std::optional<std::string>& given, const std::string& field);

// The commands kept in files of their own.
int cmd_assess_map(Client& c, const cli::Args& a, const std::string& map);
int cmd_update(Client& c, const cli::Args& a, const std::string& map);

}  // namespace muons::client
