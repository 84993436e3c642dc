#pragma once
// Durable map storage under a data directory, and the in-memory cache of ingested maps.
//
// Several servers may share one data directory (replicas on shared storage): each keeps its
// temporary files apart and picks up the others' maps from maps/ when asked for them.
//
// Each map is one file, maps/<id>.pcd: a binary PCD whose header comments carry the map's
// record and a checksum of its point data. An upload is written to tmp/, parsed, ingested,
// written as that file, fsynced and renamed into maps/, so a crash at any moment leaves the
// whole map or nothing (tmp/ is emptied at start). At start every file is verified; a
// damaged one is moved to damaged/ and reported, never served. Maps are ingested on first
// use and evicted least-recently-used above a bound on points held in memory.
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "muons/point_cloud_io.hpp"
#include "muons/terrain_map.hpp"

namespace muons::server {

struct MapRecord {
  std::string id, name, frame;
  CloudFormat format = CloudFormat::Pcd;
  uint64_t points = 0;
  WorldBounds bounds;             // in the file's coordinates
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // subtracted from the stored points
  double spacing = 0;
  uint64_t upload_bytes = 0;
  double ingest_ms = 0;
  int64_t created_unix_ms = 0;
  uint64_t non_finite_removed = 0;
  uint64_t not_ground_removed = 0;
  uint64_t outliers_removed = 0;
  bool keep_outliers = false;  // ingest without the stray-return filter (the upload asked)
  bool loaded = false;
  std::string units = "metre, assumed (the file declares no unit)", crs;  // as read at upload
  double xy_unit_m = 1.0, z_unit_m = 1.0;  // metres per unit of the file's x/y and z (LoadReport)
};

struct StoreLimits {
  uint64_t max_upload_bytes = 512ull << 20;
  uint64_t max_points = 20'000'000;
  uint64_t max_loaded_points = 60'000'000;  // ingested maps kept in memory, in points
  double max_extent_m = 100000;             // widest map in x or y (MapOptions::max_extent)
};

struct UploadHeader {
  std::string name, frame;
  CloudFormat format = CloudFormat::Auto;
  bool drop_non_finite = false;
  bool ground_only = false;  // LAS: class 2 only
  bool keep_outliers = false;
  std::string units;  // the coordinates' unit when the file's own is missing or wrong (empty: the file's)
};

class MapStore;

// One upload in progress. Destroying it without commit() removes every trace of it.
class MapUpload {
 public:
  ~MapUpload();
  // Appends bytes; throws LimitError past the byte limit.
  void write(const std::string& bytes);
  // Checks, ingests and stores the map; throws InputError (bad data) or LimitError.
  MapRecord commit();
  uint64_t bytes() const { return bytes_; }

 private:
  friend class MapStore;
  MapUpload(MapStore& store, UploadHeader header, std::string id, std::string path);
  MapStore& store_;
  UploadHeader header_;
  std::string id_, path_;
  int fd_ = -1;
  uint64_t bytes_ = 0;
  bool committed_ = false;
};

class MapStore {
 public:
  // Opens (creating if needed) the data directory; verifies stored maps.
  MapStore(std::string data_dir, StoreLimits limits);

  // Throws InputError on a bad header.
  std::unique_ptr<MapUpload> begin_upload(UploadHeader header);
  // Stored maps, including those other servers sharing the data directory have stored.
  std::vector<MapRecord> list();
  // By id, or by a name exactly one map has; throws NotFoundError or InputError (ambiguous).
  MapRecord find(const std::string& id_or_name);
  // The ingested map, loading it if needed (concurrent callers share one load).
  std::shared_ptr<const TerrainMap> load(const std::string& id_or_name, std::string* id_out = nullptr);
  // Removes the map from memory and disk; returns its id. Throws NotFoundError.
  std::string remove(const std::string& id_or_name);

  std::size_t stored_count() const;
  std::size_t loaded_count() const;
  uint64_t stored_bytes() const;
  // Files found damaged at start and set aside (paths under damaged/).
  std::vector<std::string> set_aside() const;
  const std::string& data_dir() const { return dir_; }
  const StoreLimits& limits() const { return limits_; }

 private:
  friend class MapUpload;
  struct Entry {
    MapRecord record;
    uint64_t file_bytes = 0;
    std::shared_ptr<const TerrainMap> map;
    std::shared_future<std::shared_ptr<const TerrainMap>> loading;
    uint64_t last_used = 0;
  };
  std::string resolve_locked(const std::string& id_or_name);
  void refresh_locked();
  std::string map_path(const std::string& id) const;
  void add_loaded_locked(const std::string& id, std::shared_ptr<const TerrainMap> map);
  void evict_locked();
  MapRecord store_ingested(const UploadHeader& h, const std::string& id, const PointList& points,
                           const TerrainMap& map, uint64_t upload_bytes, const LoadReport& report);

  std::string dir_, tmp_;
  StoreLimits limits_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;
  uint64_t clock_ = 0;
  std::vector<std::string> set_aside_;
};

}  // namespace muons::server
