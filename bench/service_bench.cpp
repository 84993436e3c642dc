// muons-bench-service: the planning service over loopback gRPC against the same planner in
// process. Starts its own muons-server (like the end-to-end tests), then measures upload
// throughput for a million-point map, plan latency over the network versus in-process for
// the same requests, and plans per second with several concurrent clients.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <mutex>
#include <thread>

#include "report.hpp"
#include "../tests/support/chunked_stream.hpp"
#include "../tests/support/server_process.hpp"
#include "cli_args.hpp"
#include "missions.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/region_assessment.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/vehicle_profile.hpp"
#include "muons/v1/planning.grpc.pb.h"

namespace {

using namespace muons;
using Clock = std::chrono::steady_clock;
using bench::fmt;
using bench::ms_since;

v1::PlanRequest to_request(const std::string& map, const bench::Mission& m, uint64_t seed) {
  v1::PlanRequest r;
  r.set_map(map);
  r.set_vehicle_profile("husky-paper");  // the paper's planner, as the figures before profiles
  r.mutable_start()->set_x(m.sx);
  r.mutable_start()->set_y(m.sy);
  r.mutable_goal()->set_x(m.gx);
  r.mutable_goal()->set_y(m.gy);
  r.set_preset("PS3");
  r.set_seed(seed);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"size", "missions", "clients", "plans-per-client", "overload-clients", "overload-seconds"}, {});
    const int overload_clients = args.get("overload-clients") ? cli::parse_int("--overload-clients", *args.get("overload-clients"), 0, 4096) : 64;
    const double overload_s = args.get("overload-seconds") ? cli::parse_double("--overload-seconds", *args.get("overload-seconds")) : 30;
    if (overload_s < 0) throw InputError("--overload-seconds", "must be >= 0 (0: no overload run)");
    const double size = args.get("size") ? cli::parse_positive("--size", *args.get("size"), "m") : 100.0;
    const int n = args.get("missions") ? cli::parse_int("--missions", *args.get("missions"), 1, 100000) : 50;
    const int per_client = args.get("plans-per-client") ? cli::parse_int("--plans-per-client", *args.get("plans-per-client"), 1, 100000) : 20;
    std::vector<int> client_counts = {1, 2, 4, 8};
    if (auto c = args.get("clients")) {
      client_counts.clear();
      std::stringstream ss(*c);
      for (std::string v; std::getline(ss, v, ',');) client_counts.push_back(cli::parse_int("--clients", v, 1, 4096));
    }
    const std::string work = (std::filesystem::temp_directory_path() / ("muons-bench-svc-" + std::to_string(getpid()))).string();
    std::filesystem::create_directories(work);
    struct RemoveOnExit {  // declared before the server, so it goes after the server stops
      std::string dir;
      ~RemoveOnExit() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
      }
    } remove_work{work};

    synthetic::RoughTerrainOptions opt;
    opt.size = size;
    opt.seed = 1;
    const PointList pts = synthetic::rough_terrain(opt);
    const std::string pcd = work + "/terrain.pcd";
    save_point_cloud(pcd, pts);
    std::ifstream in(pcd, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

    std::ostringstream md;
    md << "Machine: " << bench::cpu_model() << ", " << std::thread::hardware_concurrency() << " hardware threads. "
       << "Server: muons-server on 127.0.0.1 (plaintext), default workers; map: procedural rough terrain " << size
       << " x " << size << " m at 0.1 m.\n\n";
    test::ServerProcess server(work + "/data", {"--queue", "64"});
    auto stub = v1::PlanningService::NewStub(server.channel());

    // Upload: the whole RPC (transfer, parse, ingest, fsync), best of 3.
    std::string map_id;
    double best_ms = 1e18, ingest_ms = 0;
    for (int rep = 0; rep < 3; ++rep) {
      grpc::ClientContext ctx;
      v1::MapInfo info;
      const auto t0 = Clock::now();
      auto w = stub->UploadMap(&ctx, &info);
      v1::UploadMapRequest h;
      h.mutable_header()->set_name("bench");
      h.mutable_header()->set_format(v1::MAP_FORMAT_PCD);
      const grpc::Status st = test::write_chunked(*w, h, bytes);
      const double ms = ms_since(t0);
      if (!st.ok()) throw std::runtime_error("upload failed: " + st.error_message());
      if (ms < best_ms) {
        best_ms = ms;
        ingest_ms = info.ingest_ms();
      }
      if (rep < 2) {
        grpc::ClientContext dctx;
        v1::DeleteMapRequest d;
        d.set_map(info.id());
        v1::DeleteMapResponse out;
        stub->DeleteMap(&dctx, d, &out);
      } else {
        map_id = info.id();
      }
    }
    md << "#### Upload (" << pts.size() << " points, " << fmt(bytes.size() / 1e6) << " MB binary PCD, 1 MiB chunks, best of 3)\n\n"
       << "| whole UploadMap RPC | of which ingest (index, normals, roughness, Embree) | transfer + parse + store | throughput |\n"
       << "|---:|---:|---:|---:|\n| " << fmt(best_ms, 0) << " ms | " << fmt(ingest_ms, 0) << " ms | "
       << fmt(best_ms - ingest_ms, 0) << " ms | " << fmt(bytes.size() / 1e6 / (best_ms / 1000)) << " MB/s |\n\n";
    std::fprintf(stderr, "bench: upload %.0f ms\n", best_ms);

    // The same requests in process and over the network.
    auto map = TerrainMap::build(PointList(pts));
    const TerrainAssessor ta(map, VehicleModel{});
    const auto missions = bench::random_missions(ta, n, 35.0, 13);
    std::vector<double> local, remote, server_side;
    for (int round = 0; round < 2; ++round)  // round 0 warms both paths up
      for (std::size_t i = 0; i < missions.size(); ++i) {
        const v1::PlanRequest req = to_request(map_id, missions[i], 1000 + i);
        PlanRequest lr;
        find_builtin_profile("husky-paper")->apply_to(lr);
        lr.start = {missions[i].sx, missions[i].sy};
        lr.goal = {missions[i].gx, missions[i].gy};
        lr.params = *find_parameter_set("PS3");
        lr.seed = 1000 + i;
        auto t0 = Clock::now();
        const PlanResult res = plan(map, lr);
        const double l = ms_since(t0);
        grpc::ClientContext ctx;
        v1::PlanResponse resp;
        t0 = Clock::now();
        const grpc::Status st = stub->Plan(&ctx, req, &resp);
        const double r = ms_since(t0);
        if (!st.ok()) throw std::runtime_error("plan failed: " + st.error_message());
        if (resp.waypoints_size() != static_cast<int>(res.waypoints.size()))
          throw std::runtime_error("network and in-process plans differ for mission " + std::to_string(i));
        if (round == 1) {
          local.push_back(l);
          remote.push_back(r);
          server_side.push_back(resp.planning_time_ms());
        }
      }
    std::vector<double> overhead;
    for (std::size_t i = 0; i < local.size(); ++i) overhead.push_back(remote[i] - server_side[i]);
    md << "#### Plan latency, PS3, " << local.size() << " random 35 m missions, same requests and seeds (identical paths)\n\n"
       << "| | median | p95 |\n|---|---:|---:|\n"
       << "| in process (`muons::plan`) | " << fmt(bench::percentile(local, 0.5)) << " ms | " << fmt(bench::percentile(local, 0.95)) << " ms |\n"
       << "| over loopback gRPC (client wall time) | " << fmt(bench::percentile(remote, 0.5)) << " ms | "
       << fmt(bench::percentile(remote, 0.95)) << " ms |\n"
       << "| service overhead (RPC wall time - server planning time) | **" << fmt(bench::percentile(overhead, 0.5), 2)
       << " ms** | " << fmt(bench::percentile(overhead, 0.95), 2) << " ms |\n\n"
       << "Network / in-process median ratio: " << fmt(bench::percentile(remote, 0.5) / bench::percentile(local, 0.5), 2)
       << ".\n\n";
    std::fprintf(stderr, "bench: latency done\n");

    // AssessRegion: the whole map at 0.5 m for the default vehicle (husky), over the network
    // against assess_region in process on the same map (the same cells: checked), best of 3.
    md << "#### AssessRegion, the whole " << size << " x " << size << " m map (" << pts.size() << " points) at 0.5 m, husky, best of 3\n\n"
       << "| headings | cells x headings | over loopback gRPC (client wall time, all messages read) | in process "
          "(`muons::assess_region`) | network / in-process | footprints per second (network) |\n|---|---:|---:|---:|---:|---:|\n";
    for (const bool worst : {true, false}) {
      v1::AssessRegionRequest rreq;
      rreq.set_map(map_id);
      rreq.set_resolution(0.5);
      if (worst) rreq.set_worst_over_headings(8);
      else for (double h : evenly_spaced_headings(8, "headings")) rreq.add_headings(h);
      RegionSpec spec;
      const Bounds& b = map->bounds();
      spec.min_x = b.min.x(), spec.min_y = b.min.y(), spec.max_x = b.max.x(), spec.max_y = b.max.y();
      spec.resolution = 0.5;
      spec.headings = evenly_spaced_headings(8, "headings");
      spec.worst = worst;
      const TerrainAssessor husky(map, find_builtin_profile("husky")->vehicle);
      double net_ms = 1e18, local_ms = 1e18;
      uint64_t evaluations = 0;
      for (int rep = 0; rep < 3; ++rep) {
        grpc::ClientContext ctx;
        auto t0 = Clock::now();
        auto reader = stub->AssessRegion(&ctx, rreq);
        v1::AssessRegionResponse m;
        std::map<std::string, int64_t> net_counts;
        while (reader->Read(&m))
          if (m.has_summary()) {
            evaluations = m.summary().ta_evaluations();
            for (const auto& c : m.summary().cells()) net_counts[c.reason()] = c.count();
          }
        const grpc::Status st = reader->Finish();
        net_ms = std::min(net_ms, ms_since(t0));
        if (!st.ok()) throw std::runtime_error("AssessRegion failed: " + st.error_message());
        t0 = Clock::now();
        const RegionAssessment local_region = assess_region(husky, spec);
        local_ms = std::min(local_ms, ms_since(t0));
        std::map<std::string, int64_t> local_counts;
        for (const auto& layer : local_region.layers)
          for (const RegionCell& c : layer) ++local_counts[local_region.verdicts[c.verdict]];
        if (local_counts != net_counts) throw std::runtime_error("AssessRegion and assess_region disagree");
      }
      const RegionGrid grid = region_grid(spec);
      const double cells = static_cast<double>(grid.columns) * grid.rows;
      md << "| " << (worst ? "worst over 8" : "8 layers") << " | " << fmt(cells * 8, 0) << " | **" << fmt(net_ms, 0)
         << " ms** | " << fmt(local_ms, 0) << " ms | " << fmt(net_ms / local_ms, 2) << " | "
         << fmt(evaluations / (net_ms / 1000), 0) << " |\n";
      std::fprintf(stderr, "bench: AssessRegion %s %.0f ms\n", worst ? "worst" : "layers", net_ms);
    }
    md << "\n";

    // Throughput with concurrent clients, each with its own channel, sending plans back to back.
    md << "#### Throughput, PS3, each client sends " << per_client << " plans back to back\n\n"
       << "| clients | plans/s | median latency | p95 latency |\n|---:|---:|---:|---:|\n";
    for (int clients : client_counts) {
      std::vector<std::vector<double>> lat(clients);
      const auto t0 = Clock::now();
      std::vector<std::thread> threads;
      for (int c = 0; c < clients; ++c)
        threads.emplace_back([&, c] {
          auto s = v1::PlanningService::NewStub(server.channel());
          for (int k = 0; k < per_client; ++k) {
            const std::size_t i = (c * per_client + k) % missions.size();
            grpc::ClientContext ctx;
            v1::PlanResponse resp;
            const auto t = Clock::now();
            if (s->Plan(&ctx, to_request(map_id, missions[i], 1000 + i), &resp).ok()) lat[c].push_back(ms_since(t));
          }
        });
      for (auto& t : threads) t.join();
      const double secs = ms_since(t0) / 1000;
      std::vector<double> all;
      for (auto& l : lat) all.insert(all.end(), l.begin(), l.end());
      md << "| " << clients << " | **" << fmt(all.size() / secs) << "** | " << fmt(bench::percentile(all, 0.5)) << " ms | "
         << fmt(bench::percentile(all, 0.95)) << " ms |\n";
      std::fprintf(stderr, "bench: %d clients done\n", clients);
    }
    server.stop();

    // Overload: many clients sending plans back to back for a while at a server with its
    // default pool (workers = hardware threads, queue 2 x workers). What comes back, and how
    // long the accepted plans took against the idle p99 (one client, measured above).
    if (overload_clients > 0 && overload_s > 0) {
      test::ServerProcess busy(work + "/data");
      std::map<std::string, int> codes;
      std::vector<double> accepted;
      std::mutex mu;
      const auto t0 = Clock::now();
      std::vector<std::thread> threads;
      for (int c = 0; c < overload_clients; ++c)
        threads.emplace_back([&, c] {
          auto s = v1::PlanningService::NewStub(busy.channel());
          for (int k = 0; ms_since(t0) < overload_s * 1000; ++k) {
            const std::size_t i = (c * 7919 + k) % missions.size();
            grpc::ClientContext ctx;
            v1::PlanResponse resp;
            const auto t = Clock::now();
            const grpc::Status st = s->Plan(&ctx, to_request(map_id, missions[i], 1000 + i), &resp);
            const double ms = ms_since(t);
            std::lock_guard<std::mutex> lock(mu);
            ++codes[st.ok() ? "OK" : std::to_string(st.error_code())];
            if (st.ok()) accepted.push_back(ms);
            else if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
              std::this_thread::sleep_for(std::chrono::milliseconds(5));  // a client backs off a little
          }
        });
      for (auto& t : threads) t.join();
      const double secs = ms_since(t0) / 1000;
      const double idle_p99 = bench::percentile(remote, 0.99), p99 = bench::percentile(accepted, 0.99);
      md << "\n#### Overload: " << overload_clients << " clients for " << fmt(overload_s, 0)
         << " s, default pool (FIFO, queue 2 x workers)\n\n| status | answers |\n|---|---:|\n";
      for (const auto& [code, count] : codes)
        md << "| " << (code == "OK" ? "OK" : code == "8" ? "RESOURCE_EXHAUSTED" : "code " + code) << " | " << count << " |\n";
      md << "\n| accepted plans/s | accepted p50 | accepted p99 | idle p99 (1 client) | p99 / idle p99 |\n|---:|---:|---:|---:|---:|\n| "
         << fmt(accepted.size() / secs) << " | " << fmt(bench::percentile(accepted, 0.5)) << " ms | " << fmt(p99)
         << " ms | " << fmt(idle_p99) << " ms | **" << fmt(p99 / idle_p99, 2) << "** |\n";
      busy.stop();
      std::fprintf(stderr, "bench: overload done\n");
    }
    std::fputs(md.str().c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-bench-service: error: %s\n", e.what());
    return 1;
  }
}
