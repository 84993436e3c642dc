#include "map_store.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "muons/error.hpp"
#include "durable_file.hpp"
#include "map_log.hpp"
#include "muons/hash.hpp"
#include "service_errors.hpp"

namespace muons::server {
namespace {

// Names and frames go into one header line each: percent-encode anything but printable ASCII.
std::string encode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c > 0x20 && c < 0x7f && c != '%') out += static_cast<char>(c);
    else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

std::string decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

// A file or directory removed, if it is there; a failure leaves it (a cache, or scratch the next
// start removes) without hiding the error that led here.
void remove_quietly(const std::string& path) {
  std::error_code ignored;
  std::filesystem::remove_all(path, ignored);
}

// After a map is built, or memory let go of within --max-loaded-points: what a build's windows,
// raw squares and Embree scenes held goes back to the system, not kept by the allocator's
// arenas for the next one (a site's squares are a gigabyte in pieces of a megabyte).
void release_freed_memory() { malloc_trim(0); }

std::string new_id() {
  static std::mutex mu;
  static std::random_device rd;
  std::lock_guard<std::mutex> lock(mu);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%08x%08x", rd(), rd());
  return buf;
}

int64_t now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const char* extension_of(CloudFormat f) {
  switch (f) {
    case CloudFormat::Ply: return "ply";
    case CloudFormat::RawXyz: return "xyz";
    case CloudFormat::Las: return "las";
    case CloudFormat::GeoTiff: return "tif";
    default: return "pcd";
  }
}

// Reads a stored map file's record and checks its size and checksum; throws on damage.
// A stored map file's header comments ("# muons KEY VALUE"), up to its DATA line: its byte
// count, the point count and whether the data is binary go to the out-parameters.
std::map<std::string, std::string> read_header(std::ifstream& in, std::size_t& header_bytes, std::size_t& points,
                                               bool& have_data) {
  std::map<std::string, std::string> kv;
  header_bytes = 0, points = 0, have_data = false;
  for (std::string line; std::getline(in, line);) {
    header_bytes += line.size() + 1;
    if (line.rfind("# muons ", 0) == 0) {
      std::istringstream ss(line.substr(8));
      std::string key, value;
      ss >> key >> value;
      kv[key] = value;
    } else if (line.rfind("POINTS ", 0) == 0) {
      points = std::stoull(line.substr(7));
    } else if (line.rfind("DATA ", 0) == 0) {
      have_data = line == "DATA binary";
      break;
    }
    if (header_bytes > 65536) break;
  }
  return kv;
}

// The version a stored map file holds, from its header alone (1: never folded).
uint64_t base_version_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::size_t header_bytes = 0, points = 0;
  bool have_data = false;
  auto kv = read_header(in, header_bytes, points, have_data);
  if (!have_data || kv["version"] != "1") throw std::runtime_error(path + " is not a muons map file");
  return kv.count("base_version") ? std::stoull(kv.at("base_version")) : 1;
}

MapRecord read_record(const std::string& path, uint64_t& file_bytes, uint64_t* base_version = nullptr) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open");
  std::size_t header_bytes = 0, points = 0;
  bool have_data = false;
  std::map<std::string, std::string> kv = read_header(in, header_bytes, points, have_data);
  if (!have_data || kv["version"] != "1") throw std::runtime_error("not a muons map file");
  struct stat st {};
  stat(path.c_str(), &st);
  file_bytes = static_cast<uint64_t>(st.st_size);
  if (file_bytes != header_bytes + points * 12)
    throw std::runtime_error("size " + std::to_string(file_bytes) + " bytes, expected " +
                             std::to_string(header_bytes + points * 12));
  // The sum over the points in 1 MiB pieces (FNV-1a carries on from one to the next): a 100 M-point
  // site is checked without holding its 1.2 GB.
  std::vector<char> piece(1 << 20);
  uint64_t sum = kFnv1a64Empty;
  for (uint64_t left = uint64_t{points} * 12; left > 0;) {
    const std::size_t n = static_cast<std::size_t>(std::min<uint64_t>(left, piece.size()));
    if (!in.read(piece.data(), static_cast<std::streamsize>(n))) throw std::runtime_error("ends early");
    sum = fnv1a64(piece.data(), n, sum);
    left -= n;
  }
  char want[17];
  std::snprintf(want, sizeof want, "%016llx", static_cast<unsigned long long>(sum));
  if (kv["checksum"] != want) throw std::runtime_error("checksum mismatch");
  MapRecord r;
  try {
    r.id = kv.at("id");
    r.name = decode(kv.at("name"));
    r.frame = decode(kv["frame"]);
    r.format = parse_cloud_format(kv.at("format"));
    r.points = points;
    r.spacing = std::stod(kv.at("spacing"));
    r.upload_bytes = std::stoull(kv.at("upload_bytes"));
    r.ingest_ms = std::stod(kv.at("ingest_ms"));
    r.created_unix_ms = std::stoll(kv.at("created_ms"));
    r.non_finite_removed = std::stoull(kv.at("non_finite_removed"));
    if (kv.count("not_ground_removed")) r.not_ground_removed = std::stoull(kv.at("not_ground_removed"));  // older maps lack it
    if (kv.count("outliers_removed")) r.outliers_removed = std::stoull(kv.at("outliers_removed"));
    // Maps stored before the filter existed were ingested with every point: keep it that way.
    r.keep_outliers = kv.count("keep_outliers") ? kv.at("keep_outliers") == "1" : true;
    if (kv.count("units")) r.units = decode(kv.at("units"));  // older maps: read as metres
    if (kv.count("unit_m")) {  // older maps: 1 (GIS outputs in metres)
      const std::string& u = kv.at("unit_m");
      r.xy_unit_m = std::stod(u);
      r.z_unit_m = std::stod(u.substr(u.find(',') + 1));
    }
    if (kv.count("crs")) r.crs = decode(kv.at("crs"));
    r.version = kv.count("base_version") ? std::stoull(kv.at("base_version")) : 1;  // maps never updated: 1
    if (r.version < 1) throw std::runtime_error("bad base_version");
    if (base_version) *base_version = r.version;
    r.oldest_version = r.version;
    r.updated_unix_ms = kv.count("updated_ms") ? std::stoll(kv.at("updated_ms")) : r.created_unix_ms;
    std::istringstream b(kv.at("bounds"));
    char comma;
    b >> r.bounds.min.x() >> comma >> r.bounds.min.y() >> comma >> r.bounds.min.z() >> comma >> r.bounds.max.x() >>
        comma >> r.bounds.max.y() >> comma >> r.bounds.max.z();
    if (kv.count("origin")) {  // older maps have none: their points are the file's own
      std::istringstream o(kv.at("origin"));
      o >> r.origin.x() >> comma >> r.origin.y() >> comma >> r.origin.z();
      if (!o || !r.origin.allFinite()) throw std::runtime_error("bad origin");
    }
  } catch (const std::exception&) {
    throw std::runtime_error("incomplete muons header");
  }
  return r;
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 19 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

uint64_t inode_of(const std::string& path, uint64_t* size = nullptr) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return 0;
  if (size) *size = static_cast<uint64_t>(st.st_size);
  return static_cast<uint64_t>(st.st_ino);
}

}  // namespace

MapKey parse_map_key(const std::string& key) {
  const std::size_t at = key.rfind('@');
  if (at == std::string::npos || at == 0 || !all_digits(key.substr(at + 1))) return {key, std::nullopt};
  return {key.substr(0, at), std::stoull(key.substr(at + 1))};
}

MapStore::MapStore(std::string data_dir, StoreLimits limits)
    : dir_(std::move(data_dir)),
      limits_(limits),
      saver_(
          [this](const std::string& id) {
            std::lock_guard<std::mutex> lock(mu_);
            return entries_.count(id) > 0;
          },
          [this](const std::string& id, const std::string& dir, uint64_t version, const std::shared_ptr<const TerrainMap>& map) {
            use_saved(id, dir, version, map);
            measure_tiles();
          }) {
  make_dir(dir_);
  make_dir(dir_ + "/maps");
  make_dir(dir_ + "/tmp");
  make_dir(dir_ + "/damaged");
  // Each server keeps its temporary files under tmp/<host>, so replicas sharing the data
  // directory never remove each other's uploads in progress.
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::string h = host[0] ? host : "localhost";
  for (char& c : h)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  tmp_ = dir_ + "/tmp/" + h;
  make_dir(tmp_);
  for (const std::string& f : list_dir(tmp_)) remove_quietly(tmp_ + "/" + f);  // an unfinished upload's file or tiles
  {
    std::lock_guard<std::mutex> lock(mu_);
    refresh_locked();
  }
  measure_tiles();
}

void MapStore::measure_tiles() {
  uint64_t n = 0;
  std::error_code ec;
  for (const std::string& f : list_dir(dir_ + "/maps")) {
    if (f.size() < 6 || f.compare(f.size() - 6, 6, ".tiles") != 0) continue;
    for (std::filesystem::directory_iterator it(dir_ + "/maps/" + f, ec), end; !ec && it != end; it.increment(ec)) {
      const auto bytes = it->is_regular_file(ec) ? it->file_size(ec) : 0;
      if (!ec) n += bytes;
      ec.clear();
    }
    ec.clear();
  }
  tile_bytes_ = n;
}

// Brings the registry in line with maps/: new files (another replica's uploads) are verified
// and added, damaged ones set aside, entries whose file is gone (deleted elsewhere) dropped.
void MapStore::refresh_locked() {
  std::set<std::string> present;
  for (const std::string& f : list_dir(dir_ + "/maps")) {
    if (f.size() < 5 || f.substr(f.size() - 4) != ".pcd") continue;  // not .updates, .lock
    const std::string id = f.substr(0, f.size() - 4);
    present.insert(id);
    if (entries_.count(id)) continue;
    const std::string path = dir_ + "/maps/" + f;
    try {
      Entry e;
      e.record = read_record(path, e.file_bytes, &e.base_version);
      if (e.record.id != id) throw std::runtime_error("file name does not match its id");
      e.versions.push_back(Version::of(e.record));
      entries_[id] = std::move(e);
    } catch (const std::exception& ex) {
      const std::string aside = dir_ + "/damaged/" + f + "." + std::to_string(now_unix_ms());
      std::rename(path.c_str(), aside.c_str());
      set_aside_.push_back(aside + " (" + ex.what() + ")");
    }
  }
  for (auto it = entries_.begin(); it != entries_.end();)
    it = present.count(it->first) || it->second.loading.valid() ? std::next(it) : entries_.erase(it);
  // Saved tiles of maps deleted (here while their save ran, or by a server that stopped). The
  // map file is looked for now, not in the listing above: another server's upload may have
  // written its file and its tiles since.
  for (const std::string& f : list_dir(dir_ + "/maps")) {
    const std::size_t dot = f.rfind(".tiles");
    if (dot == std::string::npos || dot + 6 != f.size() || std::filesystem::exists(map_path(f.substr(0, dot)))) continue;
    remove_quietly(dir_ + "/maps/" + f);
  }
  // Versions from the update logs (an unreadable log is tried again on the map's next request).
  for (auto& [id, e] : entries_) {
    try {
      sync_log_locked(id, e);
    } catch (const std::exception&) {
    }
  }
}

std::string MapStore::map_path(const std::string& id) const { return dir_ + "/maps/" + id + ".pcd"; }
std::string MapStore::tiles_dir(const std::string& id) const { return dir_ + "/maps/" + id + ".tiles"; }

void MapStore::use_saved(const std::string& id, const std::string& dir, uint64_t version,
                         const std::shared_ptr<const TerrainMap>& map) {
  const auto held = [&] {
    auto it = entries_.find(id);
    return it != entries_.end() && it->second.map == map && it->second.record.version == version;
  };
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!held()) return;  // evicted, updated or deleted meanwhile
  }
  // The same map, bit for bit, with the scenes casts built; its arrays now on the tiles' files
  // (read again when dropped), not in memory that only this process can free.
  std::shared_ptr<const TerrainMap> opened;
  try {
    opened = TerrainMap::open(dir, version, map.get());
  } catch (const std::exception&) {
    return;
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (held()) hold_locked(entries_.at(id), std::move(opened));
}

std::unique_ptr<MapUpload> MapStore::begin_upload(UploadHeader h) {
  if (h.name.empty() || h.name.size() > 128) throw InputError("header.name", "must be 1 to 128 characters");
  for (unsigned char c : h.name)
    if (c < 0x20) throw InputError("header.name", "must not contain control characters");
  if (h.frame.size() > 128) throw InputError("header.frame", "must be at most 128 characters");
  if (h.format == CloudFormat::Auto) throw InputError("header.format", "must be PCD, PLY, XYZ, LAS or GEOTIFF");
  if (!h.units.empty()) length_unit_metres(h.units, "header.units");
  if (h.ground_only && h.format != CloudFormat::Las)
    throw InputError("header.ground_only", "needs a LAS upload (its points carry a classification), not " +
                                               std::string(cloud_format_name(h.format)));
  const std::string id = new_id();
  const std::string path = tmp_ + "/" + id + ".upload." + extension_of(h.format);
  return std::unique_ptr<MapUpload>(new MapUpload(*this, std::move(h), id, path));
}

MapUpload::MapUpload(MapStore& store, UploadHeader header, std::string id, std::string path)
    : store_(store), header_(std::move(header)), id_(std::move(id)), path_(std::move(path)) {
  fd_ = open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw sys_error("cannot create " + path_);
}

MapUpload::~MapUpload() {
  if (fd_ >= 0) close(fd_);
  std::remove(path_.c_str());
}

void MapUpload::write(const std::string& bytes) {
  if (bytes_ + bytes.size() > store_.limits_.max_upload_bytes)
    throw LimitError("upload is larger than the server's limit of " + std::to_string(store_.limits_.max_upload_bytes) +
                     " bytes");
  write_all(fd_, bytes.data(), bytes.size(), path_);
  bytes_ += bytes.size();
}

MapRecord MapUpload::commit() {
  close(fd_);
  fd_ = -1;
  LoadOptions lo;
  lo.format = header_.format;
  lo.non_finite = header_.drop_non_finite ? NonFinitePolicy::Remove : NonFinitePolicy::Reject;
  lo.ground_only = header_.ground_only;
  lo.units = header_.units;
  LoadedCloud cloud;
  try {
    cloud = load_point_cloud(path_, lo);
  } catch (const InputError& e) {
    // The temporary path means nothing to the client: name the map instead.
    const std::string what = e.what();
    throw InputError("map '" + header_.name + "'", what.substr(std::min(what.size(), e.field().size() + 2)));
  }
  if (cloud.points.size() > store_.limits_.max_points)
    throw LimitError("map has " + std::to_string(cloud.points.size()) + " points, more than the server's limit of " +
                     std::to_string(store_.limits_.max_points));
  // The raw points in squares, kept with the map: the next update edits the squares it
  // reaches and redoes the map only there. The map is built tile by tile straight into its
  // saved tiles, so that a site larger than memory's share for it never has its arrays in
  // memory whole: in this server's temporary directory until the map file exists (no
  // replica takes them for a deleted map's), then moved beside it.
  auto points = std::make_shared<const PointTiles>(std::move(cloud.points));
  const std::string tiles = store_.tmp_ + "/" + id_ + ".tiles";
  std::shared_ptr<const TerrainMap> map;
  try {
    MapOptions mo;
    mo.remove_outliers = !header_.keep_outliers;
    mo.max_extent = store_.limits_.max_extent_m;
    map = TerrainMap::build_saved(*points, mo, cloud.origin, tiles, 1);
  } catch (const InputError& e) {
    remove_quietly(tiles);
    throw InputError("map '" + header_.name + "'", e.what());
  } catch (...) {
    remove_quietly(tiles);
    throw;
  }
  // Stored square by square (a map depends on its points, not their order).
  MapRecord r;
  try {
    r = store_.store_ingested(header_, id_, *points, *map, bytes_, cloud.report);
  } catch (...) {
    remove_quietly(tiles);
    throw;
  }
  committed_ = true;
  try {  // the map opened where its tiles now lie, for the saves of its next versions
    std::filesystem::rename(tiles, store_.tiles_dir(id_));
    map = TerrainMap::open(store_.tiles_dir(id_), r.version);
  } catch (const std::exception&) {  // a cache: the map is stored, and loads ingest it without
    remove_quietly(tiles);
  }
  store_.measure_tiles();
  {
    std::lock_guard<std::mutex> lock(store_.mu_);
    if (auto it = store_.entries_.find(id_); it != store_.entries_.end()) {
      it->second.raw = points;
      it->second.raw_version = r.version;
    }
    store_.add_loaded_locked(id_, map);
  }
  release_freed_memory();
  r.loaded = true;
  return r;
}

MapRecord MapStore::store_ingested(const UploadHeader& h, const std::string& id, const PointTiles& points,
                                   const TerrainMap& map, uint64_t upload_bytes, const LoadReport& report) {
  MapRecord r;
  r.id = id;
  r.name = h.name;
  r.frame = h.frame;
  r.format = h.format;
  r.points = points.size();
  r.bounds = map.world_bounds();
  r.origin = map.origin();
  r.spacing = map.stats().spacing;
  r.upload_bytes = upload_bytes;
  r.ingest_ms = map.stats().total_ms;
  r.created_unix_ms = now_unix_ms();
  r.updated_unix_ms = r.created_unix_ms;
  r.non_finite_removed = report.non_finite_removed;
  r.not_ground_removed = report.not_ground_removed;
  r.outliers_removed = map.stats().outliers_removed;
  r.keep_outliers = h.keep_outliers;
  r.units = report.units;
  r.crs = report.crs;
  r.xy_unit_m = report.xy_unit_m;
  r.z_unit_m = report.z_unit_m;

  const uint64_t file_bytes = write_map_file(r, 1, points);
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entries_[id];
  e.record = r;
  e.file_bytes = file_bytes;
  e.versions = {Version::of(r)};
  return r;
}

namespace {

// The points' own bytes are a map file's body (x y z float32 each): no copy of a site's points.
static_assert(sizeof(Point) == 3 * sizeof(float), "a point is its three floats");
std::string_view bytes_of(const PointList& points) {
  return {reinterpret_cast<const char*>(points.data()), points.size() * sizeof(Point)};
}

}  // namespace

uint64_t MapStore::write_map_file(const MapRecord& r, uint64_t base_version, const PointList& points) {
  return write_map_file(r, base_version, {bytes_of(points)}, points.size());
}

uint64_t MapStore::write_map_file(const MapRecord& r, uint64_t base_version, const PointTiles& points) {
  std::vector<std::string_view> body;
  for (const PointTiles::Tile& t : points.tiles()) body.push_back(bytes_of(*t.points));
  return write_map_file(r, base_version, body, points.size());
}

uint64_t MapStore::write_map_file(const MapRecord& r, uint64_t base_version, const std::vector<std::string_view>& body,
                                  std::size_t points) {
  uint64_t sum = kFnv1a64Empty;
  for (std::string_view part : body) sum = fnv1a64(part.data(), part.size(), sum);
  char checksum[17];
  std::snprintf(checksum, sizeof checksum, "%016llx", static_cast<unsigned long long>(sum));
  std::ostringstream hdr;
  hdr.precision(17);
  hdr << "# .PCD v0.7 - muons map\n# muons version 1\n# muons id " << r.id << "\n# muons name " << encode(r.name)
      << "\n# muons frame " << encode(r.frame) << "\n# muons format " << cloud_format_name(r.format)
      << "\n# muons created_ms " << r.created_unix_ms << "\n# muons upload_bytes " << r.upload_bytes
      << "\n# muons non_finite_removed " << r.non_finite_removed << "\n# muons not_ground_removed "
      << r.not_ground_removed << "\n# muons outliers_removed " << r.outliers_removed << "\n# muons keep_outliers "
      << (r.keep_outliers ? 1 : 0) << "\n# muons units " << encode(r.units) << "\n# muons crs " << encode(r.crs)
      << "\n# muons unit_m " << r.xy_unit_m << "," << r.z_unit_m
      << "\n# muons ingest_ms " << r.ingest_ms
      << "\n# muons spacing " << r.spacing << "\n# muons bounds " << r.bounds.min.x() << "," << r.bounds.min.y() << ","
      << r.bounds.min.z() << "," << r.bounds.max.x() << "," << r.bounds.max.y() << "," << r.bounds.max.z()
      << "\n# muons origin " << r.origin.x() << "," << r.origin.y() << "," << r.origin.z();
  if (base_version > 1) hdr << "\n# muons base_version " << base_version << "\n# muons updated_ms " << r.updated_unix_ms;
  hdr << "\n# muons checksum " << checksum << "\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
      << points << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points << "\nDATA binary\n";
  const std::string header = hdr.str();
  std::vector<std::string_view> parts{header};
  parts.insert(parts.end(), body.begin(), body.end());
  write_file_durably(dir_ + "/maps", r.id + ".pcd", parts, tmp_ + "/" + r.id + ".pcd.partial");
  return header.size() + points * sizeof(Point);
}

std::string MapStore::resolve_locked(const std::string& key) {
  if (key.empty()) throw InputError("map", "is required (a map id or name)");
  if (entries_.count(key)) return key;
  refresh_locked();  // perhaps another replica stored it
  if (entries_.count(key)) return key;
  std::string found;
  int n = 0;
  for (const auto& [id, e] : entries_)
    if (e.record.name == key) {
      found = id;
      ++n;
    }
  if (n == 0) throw NotFoundError("no map with id or name '" + key + "'");
  if (n > 1) throw InputError("map", std::to_string(n) + " maps are named '" + key + "'; use the id");
  return found;
}

std::vector<MapRecord> MapStore::list() {
  std::lock_guard<std::mutex> lock(mu_);
  refresh_locked();
  std::vector<MapRecord> out;
  for (const auto& [id, e] : entries_) {
    out.push_back(e.record);
    out.back().loaded = e.map != nullptr;
  }
  std::sort(out.begin(), out.end(), [](const MapRecord& a, const MapRecord& b) {
    return a.created_unix_ms != b.created_unix_ms ? a.created_unix_ms < b.created_unix_ms : a.id < b.id;
  });
  return out;
}

MapRecord MapStore::find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto [id, version] = resolve_version_locked(key);
  const Entry& e = entries_.at(id);
  MapRecord r = record_at(e, version);
  r.loaded = version == e.record.version && e.map != nullptr;
  return r;
}

std::string MapStore::log_path(const std::string& id) const { return dir_ + "/maps/" + id + ".updates"; }

MapOptions MapStore::ingest_options(const MapRecord& r) const {
  MapOptions o;
  o.remove_outliers = !r.keep_outliers;
  o.max_extent = std::numeric_limits<double>::max();  // accepted once: never refused for a lowered limit
  return o;
}

std::pair<std::string, uint64_t> MapStore::resolve_version_locked(const std::string& key) {
  MapKey k = parse_map_key(key);
  std::string id;
  if (k.version) {
    try {  // a name that ends in "@digits" is still a name
      id = resolve_locked(key);
      k.version.reset();
    } catch (const NotFoundError&) {
      id = resolve_locked(k.map);
    }
  } else {
    id = resolve_locked(key);
  }
  Entry& e = entries_.at(id);
  sync_log_locked(id, e);
  const uint64_t latest = e.record.version;
  const uint64_t v = k.version.value_or(latest);
  if (v < e.base_version || v > latest)
    throw NotFoundError("map " + id + " has no version " + std::to_string(v) + " (versions kept: " +
                        std::to_string(e.base_version) + " to " + std::to_string(latest) + ")");
  return {id, v};
}

void MapStore::Version::describe(MapRecord& r) const {
  r.version = version;
  r.updated_unix_ms = time_unix_ms;
  r.points = points;
  r.bounds = bounds;
  r.spacing = spacing;
  r.ingest_ms = ingest_ms;
  r.outliers_removed = outliers_removed;
}

MapStore::Version MapStore::Version::of(const MapRecord& r) {
  return {r.version, r.updated_unix_ms, r.points, r.bounds, r.spacing, r.ingest_ms, r.outliers_removed};
}

MapStore::Version MapStore::Version::of(const UpdateRecord& u) {
  return {u.version, u.time_unix_ms, u.points, u.bounds, u.spacing, u.ingest_ms, u.outliers_removed};
}

void MapStore::apply_version_locked(Entry& e, const Version& v) {
  e.versions.push_back(v);
  v.describe(e.record);
  e.record.oldest_version = e.base_version;
}

void MapStore::sync_log_locked(const std::string& id, Entry& e) {
  uint64_t size = 0;
  const uint64_t inode = inode_of(log_path(id), &size);
  if (inode == 0) return;  // never updated
  if (inode != e.log_inode) {
    // A new log (the first update, or another server folded old versions into the map file):
    // the map file may have moved on too.
    if (e.log_inode != 0) {
      uint64_t bytes = 0, base = 1;
      const MapRecord fresh = read_record(map_path(id), bytes, &base);
      if (base != e.base_version) {
        e.record = fresh;
        e.file_bytes = bytes;
        e.base_version = base;
        e.versions = {Version::of(fresh)};
      }
    }
    e.log_inode = inode;
    e.log_end = 0;
  } else if (size == e.log_end) {
    return;
  }
  uint64_t end = 0;
  const std::vector<UpdateRecord> recs = read_update_log(log_path(id), e.log_end, end);
  e.log_end = end;
  bool moved = false;
  for (const UpdateRecord& u : recs) {
    if (u.version <= e.record.version) continue;  // already held (folded into the map file, or ours)
    if (u.version != e.record.version + 1) break;  // not contiguous: the log is being replaced; next call
    apply_version_locked(e, Version::of(u));
    moved = true;
  }
  if (moved) {  // another server's update: the map in memory is stale
    e.map.reset();
    e.raw.reset();
  }
  const uint64_t keep = e.versions.empty() ? 0 : e.versions.front().version;
  if (keep < e.base_version)
    e.versions.erase(e.versions.begin(), e.versions.begin() + static_cast<std::ptrdiff_t>(e.base_version - keep));
}

MapRecord MapStore::record_at(const Entry& e, uint64_t version) const {
  MapRecord r = e.record;
  for (const Version& v : e.versions)
    if (v.version == version) v.describe(r);
  r.oldest_version = e.base_version;
  return r;
}

PointList MapStore::points_at(const std::string& id, uint64_t version) {
  // The map file and the log are read separately; a server folding old versions in between
  // replaces both (file first), so a gap in the versions means: read them again.
  for (int attempt = 0; attempt < 5; ++attempt) {
    const uint64_t base = base_version_of(map_path(id));  // the header only: the points are read next
    if (base > version) throw NotFoundError("map " + id + " version " + std::to_string(version) + " is no longer kept");
    PointList pts = load_point_cloud(map_path(id)).points;
    uint64_t end = 0;
    uint64_t at = base;
    for (const UpdateRecord& u : read_update_log(log_path(id), 0, end)) {
      if (u.version <= at) continue;
      if (u.version != at + 1 || u.version > version) break;
      pts = apply_edit(pts, u.edit);
      at = u.version;
    }
    if (at == version) return pts;
  }
  throw DamagedError("map " + id + ": version " + std::to_string(version) + " cannot be read from its file and update log");
}

void MapStore::add_loaded_locked(const std::string& id, std::shared_ptr<const TerrainMap> map) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;  // deleted meanwhile
  hold_locked(it->second, std::move(map));
  it->second.loading = {};
  it->second.last_used = ++clock_;
  evict_locked();
}

void MapStore::hold_locked(Entry& e, std::shared_ptr<const TerrainMap> map) {
  if (e.map && e.map != map) e.earlier.push_back(e.map);
  e.map = std::move(map);
}

uint64_t MapStore::keep_within_limit() {
  bool freed = false;
  uint64_t held = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    SurfaceCaster::advance_epoch();  // the tiles used from here on are the recent ones
    freed = evict_locked(&held);
  }
  if (freed) release_freed_memory();
  return held;
}

uint64_t MapStore::held_by(const Entry& e) {
  if (!e.map) return 0;
  uint64_t n = e.raw ? e.record.points : 0;
  if (!e.map->on_files()) return n + e.record.points;
  for (const SurfaceCaster::BuiltTile& t : e.map->caster().built_tiles()) n += t.discs;
  return n;
}

// Within --max-loaded-points, the cheapest loss first: the raw squares of the maps used least
// recently (their next update reads its points again), then the ray-cast tiles no cast used for
// longest, of maps held on their tiles' files that no request holds (a tile's scene and pages
// come back when a query returns there), then whole maps, never the last one.
bool MapStore::evict_locked(uint64_t* held_after) {
  const uint64_t limit = limits_.max_loaded_points;
  uint64_t held = 0;
  bool freed = false;
  const auto done = [&] {
    if (held_after) *held_after = held;
    return freed;
  };
  std::vector<Entry*> by_age;
  for (auto& [id, e] : entries_) {
    if (!e.map) continue;
    held += held_by(e);
    by_age.push_back(&e);
  }
  if (held <= limit) return done();
  std::sort(by_age.begin(), by_age.end(), [](const Entry* a, const Entry* b) { return a->last_used < b->last_used; });
  for (Entry* e : by_age) {
    if (held <= limit) return done();
    if (!e->raw) continue;
    held -= e->record.points;
    e->raw.reset();
    freed = true;
  }
  struct Candidate {
    uint64_t used;
    std::size_t age;
    std::size_t tile;
    uint64_t discs;
  };
  std::vector<Candidate> tiles;
  for (std::size_t a = 0; a < by_age.size(); ++a) {
    Entry& e = *by_age[a];
    // Only the store holds it (a request gets a map from the store, under this lock), and no
    // version it replaced is held: no cast can run on its tiles.
    e.earlier.erase(std::remove_if(e.earlier.begin(), e.earlier.end(), [](const auto& w) { return w.expired(); }),
                    e.earlier.end());
    if (!e.map->on_files() || e.map.use_count() != 1 || !e.earlier.empty()) continue;
    for (const SurfaceCaster::BuiltTile& t : e.map->caster().built_tiles()) tiles.push_back({t.used, a, t.tile, t.discs});
  }
  std::sort(tiles.begin(), tiles.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.used, x.age, x.tile) < std::tie(y.used, y.age, y.tile);
  });
  for (const Candidate& c : tiles) {
    if (held <= limit) return done();
    by_age[c.age]->map->release_tile(c.tile);
    held -= c.discs;
    freed = true;
  }
  for (std::size_t a = 0, loaded = by_age.size(); a < by_age.size() && held > limit && loaded > 1; ++a, --loaded) {
    held -= held_by(*by_age[a]);
    by_age[a]->map.reset();  // in-flight requests keep their own reference
    by_age[a]->raw.reset();
    freed = true;
  }
  return done();
}

std::shared_ptr<const TerrainMap> MapStore::load(const std::string& key, std::string* id_out, uint64_t* version_out) {
  std::shared_future<std::shared_ptr<const TerrainMap>> wait;
  std::promise<std::shared_ptr<const TerrainMap>> promise;
  std::string id;
  uint64_t version = 0;
  MapRecord record;
  bool latest = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::tie(id, version) = resolve_version_locked(key);
    if (id_out) *id_out = id;
    if (version_out) *version_out = version;
    Entry& e = entries_.at(id);
    record = e.record;
    latest = version == e.record.version;
    if (latest) {
      e.last_used = ++clock_;
      if (e.map) return e.map;
      if (e.loading.valid()) {
        wait = e.loading;
      } else {
        e.loading = promise.get_future().share();
      }
    }
  }
  if (wait.valid()) return wait.get();
  const auto build = [&]() -> std::pair<std::shared_ptr<const TerrainMap>, std::shared_ptr<const PointTiles>> {
    // The latest version's saved tiles when they hold it (its points are read when an update
    // needs them); else, or when they cannot be opened, the points ingested.
    const std::string meta = tiles_dir(id) + "/meta.v" + std::to_string(version) + ".bin";
    if (latest && std::filesystem::exists(meta)) {
      try {
        auto map = TerrainMap::open(tiles_dir(id), version);
        ++loads_opened_;
        return {map, nullptr};
      } catch (const std::exception&) {
      }
    }
    if (latest) ++loads_ingested_;
    try {
      // Built tile by tile, as an upload is, into files of its own that it maps and that go at
      // once (the map keeps them while it lives): a site is never in memory whole.
      auto raw = std::make_shared<const PointTiles>(points_at(id, version));
      const std::string scratch = tmp_ + "/" + id + ".v" + std::to_string(version) + "." + new_id() + ".tiles";
      std::shared_ptr<const TerrainMap> map;
      try {
        map = TerrainMap::build_saved(*raw, ingest_options(record), record.origin, scratch, version);
      } catch (...) {
        remove_quietly(scratch);
        throw;
      }
      remove_quietly(scratch);
      return {map, raw};
    } catch (const InputError& e) {  // verified at start, so the disk changed under us
      const std::string aside = dir_ + "/damaged/" + id + ".pcd." + std::to_string(now_unix_ms());
      std::rename(map_path(id).c_str(), aside.c_str());
      std::lock_guard<std::mutex> lock(mu_);
      entries_.erase(id);
      set_aside_.push_back(aside + " (" + e.what() + ")");
      throw DamagedError("map " + id + " is damaged on disk and was set aside: " + e.what());
    }
  };
  if (!latest) return build().first;  // an older version: for this caller alone
  try {
    auto [map, raw] = build();
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto it = entries_.find(id); it != entries_.end()) {
        it->second.loading = {};
        if (it->second.record.version == version) {  // not updated meanwhile
          it->second.raw = raw;
          it->second.raw_version = version;
          add_loaded_locked(id, map);
        }
      }
    }
    release_freed_memory();
    promise.set_value(map);
    return map;
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto it = entries_.find(id); it != entries_.end()) it->second.loading = {};
    }
    promise.set_exception(std::current_exception());
    throw;
  }
}

MapRecord MapStore::update(const std::string& key, uint64_t expected_version,
                           const std::function<MapEdit(const MapRecord&)>& make_edit, UpdateReport* report) {
  std::string id;
  std::shared_ptr<std::mutex> serial;
  {
    std::lock_guard<std::mutex> lock(mu_);
    try {
      id = resolve_locked(key);
    } catch (const NotFoundError&) {
      const MapKey k = parse_map_key(key);
      if (!k.version) throw;
      resolve_locked(k.map);  // unknown map: NOT_FOUND; a known one: say why not
      throw InputError("map", "an update applies to the latest version: give the map's id or name without @" +
                                  std::to_string(*k.version));
    }
    serial = entries_.at(id).updating;
  }
  std::lock_guard<std::mutex> one_writer_here(*serial);
  UpdateLogWriter writer(log_path(id), dir_ + "/maps/" + id + ".lock");  // and one across servers
  MapRecord current;
  std::shared_ptr<const PointTiles> raw;
  std::shared_ptr<const TerrainMap> before;  // the current version's map, when in memory
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) throw NotFoundError("map " + id + " was deleted");
    Entry& e = it->second;
    sync_log_locked(id, e);  // other servers' updates, then a torn record cut off
    uint64_t end = 0;
    writer.read_new(e.log_end, end);
    e.log_end = end;
    current = e.record;
    if (e.raw && e.raw_version == current.version) raw = e.raw;
    before = e.map;  // the latest version's (sync_log_locked drops it when another server moved on)
  }
  if (expected_version != 0 && expected_version != current.version)
    throw ConflictError("map " + id + " is at version " + std::to_string(current.version) + ", the update expected " +
                        std::to_string(expected_version) + "; nothing was changed");
  if (!raw) raw = std::make_shared<const PointTiles>(points_at(id, current.version));
  UpdateRecord rec;
  rec.edit = make_edit(current);
  PointList removed;  // with the points added: where the map is redone
  EditReport edit_report;
  auto points = std::make_shared<const PointTiles>(apply_edit(*raw, rec.edit, &edit_report, &removed));
  if (points->size() > limits_.max_points)
    throw LimitError("the update makes " + std::to_string(points->size()) + " points, more than the server's limit of " +
                     std::to_string(limits_.max_points));
  MapOptions options = ingest_options(current);
  options.max_extent = limits_.max_extent_m;
  std::shared_ptr<const TerrainMap> map;
  try {
    // Redone where the edit reached when the version before is in memory (the same map as a
    // whole build, bit for bit), else built whole.
    map = before ? TerrainMap::update(*before, *points, removed, rec.edit.add, options, current.origin)
                 : TerrainMap::build(points->flatten(), options, current.origin);
  } catch (const InputError& e) {
    throw InputError("map '" + current.name + "'", std::string("the update would leave a map that cannot be used: ") + e.what());
  }
  if (report) {
    report->edit = edit_report;
    report->incremental = map->stats().incremental;
    report->rebuilt_whole_because = before ? map->stats().rebuilt_whole_because : "the version before was not in memory";
    report->recomputed_points = map->stats().recomputed_points;
    report->surface_tiles_built = map->stats().tiles_built;
    report->ingest_ms = map->stats().total_ms;
  }
  rec.version = current.version + 1;
  rec.time_unix_ms = now_unix_ms();
  rec.points = points->size();
  rec.bounds = map->world_bounds();
  rec.spacing = map->stats().spacing;
  rec.ingest_ms = map->stats().total_ms;
  rec.outliers_removed = map->stats().outliers_removed;
  const uint64_t end = writer.append(rec);  // durable from here: acknowledged
  MapRecord out;
  uint64_t base = 1;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) throw NotFoundError("map " + id + " was deleted");
    Entry& e = it->second;
    apply_version_locked(e, Version::of(rec));
    e.log_end = end;
    e.log_inode = inode_of(log_path(id));
    e.raw = points;
    e.raw_version = rec.version;
    add_loaded_locked(id, map);
    saver_.save(id, tiles_dir(id), rec.version, map, before);
    out = e.record;
    out.loaded = true;
    base = e.base_version;
  }
  // Retention: past twice the versions kept, the oldest are folded into the map file (in one
  // rewrite for many updates, not one per update).
  if (rec.version - base + 1 > 2 * limits_.versions_kept) {
    const uint64_t keep_from = rec.version - limits_.versions_kept + 1;
    compact(id, keep_from, points_at(id, keep_from));
    out.oldest_version = keep_from;
  }
  return out;
}

MapRecord MapStore::drop_versions_before(const std::string& key, uint64_t version) {
  std::string id;
  std::shared_ptr<std::mutex> serial;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = resolve_locked(key);
    serial = entries_.at(id).updating;
  }
  std::lock_guard<std::mutex> one_writer_here(*serial);
  UpdateLogWriter writer(log_path(id), dir_ + "/maps/" + id + ".lock");
  uint64_t base = 1, latest = 1;
  {
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = entries_.at(id);
    sync_log_locked(id, e);
    base = e.base_version;
    latest = e.record.version;
  }
  if (version < 1 || version > latest)
    throw InputError("versions_before", "map " + id + " has versions " + std::to_string(base) + " to " +
                                            std::to_string(latest) + "; " + std::to_string(version) + " is none of them");
  if (version > base) compact(id, version, points_at(id, version));
  return find(id);
}

void MapStore::compact(const std::string& id, uint64_t keep_from, const PointList& points) {
  // The caller holds the map's writer lock. The map file first: a crash before the log is
  // rewritten leaves records the new file already holds, which readers skip by version.
  MapRecord r;
  std::vector<UpdateRecord> later;
  uint64_t end = 0;
  for (UpdateRecord& u : read_update_log(log_path(id), 0, end))
    if (u.version > keep_from) later.push_back(std::move(u));
  {
    std::lock_guard<std::mutex> lock(mu_);
    r = record_at(entries_.at(id), keep_from);
  }
  const uint64_t bytes = write_map_file(r, keep_from, points);
  rewrite_update_log(log_path(id), later, tmp_ + "/" + id + ".updates.partial");
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  Entry& e = it->second;
  e.file_bytes = bytes;
  e.base_version = keep_from;
  e.record.oldest_version = keep_from;
  e.versions.erase(std::remove_if(e.versions.begin(), e.versions.end(),
                                  [&](const Version& v) { return v.version < keep_from; }),
                   e.versions.end());
  e.log_end = 0;
  e.log_inode = inode_of(log_path(id), &e.log_end);
}

std::string MapStore::remove(const std::string& key) {
  std::string id;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = resolve_locked(key);
    if (std::remove(map_path(id).c_str()) != 0 && errno != ENOENT) throw sys_error("cannot delete the map file");
    std::remove(log_path(id).c_str());  // its versions go with it
    std::remove((dir_ + "/maps/" + id + ".lock").c_str());
    remove_quietly(tiles_dir(id));  // a save under way removes its own after
    fsync_dir(dir_ + "/maps");
    entries_.erase(id);
  }
  measure_tiles();
  return id;
}

std::vector<std::string> MapStore::set_aside() const {
  std::lock_guard<std::mutex> lock(mu_);
  return set_aside_;
}

std::size_t MapStore::stored_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_.size();
}

std::size_t MapStore::loaded_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return std::count_if(entries_.begin(), entries_.end(), [](const auto& kv) { return kv.second.map != nullptr; });
}

uint64_t MapStore::points_held() const {
  std::lock_guard<std::mutex> lock(mu_);
  uint64_t n = 0;
  for (const auto& [id, e] : entries_) n += held_by(e);
  return n;
}

uint64_t MapStore::stored_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  uint64_t n = 0;
  for (const auto& [id, e] : entries_) n += e.file_bytes;
  return n;
}

}  // namespace muons::server
