// muons-bench-update: live maps. On a large stored map (default 316 x 316 m at 0.1 m, 10 M
// points), how long until the map is plannable again after UpdateMap adds a scan (100 k
// points) or removes a 10 x 10 m box, against uploading the same points whole (the re-ingest
// a client without updates pays), in the same run; and whether plans on the updated map equal
// plans on the whole upload; then more scans in a row, as a robot mapping while it drives.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "report.hpp"
#include "../tests/support/chunked_stream.hpp"
#include "../tests/support/server_process.hpp"
#include "cli_args.hpp"
#include "missions.hpp"
#include "muons/error.hpp"
#include "muons/map_edit.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/terrain_map.hpp"
#include "muons/v1/planning.grpc.pb.h"

namespace {

using namespace muons;
using Clock = std::chrono::steady_clock;
using bench::fmt;
using bench::ms_since;
// A field of /proc/meminfo (kB): Shmem counts the map arrays' pages (shared anonymous memory).
long meminfo_kb(const std::string& field) {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);)
    if (line.compare(0, field.size(), field) == 0) return std::stol(line.substr(field.size()));
  return 0;
}

std::string pcd_bytes(const PointList& pts, const std::string& path) {
  save_point_cloud(path, pts);
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Timed {
  double ms = 0;
  v1::MapInfo info;
  v1::UpdateMapResponse update;  // for updates: how the new version was made
};

std::string how(const Timed& t) {
  if (!t.update.incremental()) return "whole (" + t.update.rebuilt_whole_because() + ")";
  return std::to_string(t.update.recomputed_points()) + " points redone, " +
         std::to_string(t.update.surface_tiles_built()) + " Embree tiles built";
}

Timed upload(v1::PlanningService::Stub& stub, const std::string& name, const std::string& bytes) {
  grpc::ClientContext ctx;
  Timed t;
  const auto t0 = Clock::now();
  auto w = stub.UploadMap(&ctx, &t.info);
  v1::UploadMapRequest h;
  h.mutable_header()->set_name(name);
  h.mutable_header()->set_format(v1::MAP_FORMAT_PCD);
  const grpc::Status st = test::write_chunked(*w, h, bytes);
  if (!st.ok()) throw std::runtime_error("upload failed: " + st.error_message());
  t.ms = ms_since(t0);
  return t;
}

Timed update(v1::PlanningService::Stub& stub, const v1::MapUpdateHeader& header, const std::string& scan) {
  grpc::ClientContext ctx;
  Timed t;
  v1::UpdateMapResponse resp;
  const auto t0 = Clock::now();
  auto w = stub.UpdateMap(&ctx, &resp);
  v1::UpdateMapRequest h;
  *h.mutable_header() = header;
  const grpc::Status st = test::write_chunked(*w, h, scan);
  if (!st.ok()) throw std::runtime_error("update failed: " + st.error_message());
  t.ms = ms_since(t0);
  t.info = resp.map();
  t.update = resp;
  return t;
}

uint64_t get_version(v1::PlanningService::Stub& stub, const std::string& map) {
  grpc::ClientContext ctx;
  v1::GetMapRequest r;
  r.set_map(map);
  v1::MapInfo info;
  const grpc::Status st = stub.GetMap(&ctx, r, &info);
  if (!st.ok()) throw std::runtime_error("GetMap failed: " + st.error_message());
  return info.version();
}

v1::PlanResponse plan(v1::PlanningService::Stub& stub, const std::string& map, const bench::Mission& m) {
  v1::PlanRequest r;
  r.set_map(map);
  r.set_vehicle_profile("husky-paper");
  r.mutable_start()->set_x(m.sx);
  r.mutable_start()->set_y(m.sy);
  r.mutable_goal()->set_x(m.gx);
  r.mutable_goal()->set_y(m.gy);
  r.set_preset("PS3");
  r.set_seed(5);
  grpc::ClientContext ctx;
  v1::PlanResponse out;
  const grpc::Status st = stub.Plan(&ctx, r, &out);
  if (!st.ok()) throw std::runtime_error("plan failed: " + st.error_message());
  return out;
}

bool same_path(const v1::PlanResponse& a, const v1::PlanResponse& b) {
  if (a.outcome() != b.outcome() || a.waypoints_size() != b.waypoints_size()) return false;
  for (int i = 0; i < a.waypoints_size(); ++i)
    if (a.waypoints(i).x() != b.waypoints(i).x() || a.waypoints(i).y() != b.waypoints(i).y()) return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"size", "scan-points", "box", "more-scans"}, {});
    const double size = args.get("size") ? cli::parse_double("--size", *args.get("size")) : 316.0;
    const int scan_n = args.get("scan-points") ? cli::parse_int("--scan-points", *args.get("scan-points")) : 100000;
    const double box = args.get("box") ? cli::parse_double("--box", *args.get("box")) : 10.0;
    const int more = args.get("more-scans") ? cli::parse_int("--more-scans", *args.get("more-scans")) : 5;
    if (size < 30 || scan_n < 100 || box <= 0 || more < 0)
      throw InputError("--size", "needs --size >= 30, --scan-points >= 100, --box > 0, --more-scans >= 0");
    const std::string work = (std::filesystem::temp_directory_path() / ("muons-bench-upd-" + std::to_string(getpid()))).string();
    std::filesystem::create_directories(work);

    std::fprintf(stderr, "bench: generating %.0f x %.0f m...\n", size, size);
    synthetic::RoughTerrainOptions opt;
    opt.size = size;
    opt.seed = 1;
    const PointList pts = synthetic::rough_terrain(opt);
    // A scan: the map's own points in a square around (cx, cy), 1 cm higher (a fresh pass over
    // ground already mapped), as many as asked. The first near the middle.
    const double side = std::sqrt(scan_n) * 0.1;
    const auto scan_at = [&](double cx, double cy) {
      PointList out;
      for (const Point& p : pts)
        if (std::abs(p.x() - cx) < side / 2 && std::abs(p.y() - cy) < side / 2 && static_cast<int>(out.size()) < scan_n)
          out.push_back(p + Point(0, 0, 0.01f));
      return out;
    };
    const PointList scan = scan_at(10, -10);
    test::ServerProcess server(work + "/data", {"--max-points", "200000000", "--max-upload-bytes", "4000000000"});
    auto stub = v1::PlanningService::NewStub(server.channel());
    const std::string whole_bytes = pcd_bytes(pts, work + "/map.pcd");
    std::fprintf(stderr, "bench: uploading %zu points...\n", pts.size());
    const Timed base = upload(*stub, "site", whole_bytes);
    const std::string id = base.info.id();

    // A mission of up to 35 m along the x axis, past the part that changes. Planned once
    // first: a tile's Embree scene is built on the first cast that needs it, and an update
    // builds again at once only the changed tiles that were built (a robot plans where it maps).
    const double half = std::min(17.5, 0.4 * size);
    const bench::Mission m{-half, 0, half, 0};
    const auto t_cold = Clock::now();
    plan(*stub, id, m);
    const double first_plan_cold = ms_since(t_cold);

    // Add the scan.
    v1::MapUpdateHeader add;
    add.set_map(id);
    add.set_add_format(v1::MAP_FORMAT_PCD);
    const std::string scan_bytes = pcd_bytes(scan, work + "/scan.pcd");
    std::fprintf(stderr, "bench: adding a %zu-point scan...\n", scan.size());
    const Timed added = update(*stub, add, scan_bytes);
    const auto t_plan_add = Clock::now();
    const v1::PlanResponse after_add = plan(*stub, id, m);
    const double first_plan_add = ms_since(t_plan_add);

    // Remove a box.
    v1::MapUpdateHeader rm;
    rm.set_map(id);
    auto* r = rm.add_remove();
    r->set_min_x(0), r->set_min_y(10), r->set_max_x(box), r->set_max_y(10 + box);
    std::fprintf(stderr, "bench: removing a %.0f x %.0f m box...\n", box, box);
    const Timed removed = update(*stub, rm, "");
    const v1::PlanResponse after_rm = plan(*stub, id, m);

    // The same points uploaded whole: what a client without updates does.
    MapEdit e_add;
    e_add.add = scan;
    MapEdit e_rm;
    e_rm.remove.push_back({{{0, 10}, {box, 10}, {box, 10 + box}, {0, 10 + box}}, {}, {}});
    const PointList v2 = apply_edit(pts, e_add), v3 = apply_edit(v2, e_rm);
    std::fprintf(stderr, "bench: uploading the same points whole...\n");
    const Timed whole2 = upload(*stub, "whole-v2", pcd_bytes(v2, work + "/v2.pcd"));
    const bool equal_add = same_path(after_add, plan(*stub, whole2.info.id(), m));
    const Timed whole3 = upload(*stub, "whole-v3", pcd_bytes(v3, work + "/v3.pcd"));
    const bool equal_rm = same_path(after_rm, plan(*stub, whole3.info.id(), m));

    // A robot mapping as it drives: more scans, one after another, elsewhere on the site (the
    // server's steady state: its first update after an upload also pays for fresh memory).
    std::vector<double> later_ms, later_ingest;
    PointList v_last = v3;
    for (int k = 0; k < more; ++k) {
      const double a = 2.4 * k + 0.7, reach = 0.3 * size;
      MapEdit e;
      const double cx = reach * std::cos(a), cy = reach * std::sin(a);
      e.add = scan_at(cx, cy);
      std::fprintf(stderr, "bench: scan %d of %d more...\n", k + 1, more);
      plan(*stub, id, {cx - 12, cy, cx + 12, cy});  // across where the scan lands: its tiles built
      const Timed t = update(*stub, add, pcd_bytes(e.add, work + "/more.pcd"));
      later_ms.push_back(t.ms);
      later_ingest.push_back(t.update.ingest_ms());
      v_last = apply_edit(v_last, e);
    }
    bool equal_more = true;
    const v1::PlanResponse after_rm_last = plan(*stub, id, m);  // the latest version's
    if (more > 0) {
      const v1::PlanResponse& after_more = after_rm_last;
      const Timed whole_last = upload(*stub, "whole-last", pcd_bytes(v_last, work + "/last.pcd"));
      equal_more = same_path(after_more, plan(*stub, whole_last.info.id(), m));
    }
    // A restarted server's first plan on the map: its latest version opened from the tiles
    // saved beside it, against ingesting its points again (the tiles removed first).
    const std::vector<std::string> flags = {"--max-points", "200000000", "--max-upload-bytes", "4000000000"};
    const uint64_t latest = get_version(*stub, id);
    const std::string saved = work + "/data/maps/" + id + ".tiles/meta.v" + std::to_string(latest) + ".bin";
    for (int k = 0; k < 1200 && !std::filesystem::exists(saved); ++k)  // saved after the update's answer
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    // A process's resident memory by kind (MB): anonymous, file pages, shared memory.
    const auto resident = [](int pid) {
      std::ifstream in("/proc/" + std::to_string(pid) + "/status");
      std::string key;
      long kb = 0;
      std::string out;
      while (in >> key) {
        if (key == "RssAnon:" || key == "RssFile:" || key == "RssShmem:") {
          in >> kb;
          out += (out.empty() ? "" : ", ") + key.substr(3, key.size() - 4) + " " + std::to_string(kb / 1024) + " MB";
        }
      }
      return out;
    };
    std::string rss_opened, rss_ingested;
    const auto first_plan_after_restart = [&](bool keep_tiles, bool* same) {
      server.stop();
      if (!keep_tiles) std::filesystem::remove_all(work + "/data/maps/" + id + ".tiles");
      test::ServerProcess again(work + "/data", flags);
      auto s2 = v1::PlanningService::NewStub(again.channel());
      const auto t = Clock::now();
      const v1::PlanResponse p = plan(*s2, id, m);
      const double ms = ms_since(t);
      *same = same_path(p, after_rm_last);
      (keep_tiles ? rss_opened : rss_ingested) = resident(again.pid());
      again.stop();
      return ms;
    };
    std::fprintf(stderr, "bench: restarting the server...\n");
    bool same_opened = false, same_ingested = false;
    const double restart_opened = first_plan_after_restart(true, &same_opened);
    const double restart_ingested = first_plan_after_restart(false, &same_ingested);
    const auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v.empty() ? 0.0 : v[v.size() / 2];
    };

    // Where an update's time goes, in process (the server's ingest without the RPC, parsing and
    // fsync): the library's TerrainMap::update on the same points, twice (the first on fresh
    // pages, as a server that just freed the version before; the second on recycled ones).
    std::fprintf(stderr, "bench: the scan's update in process...\n");
    const auto in_process = TerrainMap::build(PointList(pts));
    in_process->caster().build_all();  // as after plans everywhere: the update builds its tiles anew
    const PointTiles raw(pts);  // as the server holds a map's points between updates
    std::ostringstream phases;
    for (int rep = 0; rep < 2; ++rep) {
      PointList removed;
      const auto t_edit = Clock::now();
      const PointTiles edited = apply_edit(raw, e_add, nullptr, &removed);
      const double edit_ms = ms_since(t_edit);
      const long shmem_before = meminfo_kb("Shmem:");
      const auto t_update = Clock::now();
      const auto next = TerrainMap::update(*in_process, edited, removed, scan);
      const double update_ms = ms_since(t_update);
      const long shmem_added = meminfo_kb("Shmem:") - shmem_before;  // the new version's own pages
      const MapStats& st = next->stats();
      phases << "| " << (rep ? "again (recycled pages)" : "first (fresh pages)") << " | " << fmt(edit_ms, 0) << " ms | **"
             << fmt(update_ms, 0) << " ms** | " << fmt(st.index_ms, 0) << " ms | " << fmt(st.normals_ms, 0) << " ms ("
             << st.recomputed_points << " points) | " << fmt(st.embree_ms, 0) << " ms (" << st.tiles_built << " tiles) | "
             << st.tiles_shared << " of " << next->grid().runs().size() << " | " << fmt(shmem_added / 1024.0, 0) << " MB |\n";
    }

    std::ostringstream md;
    md << "Machine: " << bench::cpu_model() << ", " << std::thread::hardware_concurrency()
       << " hardware threads. Map: procedural rough terrain " << size << " x " << size << " m at 0.1 m, "
       << pts.size() << " points; muons-server over loopback.\n\n"
       << "| change | UpdateMap (until plannable) | the same points uploaded whole | ratio | of which ingest (update / whole) | "
          "how the update made the map | plans equal |\n|---|---:|---:|---:|---:|---|---|\n"
       << "| add a " << scan.size() << "-point scan | **" << fmt(added.ms, 0) << " ms** | " << fmt(whole2.ms, 0) << " ms | "
       << fmt(added.ms / whole2.ms, 3) << " | " << fmt(added.update.ingest_ms(), 0) << " / " << fmt(whole2.info.ingest_ms(), 0)
       << " ms | " << how(added) << " | " << (equal_add ? "yes" : "NO") << " |\n"
       << "| remove a " << box << " x " << box << " m box | **" << fmt(removed.ms, 0) << " ms** | " << fmt(whole3.ms, 0)
       << " ms | " << fmt(removed.ms / whole3.ms, 3) << " | " << fmt(removed.update.ingest_ms(), 0) << " / "
       << fmt(whole3.info.ingest_ms(), 0) << " ms | " << how(removed) << " | " << (equal_rm ? "yes" : "NO") << " |\n\n"
       << more << " more scans after these, one after another elsewhere (the server's steady state): UpdateMap **"
       << fmt(median(later_ms), 0) << " ms** median (" << fmt(later_ms.empty() ? 0 : *std::min_element(later_ms.begin(), later_ms.end()), 0)
       << "–" << fmt(later_ms.empty() ? 0 : *std::max_element(later_ms.begin(), later_ms.end()), 0) << " ms), ingest "
       << fmt(median(later_ingest), 0) << " ms median; plans after them equal the whole upload's: "
       << (equal_more ? "yes" : "NO") << ".\n\n"
       << "First plan after the upload, on tiles whose Embree scenes no cast had built (35 m, PS3, husky-paper): "
       << fmt(first_plan_cold, 0) << " ms; after the scan: " << fmt(first_plan_add, 0) << " ms. Initial upload: "
       << fmt(base.ms, 0) << " ms. Before each later scan a 24 m plan across where it lands.\n\n"
       << "A restarted server's first plan on the map (its latest version): **" << fmt(restart_opened, 0)
       << " ms** opened from the tiles saved beside it, " << fmt(restart_ingested, 0)
       << " ms ingesting its points again (" << fmt(restart_opened / restart_ingested, 3) << " x); the same path as before "
       << "the restart: " << (same_opened && same_ingested ? "yes" : "NO") << ". The server's resident memory after that plan: "
       << rss_opened << " (opened); " << rss_ingested << " (ingested).\n\n"
       << "The scan's update in process (TerrainMap::update, no RPC):\n\n"
       << "| run | apply_edit | update | layout passes and the tiles written | normals and roughness | "
          "Embree tiles | tiles on the version before's pages | memory the version adds (Shmem) |\n"
          "|---|---:|---:|---:|---:|---:|---:|---:|\n"
       << phases.str();
    std::fputs(md.str().c_str(), stdout);
    std::filesystem::remove_all(work);
    return equal_add && equal_rm && equal_more ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-bench-update: error: %s\n", e.what());
    return 2;
  }
}
