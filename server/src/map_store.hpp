#pragma once
// Durable map storage under a data directory, and the in-memory cache of ingested maps.
//
// Several servers may share one data directory (replicas on shared storage): each keeps its
// temporary files apart and picks up the others' maps from maps/ when asked for them.
//
// Each map is one file, maps/<id>.pcd: a binary PCD whose header comments carry the map's
// record and a checksum of its point data, and from its first update on an update log,
// maps/<id>.updates (map_log.hpp): version 1 is the upload, each update the next version. An upload is written to tmp/, parsed, ingested,
// written as that file, fsynced and renamed into maps/, so a crash at any moment leaves the
// whole map or nothing (tmp/ is emptied at start). At start every file is verified; a
// damaged one is moved to damaged/ and reported, never served. Maps are ingested on first
// use and evicted least-recently-used above a bound on points held in memory. Each version
// made here is also saved as tiles in maps/<id>.tiles/ (MapSaver, after it is acknowledged):
// a cache that a load opens instead of ingesting the points again, whenever it holds the
// latest version; the map file and the log stay the record.
#include <atomic>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "map_saver.hpp"
#include "muons/map_edit.hpp"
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
  uint64_t version = 1;        // 1: as uploaded; each update adds one
  int64_t updated_unix_ms = 0;  // when this version was made (created_unix_ms for version 1)
  uint64_t oldest_version = 1;  // the oldest version still kept (retention)
};

// A map key: an id or unique name, optionally "@version" (none: the latest).
struct MapKey {
  std::string map;
  std::optional<uint64_t> version;
};
// "field@12" -> {"field", 12}; a name that merely contains '@' stays whole when it resolves.
MapKey parse_map_key(const std::string& key);

struct StoreLimits {
  uint64_t max_upload_bytes = 512ull << 20;
  uint64_t max_points = 20'000'000;
  uint64_t max_loaded_points = 60'000'000;  // ingested maps kept in memory, in points
  double max_extent_m = 100000;             // widest map in x or y (MapOptions::max_extent)
  uint64_t versions_kept = 16;              // versions of a map kept addressable; older ones are folded into its file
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
struct UpdateRecord;  // map_log.hpp

// What an update did: the edit's counts, and how the new version's map was made.
struct UpdateReport {
  EditReport edit;
  bool incremental = false;           // redone where the edit reached (else built whole)
  std::string rebuilt_whole_because;  // when not (empty: the version before was not in memory)
  uint64_t recomputed_points = 0;     // normals and roughness computed anew
  uint64_t surface_tiles_built = 0;   // ray-cast tiles built anew (the changed ones casts had built)
  double ingest_ms = 0;
};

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
  // By id, or by a name exactly one map has, optionally "@version"; throws NotFoundError or
  // InputError (ambiguous).
  MapRecord find(const std::string& key);
  // The ingested map, loading it if needed (concurrent callers share one load). The latest
  // version stays in memory; an older one ("id@3") is rebuilt for the caller alone.
  std::shared_ptr<const TerrainMap> load(const std::string& key, std::string* id_out = nullptr,
                                         uint64_t* version_out = nullptr);
  // Removes the map, every version, from memory and disk; returns its id. Throws NotFoundError.
  std::string remove(const std::string& key);
  // Applies an edit (in the map's local coordinates: make_edit gets the latest record) as the
  // next version: rebuilt, logged and fsynced before it returns, so an acknowledged update
  // survives a crash. Updates to one map are serialized, also across servers sharing the data
  // directory. `expected_version` (0: any) refuses the update when the map is elsewhere
  // (ConflictError). A bad edit, or one whose map would not build, changes nothing.
  MapRecord update(const std::string& key, uint64_t expected_version,
                   const std::function<MapEdit(const MapRecord&)>& make_edit, UpdateReport* report = nullptr);
  // Folds versions before `version` into the map's file: they can no longer be asked for.
  MapRecord drop_versions_before(const std::string& key, uint64_t version);
  // A path for a temporary file of this server's (removed at start).
  std::string temp_path(const std::string& stem) const { return tmp_ + "/" + stem; }

  std::size_t stored_count() const;
  std::size_t loaded_count() const;
  uint64_t points_held() const;  // as --max-loaded-points counts them
  // After a request let go of its map: what the maps hold back within --max-loaded-points
  // (the tiles its casts built count), least recently used first. Returns the points held.
  uint64_t keep_within_limit();
  uint64_t stored_bytes() const;  // the map files
  uint64_t tile_bytes() const { return tile_bytes_; }  // their saved tiles, as last measured
  // Files found damaged at start and set aside (paths under damaged/).
  std::vector<std::string> set_aside() const;
  const std::string& data_dir() const { return dir_; }
  // Loads of a latest version so far: from its saved tiles, and from its points (ingested).
  uint64_t loads_opened() const { return loads_opened_; }
  uint64_t loads_ingested() const { return loads_ingested_; }
  void wait_for_saves() { saver_.wait_idle(); }
  const StoreLimits& limits() const { return limits_; }

 private:
  friend class MapUpload;
  struct Version {  // what a kept version is, without its points
    uint64_t version = 1;
    int64_t time_unix_ms = 0;
    uint64_t points = 0;
    WorldBounds bounds;
    double spacing = 0, ingest_ms = 0;
    uint64_t outliers_removed = 0;
    void describe(MapRecord& r) const;  // r's per-version fields from this one
    static Version of(const MapRecord& r);
    static Version of(const UpdateRecord& u);
  };
  struct Entry {
    MapRecord record;  // the latest version's
    uint64_t file_bytes = 0;
    uint64_t base_version = 1;       // the version the map file holds
    std::vector<Version> versions;   // base_version .. latest
    uint64_t log_end = 0, log_inode = 0;  // how much of the update log is read
    std::shared_ptr<const TerrainMap> map;  // the latest version, ingested
    // The versions it replaced, while requests still hold them: they may share its ray-cast
    // tiles, whose scenes are released only when no request holds any of them.
    std::vector<std::weak_ptr<const TerrainMap>> earlier;
    std::shared_ptr<const PointTiles> raw;  // its points in squares (what updates edit), with map
    uint64_t raw_version = 0;
    std::shared_future<std::shared_ptr<const TerrainMap>> loading;
    uint64_t last_used = 0;
    std::shared_ptr<std::mutex> updating = std::make_shared<std::mutex>();
  };
  std::string resolve_locked(const std::string& id_or_name);
  // The entry and version a key names; checks the version exists.
  std::pair<std::string, uint64_t> resolve_version_locked(const std::string& key);
  // Reads records other servers appended since (or all, when the log was replaced).
  void sync_log_locked(const std::string& id, Entry& e);
  void apply_version_locked(Entry& e, const Version& v);
  MapRecord record_at(const Entry& e, uint64_t version) const;
  // The stored points of `version`: the map file, then the log's edits up to it.
  PointList points_at(const std::string& id, uint64_t version);
  MapOptions ingest_options(const MapRecord& r) const;
  std::string log_path(const std::string& id) const;
  // Rewrites the map file at version `keep_from` and the log without the versions before it.
  void compact(const std::string& id, uint64_t keep_from, const PointList& points_at_keep_from);
  void refresh_locked();
  std::string map_path(const std::string& id) const;
  std::string tiles_dir(const std::string& id) const;
  // After a save: the latest version in memory becomes the one mapped from its saved tiles.
  void use_saved(const std::string& id, const std::string& dir, uint64_t version, const std::shared_ptr<const TerrainMap>& map);
  void add_loaded_locked(const std::string& id, std::shared_ptr<const TerrainMap> map);
  // The points a loaded map holds as --max-loaded-points counts them: its raw squares', and its
  // own (on its tiles' files: those of its ray-cast tiles with a scene; in memory: all).
  static uint64_t held_by(const Entry& e);
  void hold_locked(Entry& e, std::shared_ptr<const TerrainMap> map);  // e.map = map, the one before in e.earlier
  // True: raw squares, tiles or a whole map went (memory for release_freed_memory); `held`:
  // the points held after it, as held_by counts them.
  bool evict_locked(uint64_t* held = nullptr);
  // tile_bytes_ measured again, whenever this server writes or removes tiles (a walk of
  // maps/*.tiles, not done per request: a site has thousands of tile files).
  void measure_tiles();
  MapRecord store_ingested(const UploadHeader& h, const std::string& id, const PointTiles& points,
                           const TerrainMap& map, uint64_t upload_bytes, const LoadReport& report);
  // Writes maps/<id>.pcd: `r` and `points` (as stored), durably; returns the file's size.
  uint64_t write_map_file(const MapRecord& r, uint64_t base_version, const PointList& points);
  uint64_t write_map_file(const MapRecord& r, uint64_t base_version, const PointTiles& points);
  uint64_t write_map_file(const MapRecord& r, uint64_t base_version, const std::vector<std::string_view>& body,
                          std::size_t points);

  std::string dir_, tmp_;
  StoreLimits limits_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;
  uint64_t clock_ = 0;
  std::vector<std::string> set_aside_;
  std::atomic<uint64_t> loads_opened_{0}, loads_ingested_{0};
  std::atomic<uint64_t> tile_bytes_{0};  // measure_tiles()
  MapSaver saver_;  // last: stopped (its queue saved) before the entries it asks about go
};

}  // namespace muons::server
