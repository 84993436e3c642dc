#include "metrics.hpp"

#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "muons/version.hpp"

namespace muons::server {

struct Metrics::Impl {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<prometheus::Exposer> exposer;
  prometheus::Family<prometheus::Counter>& requests =
      prometheus::BuildCounter().Name("muons_requests_total").Help("RPCs by method and status code").Register(*registry);
  prometheus::Family<prometheus::Counter>& plans =
      prometheus::BuildCounter().Name("muons_plans_total").Help("Plans by outcome").Register(*registry);
  prometheus::Histogram& plan_seconds =
      prometheus::BuildHistogram()
          .Name("muons_plan_duration_seconds")
          .Help("Planning time of Plan and PlanStream requests")
          .Register(*registry)
          .Add({}, prometheus::Histogram::BucketBoundaries{0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30});
  prometheus::Histogram& queue_wait_seconds =
      prometheus::BuildHistogram()
          .Name("muons_plan_queue_wait_seconds")
          .Help("Time plans waited for a worker (in arrival order)")
          .Register(*registry)
          .Add({}, prometheus::Histogram::BucketBoundaries{0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10});
  prometheus::Family<prometheus::Gauge>& maps =
      prometheus::BuildGauge().Name("muons_maps").Help("Maps stored on disk and loaded in memory").Register(*registry);
  prometheus::Gauge& maps_stored = maps.Add({{"state", "stored"}});
  prometheus::Gauge& maps_loaded = maps.Add({{"state", "loaded"}});
  prometheus::Family<prometheus::Gauge>& loads = prometheus::BuildGauge()
                                                   .Name("muons_map_loads")
                                                   .Help("Maps loaded into memory since start: opened from their saved tiles, or ingested from their points")
                                                   .Register(*registry);
  prometheus::Gauge& loads_opened = loads.Add({{"from", "tiles"}});
  prometheus::Gauge& loads_ingested = loads.Add({{"from", "points"}});
  prometheus::Gauge& points_held = prometheus::BuildGauge()
                                      .Name("muons_points_held")
                                      .Help("Points the loaded maps hold, as --max-loaded-points counts them (raw squares, ray-cast tiles with a scene)")
                                      .Register(*registry)
                                      .Add({});
  prometheus::Gauge& bytes_stored =
      prometheus::BuildGauge().Name("muons_map_bytes_stored").Help("Bytes of map files on disk").Register(*registry).Add({});
  prometheus::Gauge& tile_bytes_stored = prometheus::BuildGauge()
                                            .Name("muons_map_tile_bytes_stored")
                                            .Help("Bytes of the maps' saved tiles on disk (a cache beside the map files)")
                                            .Register(*registry)
                                            .Add({});
  // The Prometheus convention for a version: a gauge of 1 with the version as a label.
  prometheus::Gauge& build_info = prometheus::BuildGauge()
                                      .Name("muons_build_info")
                                      .Help("The muons version this server runs")
                                      .Register(*registry)
                                      .Add({{"version", kVersion}});
};

Metrics::Metrics(const std::string& listen) : impl_(std::make_unique<Impl>()) {
  impl_->build_info.Set(1);
  if (!listen.empty()) {
    impl_->exposer = std::make_unique<prometheus::Exposer>(listen);
    impl_->exposer->RegisterCollectable(impl_->registry);
  }
}

Metrics::~Metrics() = default;

void Metrics::count_request(const std::string& method, const std::string& code) {
  impl_->requests.Add({{"method", method}, {"code", code}}).Increment();
}

void Metrics::observe_plan(const std::string& outcome, double seconds) {
  impl_->plans.Add({{"outcome", outcome}}).Increment();
  impl_->plan_seconds.Observe(seconds);
}

void Metrics::observe_queue_wait(double seconds) { impl_->queue_wait_seconds.Observe(seconds); }

void Metrics::set_maps(std::size_t stored, std::size_t loaded, uint64_t bytes, uint64_t tile_bytes) {
  impl_->tile_bytes_stored.Set(static_cast<double>(tile_bytes));
  impl_->maps_stored.Set(static_cast<double>(stored));
  impl_->maps_loaded.Set(static_cast<double>(loaded));
  impl_->bytes_stored.Set(static_cast<double>(bytes));
}

void Metrics::set_map_loads(uint64_t opened, uint64_t ingested) {
  impl_->loads_opened.Set(static_cast<double>(opened));
  impl_->loads_ingested.Set(static_cast<double>(ingested));
}

void Metrics::set_points_held(uint64_t points) { impl_->points_held.Set(static_cast<double>(points)); }

int Metrics::port() const {
  if (!impl_->exposer) return 0;
  auto ports = impl_->exposer->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

}  // namespace muons::server
