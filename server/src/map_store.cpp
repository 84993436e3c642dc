#include "map_store.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "muons/error.hpp"
#include "durable_file.hpp"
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
MapRecord read_record(const std::string& path, uint64_t& file_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open");
  std::map<std::string, std::string> kv;
  std::size_t header_bytes = 0, points = 0;
  bool have_data = false;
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
  if (!have_data || kv["version"] != "1") throw std::runtime_error("not a muons map file");
  struct stat st {};
  stat(path.c_str(), &st);
  file_bytes = static_cast<uint64_t>(st.st_size);
  if (file_bytes != header_bytes + points * 12)
    throw std::runtime_error("size " + std::to_string(file_bytes) + " bytes, expected " +
                             std::to_string(header_bytes + points * 12));
  std::vector<char> data(points * 12);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  char want[17];
  std::snprintf(want, sizeof want, "%016llx", static_cast<unsigned long long>(fnv1a64(data.data(), data.size())));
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

}  // namespace

MapStore::MapStore(std::string data_dir, StoreLimits limits) : dir_(std::move(data_dir)), limits_(limits) {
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
  for (const std::string& f : list_dir(tmp_)) std::remove((tmp_ + "/" + f).c_str());
  std::lock_guard<std::mutex> lock(mu_);
  refresh_locked();
}

// Brings the registry in line with maps/: new files (another replica's uploads) are verified
// and added, damaged ones set aside, entries whose file is gone (deleted elsewhere) dropped.
void MapStore::refresh_locked() {
  std::set<std::string> present;
  for (const std::string& f : list_dir(dir_ + "/maps")) {
    if (f.size() < 5 || f.substr(f.size() - 4) != ".pcd") continue;
    const std::string id = f.substr(0, f.size() - 4);
    present.insert(id);
    if (entries_.count(id)) continue;
    const std::string path = dir_ + "/maps/" + f;
    try {
      Entry e;
      e.record = read_record(path, e.file_bytes);
      if (e.record.id != id) throw std::runtime_error("file name does not match its id");
      entries_[id] = std::move(e);
    } catch (const std::exception& ex) {
      const std::string aside = dir_ + "/damaged/" + f + "." + std::to_string(now_unix_ms());
      std::rename(path.c_str(), aside.c_str());
      set_aside_.push_back(aside + " (" + ex.what() + ")");
    }
  }
  for (auto it = entries_.begin(); it != entries_.end();)
    it = present.count(it->first) || it->second.loading.valid() ? std::next(it) : entries_.erase(it);
}

std::string MapStore::map_path(const std::string& id) const { return dir_ + "/maps/" + id + ".pcd"; }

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
  const PointList points = cloud.points;  // stored in upload order; the map reorders its copy
  std::shared_ptr<const TerrainMap> map;
  try {
    MapOptions mo;
    mo.remove_outliers = !header_.keep_outliers;
    mo.max_extent = store_.limits_.max_extent_m;
    map = TerrainMap::build(std::move(cloud.points), mo, cloud.origin);
  } catch (const InputError& e) {
    throw InputError("map '" + header_.name + "'", e.what());
  }
  MapRecord r = store_.store_ingested(header_, id_, points, *map, bytes_, cloud.report);
  committed_ = true;
  std::lock_guard<std::mutex> lock(store_.mu_);
  store_.add_loaded_locked(id_, map);
  r.loaded = true;
  return r;
}

MapRecord MapStore::store_ingested(const UploadHeader& h, const std::string& id, const PointList& points,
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
  r.non_finite_removed = report.non_finite_removed;
  r.not_ground_removed = report.not_ground_removed;
  r.outliers_removed = map.stats().outliers_removed;
  r.keep_outliers = h.keep_outliers;
  r.units = report.units;
  r.crs = report.crs;
  r.xy_unit_m = report.xy_unit_m;
  r.z_unit_m = report.z_unit_m;

  std::vector<float> data(points.size() * 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int a = 0; a < 3; ++a) data[3 * i + a] = points[i][a];
  char checksum[17];
  std::snprintf(checksum, sizeof checksum, "%016llx",
                static_cast<unsigned long long>(fnv1a64(reinterpret_cast<const char*>(data.data()), data.size() * 4)));
  std::ostringstream hdr;
  hdr.precision(17);
  hdr << "# .PCD v0.7 - muons map\n# muons version 1\n# muons id " << id << "\n# muons name " << encode(h.name)
      << "\n# muons frame " << encode(h.frame) << "\n# muons format " << cloud_format_name(h.format)
      << "\n# muons created_ms " << r.created_unix_ms << "\n# muons upload_bytes " << upload_bytes
      << "\n# muons non_finite_removed " << r.non_finite_removed << "\n# muons not_ground_removed "
      << r.not_ground_removed << "\n# muons outliers_removed " << r.outliers_removed << "\n# muons keep_outliers "
      << (r.keep_outliers ? 1 : 0) << "\n# muons units " << encode(r.units) << "\n# muons crs " << encode(r.crs)
      << "\n# muons unit_m " << r.xy_unit_m << "," << r.z_unit_m
      << "\n# muons ingest_ms " << r.ingest_ms
      << "\n# muons spacing " << r.spacing << "\n# muons bounds " << r.bounds.min.x() << "," << r.bounds.min.y() << ","
      << r.bounds.min.z() << "," << r.bounds.max.x() << "," << r.bounds.max.y() << "," << r.bounds.max.z()
      << "\n# muons origin " << r.origin.x() << "," << r.origin.y() << "," << r.origin.z()
      << "\n# muons checksum " << checksum << "\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
      << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA binary\n";
  const std::string header = hdr.str();
  const std::string_view body(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float));
  write_file_durably(dir_ + "/maps", id + ".pcd", {header, body}, tmp_ + "/" + id + ".pcd.partial");
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entries_[id];
  e.record = r;
  e.file_bytes = header.size() + data.size() * 4;
  return r;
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
  const Entry& e = entries_.at(resolve_locked(key));
  MapRecord r = e.record;
  r.loaded = e.map != nullptr;
  return r;
}

void MapStore::add_loaded_locked(const std::string& id, std::shared_ptr<const TerrainMap> map) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;  // deleted meanwhile
  it->second.map = std::move(map);
  it->second.loading = {};
  it->second.last_used = ++clock_;
  evict_locked();
}

void MapStore::evict_locked() {
  for (;;) {
    uint64_t held = 0;
    Entry* oldest = nullptr;
    std::size_t loaded = 0;
    for (auto& [id, e] : entries_) {
      if (!e.map) continue;
      ++loaded;
      held += e.record.points;
      if (!oldest || e.last_used < oldest->last_used) oldest = &e;
    }
    if (held <= limits_.max_loaded_points || loaded <= 1) return;
    oldest->map.reset();  // in-flight requests keep their own reference
  }
}

std::shared_ptr<const TerrainMap> MapStore::load(const std::string& key, std::string* id_out) {
  std::shared_future<std::shared_ptr<const TerrainMap>> wait;
  std::promise<std::shared_ptr<const TerrainMap>> promise;
  std::string id;
  Eigen::Vector3d origin;
  MapOptions options;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = resolve_locked(key);
    if (id_out) *id_out = id;
    Entry& e = entries_.at(id);
    origin = e.record.origin;
    options.remove_outliers = !e.record.keep_outliers;
    options.max_extent = std::numeric_limits<double>::max();  // accepted once: never refused for a lowered limit
    e.last_used = ++clock_;
    if (e.map) return e.map;
    if (e.loading.valid()) {
      wait = e.loading;
    } else {
      e.loading = promise.get_future().share();
    }
  }
  if (wait.valid()) return wait.get();
  try {
    std::shared_ptr<const TerrainMap> map;
    try {
      map = TerrainMap::build(load_point_cloud(map_path(id)).points, options, origin);
    } catch (const InputError& e) {  // verified at start, so the disk changed under us
      const std::string aside = dir_ + "/damaged/" + id + ".pcd." + std::to_string(now_unix_ms());
      std::rename(map_path(id).c_str(), aside.c_str());
      std::lock_guard<std::mutex> lock(mu_);
      entries_.erase(id);
      set_aside_.push_back(aside + " (" + e.what() + ")");
      throw DamagedError("map " + id + " is damaged on disk and was set aside: " + e.what());
    }
    std::lock_guard<std::mutex> lock(mu_);
    add_loaded_locked(id, map);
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

std::string MapStore::remove(const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string id = resolve_locked(key);
  if (std::remove(map_path(id).c_str()) != 0 && errno != ENOENT) throw sys_error("cannot delete the map file");
  fsync_dir(dir_ + "/maps");
  entries_.erase(id);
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

uint64_t MapStore::stored_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  uint64_t n = 0;
  for (const auto& [id, e] : entries_) n += e.file_bytes;
  return n;
}

}  // namespace muons::server
