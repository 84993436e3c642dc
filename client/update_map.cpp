// muons-client update: changes a stored map as one new version (UpdateMap): boxes and
// polygons removed, a scan added, the space its beams passed through cleared.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "client.hpp"
#include "muons/error.hpp"

namespace muons::client {

int cmd_update(Client& c, const cli::Args& a, const std::string& map) {
  v1::UpdateMapRequest first;
  v1::MapUpdateHeader* h = first.mutable_header();
  h->set_map(map);
  if (auto v = a.get("expect-version")) {
    const long long n = cli::parse_int("--expect-version", *v);
    if (n < 1) throw InputError("--expect-version", "must be a version, 1 or more");
    h->set_expected_version(static_cast<uint64_t>(n));
  }
  for (const std::string& b : a.all("remove-box")) {
    const auto v = cli::parse_list("--remove-box", b, 4, 6);
    if (v.size() == 5) throw InputError("--remove-box", "X0,Y0,X1,Y1 or X0,Y0,X1,Y1,Z0,Z1, not 5 numbers");
    v1::MapRegion* r = h->add_remove();
    r->set_min_x(v[0]), r->set_min_y(v[1]), r->set_max_x(v[2]), r->set_max_y(v[3]);
    if (v.size() == 6) r->set_z_min(v[4]), r->set_z_max(v[5]);
  }
  for (const std::string& p : a.all("remove-polygon")) {
    const auto v = cli::parse_list("--remove-polygon", p, 6, 2000);
    if (v.size() % 2) throw InputError("--remove-polygon", "X,Y pairs: an odd count of numbers was given");
    v1::MapRegion* r = h->add_remove();
    for (std::size_t i = 0; i < v.size(); i += 2) {
      v1::XY* xy = r->add_polygon();
      xy->set_x(v[i]);
      xy->set_y(v[i + 1]);
    }
  }
  std::string scan;
  if (auto path = a.get("add")) {
    h->set_add_format(file_format(*path, a.get("format"), "--format"));
    scan = cli::read_file(*path, "--add");
    if (scan.empty()) throw InputError("--add", *path + " is empty");
    h->set_units(a.get("units").value_or(""));
    h->set_drop_non_finite(a.flag("drop-non-finite"));
  }
  if (auto o = a.get("origin")) {
    if (!a.get("add")) throw InputError("--origin", "the scan's sensor origin needs --add SCAN");
    const auto v = cli::parse_list("--origin", *o, 3, 3);
    h->mutable_sensor_origin()->set_x(v[0]);
    h->mutable_sensor_origin()->set_y(v[1]);
    h->mutable_sensor_origin()->set_z(v[2]);
  }
  if (h->remove().empty() && scan.empty())
    throw InputError("update", "give --add SCAN, --remove-box or --remove-polygon (an update must change something)");
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::UpdateMapResponse resp;
  auto writer = c.stub->UpdateMap(&ctx, &resp);
  bool ok = writer->Write(first);
  SendProgress progress("sending the scan", scan.size());
  for (std::size_t off = 0; ok && off < scan.size(); off += 1 << 20) {
    v1::UpdateMapRequest chunk;
    chunk.set_chunk(scan.substr(off, 1 << 20));
    ok = writer->Write(chunk);
    progress.sent(std::min(scan.size(), off + (1 << 20)));
  }
  progress.done();
  writer->WritesDone();
  // The server makes the new version before it answers: near the edit only when the version
  // before is in memory (well under a second), else the whole map (seconds for millions of points).
  const std::string next =
      h->expected_version() ? "version " + std::to_string(h->expected_version() + 1) : std::string("the next version");
  std::fprintf(stderr, "muons-client: the server is making %s of %s...\n", next.c_str(), map.c_str());
  const grpc::Status st = writer->Finish();
  if (!st.ok()) return rpc_failed(st);
  if (c.json) {
    std::cout << to_json(resp);
    return 0;
  }
  const v1::MapInfo& m = resp.map();
  const std::string how = resp.incremental()
                              ? "redone near the edit: " + std::to_string(resp.recomputed_points()) + " points, " +
                                    std::to_string(resp.surface_tiles_built()) + " ray-cast tiles"
                              : "made whole: " + resp.rebuilt_whole_because();
  std::printf("%s version %llu: %llu points (%llu removed in regions, %llu cleared by the scan's beams, %llu added), "
              "ingest %.0f ms (%s); versions kept %llu to %llu\n",
              m.id().c_str(), static_cast<unsigned long long>(m.version()),
              static_cast<unsigned long long>(m.point_count()), static_cast<unsigned long long>(resp.removed_in_regions()),
              static_cast<unsigned long long>(resp.cleared_by_beams()), static_cast<unsigned long long>(resp.added()),
              resp.ingest_ms(), how.c_str(), static_cast<unsigned long long>(m.oldest_version()),
              static_cast<unsigned long long>(m.version()));
  return 0;
}

}  // namespace muons::client
