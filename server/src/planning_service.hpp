#pragma once
// The muons.v1.PlanningService implementation: every RPC authenticates, maps errors onto
// status codes (InputError -> INVALID_ARGUMENT, unknown map -> NOT_FOUND, limits and a full
// pool -> RESOURCE_EXHAUSTED), and is logged and counted once.
#include <atomic>
#include <chrono>
#include <optional>
#include <string>

#include "map_store.hpp"
#include "metrics.hpp"
#include "muons/planner.hpp"
#include "muons/v1/planning.grpc.pb.h"
#include "plan_pool.hpp"
#include "profile_store.hpp"
#include "request_log.hpp"

namespace muons::server {

class PlanningService final : public v1::PlanningService::Service {
 public:
  PlanningService(MapStore& store, ProfileStore& profiles, PlanPool& pool, Metrics& metrics, RequestLog& log, std::string token);

  // Running plans end with CANCELLED and queued ones give up; new requests still get answers
  // until the gRPC server stops accepting them.
  void begin_shutdown() { shutting_down_ = true; }
  // OK when no token is configured or the call carries "authorization: Bearer <token>".
  grpc::Status check_auth(grpc::ServerContext* ctx) const;

  grpc::Status UploadMap(grpc::ServerContext* ctx, grpc::ServerReader<v1::UploadMapRequest>* reader,
                         v1::MapInfo* response) override;
  grpc::Status ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest* request,
                        v1::ListMapsResponse* response) override;
  grpc::Status GetMap(grpc::ServerContext* ctx, const v1::GetMapRequest* request, v1::MapInfo* response) override;
  grpc::Status DeleteMap(grpc::ServerContext* ctx, const v1::DeleteMapRequest* request,
                         v1::DeleteMapResponse* response) override;
  grpc::Status UpdateMap(grpc::ServerContext* ctx, grpc::ServerReader<v1::UpdateMapRequest>* reader,
                         v1::UpdateMapResponse* response) override;
  grpc::Status Plan(grpc::ServerContext* ctx, const v1::PlanRequest* request, v1::PlanResponse* response) override;
  grpc::Status PlanStream(grpc::ServerContext* ctx, const v1::PlanRequest* request,
                          grpc::ServerWriter<v1::PlanEvent>* writer) override;
  grpc::Status AssessTerrain(grpc::ServerContext* ctx, const v1::AssessTerrainRequest* request,
                             v1::AssessTerrainResponse* response) override;
  grpc::Status AssessRegion(grpc::ServerContext* ctx, const v1::AssessRegionRequest* request,
                            grpc::ServerWriter<v1::AssessRegionResponse>* writer) override;
  grpc::Status ListParameterSets(grpc::ServerContext* ctx, const v1::ListParameterSetsRequest* request,
                                 v1::ListParameterSetsResponse* response) override;
  grpc::Status PutVehicleProfile(grpc::ServerContext* ctx, const v1::PutVehicleProfileRequest* request,
                                 v1::VehicleProfile* response) override;
  grpc::Status ListVehicleProfiles(grpc::ServerContext* ctx, const v1::ListVehicleProfilesRequest* request,
                                   v1::ListVehicleProfilesResponse* response) override;
  grpc::Status DeleteVehicleProfile(grpc::ServerContext* ctx, const v1::DeleteVehicleProfileRequest* request,
                                    v1::DeleteVehicleProfileResponse* response) override;

 private:
  struct Call {  // what the request log says about a call
    std::string map, outcome;
  };
  template <class Body>
  grpc::Status handle(const char* method, grpc::ServerContext* ctx, Body&& body);
  // A place in the planning pool, waited for (FIFO) until the deadline; not OK: why not.
  grpc::Status admit(grpc::ServerContext* ctx, std::optional<std::chrono::steady_clock::time_point> deadline,
                     std::optional<PlanPool::Ticket>& ticket);
  // `listeners`: the progress and improvement callbacks (PlanStream); the rest is set here.
  grpc::Status run_plan(grpc::ServerContext* ctx, const v1::PlanRequest& request, v1::PlanResponse* response,
                        const PlanControl& listeners, Call& call);
  void update_map_gauges();
  void update_load_gauges();

  MapStore& store_;
  ProfileStore& profiles_;
  PlanPool& pool_;
  Metrics& metrics_;
  RequestLog& log_;
  std::string token_;
  std::atomic<bool> shutting_down_{false};
  std::atomic<uint64_t> next_temp_{0};  // names of the updates' temporary scan files
};

}  // namespace muons::server
