#pragma once
// Saves ingested maps as tiles (TerrainMap::save) on a thread of its own, after the upload or
// update that made them is durable and acknowledged: the saved tiles are a cache beside the
// map file and its update log (which stay the record), so that a map evicted from memory or a
// restarted server opens them (TerrainMap::open) instead of ingesting the points again. A
// save that fails leaves the map to be ingested, nothing else. Once saved, `saved` is told,
// so that the map in memory can become the one on its files (pages the kernel may drop).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "muons/terrain_map.hpp"

namespace muons::server {

class MapSaver {
 public:
  // `wanted(id)`: whether the map still exists (a deleted map's tiles are removed, not kept);
  // `saved(id, dir, version, map)`: after a save succeeded.
  using Saved = std::function<void(const std::string& id, const std::string& dir, uint64_t version,
                                   const std::shared_ptr<const TerrainMap>& map)>;
  MapSaver(std::function<bool(const std::string& id)> wanted, Saved saved);
  ~MapSaver();  // saves what is queued, then stops
  MapSaver(const MapSaver&) = delete;
  MapSaver& operator=(const MapSaver&) = delete;

  // Saves `map` as `version` of `dir`, naming the files of `before` (the version it was
  // updated from, saved there first) for the tiles it shares; then keeps only that version.
  void save(const std::string& id, const std::string& dir, uint64_t version, std::shared_ptr<const TerrainMap> map,
            std::shared_ptr<const TerrainMap> before = nullptr);
  void wait_idle();  // until every queued save is done (tests, shutdown)
  uint64_t saved() const { return saved_; }
  uint64_t failed() const { return failed_; }

 private:
  struct Job {
    std::string id, dir;
    uint64_t version = 0;
    std::shared_ptr<const TerrainMap> map, before;
  };
  void run();
  std::function<bool(const std::string&)> wanted_;
  Saved saved_callback_;
  std::mutex mu_;
  std::condition_variable cv_, idle_;
  std::deque<Job> jobs_;
  bool busy_ = false, stop_ = false;
  std::atomic<uint64_t> saved_{0}, failed_{0};
  std::thread thread_;
};

}  // namespace muons::server
