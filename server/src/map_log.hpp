#pragma once
// A map's update log, maps/<id>.updates: one record per map version after the stored file's,
// appended and fsynced before the update is acknowledged. A record carries its edit (in the
// map's local coordinates) and what the map became (points, bounds, spacing), so a server
// knows every version's record without rebuilding any. A record is framed by its length and a
// checksum: a torn last record (a crash mid-append) is never read, and the next writer cuts it
// off. Writers on one data directory (replicas) take an exclusive lock (maps/<id>.lock), so
// two never write the same version; the log itself may be replaced whole (retention).
#include <cstdint>
#include <string>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/map_edit.hpp"

namespace muons::server {

struct UpdateRecord {
  uint64_t version = 0;
  int64_t time_unix_ms = 0;
  MapEdit edit;
  // What the map is at this version.
  uint64_t points = 0;
  WorldBounds bounds;
  double spacing = 0, ingest_ms = 0;
  uint64_t outliers_removed = 0;
};

// Records read from `path`, from byte `offset` (0: the start); stops at the end or at a torn or
// damaged record. `end` gets the offset after the last good record. No file: none.
std::vector<UpdateRecord> read_update_log(const std::string& path, uint64_t offset, uint64_t& end);

// `records`, encoded, as the whole log at `path` (written to tmp_path, fsynced, renamed).
void rewrite_update_log(const std::string& path, const std::vector<UpdateRecord>& records, const std::string& tmp_path);

// An exclusive hold on a map's log for one writer: on construction the lock file is locked
// (waiting for another replica's writer), on destruction released.
class UpdateLogWriter {
 public:
  UpdateLogWriter(std::string path, const std::string& lock_path);
  ~UpdateLogWriter();
  UpdateLogWriter(const UpdateLogWriter&) = delete;
  UpdateLogWriter& operator=(const UpdateLogWriter&) = delete;

  // Records after `offset` (other writers' since this server last read), cutting a torn tail off.
  std::vector<UpdateRecord> read_new(uint64_t offset, uint64_t& end);
  // Appends and fsyncs one record; returns the offset after it.
  uint64_t append(const UpdateRecord& r);

 private:
  std::string path_;
  int lock_fd_ = -1;
};

}  // namespace muons::server
