#pragma once
// Prometheus metrics on an HTTP port (prometheus-cpp): requests by method and code, plan
// latency and queue wait, plans by outcome, maps stored and loaded, bytes stored.
#include <cstdint>
#include <memory>
#include <string>

namespace muons::server {

class Metrics {
 public:
  // Empty `listen`: metrics are counted but not served.
  explicit Metrics(const std::string& listen);
  ~Metrics();
  void count_request(const std::string& method, const std::string& code);
  void observe_plan(const std::string& outcome, double seconds);
  void observe_queue_wait(double seconds);  // time a plan waited for a worker
  void set_maps(std::size_t stored, std::size_t loaded, uint64_t bytes, uint64_t tile_bytes);
  void set_map_loads(uint64_t opened_from_tiles, uint64_t ingested);
  void set_points_held(uint64_t points);  // as --max-loaded-points counts them
  int port() const;  // 0 when not served

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace muons::server
