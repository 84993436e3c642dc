#include "map_log.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "durable_file.hpp"
#include "muons/hash.hpp"

namespace muons::server {
namespace {

constexpr uint64_t kMagic = 0x6d756f6e73757064ull;  // a record's first word ("muonsupd" in ASCII)
constexpr uint64_t kMaxRecordBytes = 1ull << 32;

// Fixed-width little-endian fields (the servers sharing a directory share an architecture).
class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    bytes.append(p, sizeof v);
  }
  std::string bytes;
};

class Reader {
 public:
  Reader(const char* p, std::size_t n) : p_(p), end_(p + n) {}
  template <class T>
  T get() {
    if (static_cast<std::size_t>(end_ - p_) < sizeof(T)) throw std::runtime_error("short record");
    T v;
    std::memcpy(&v, p_, sizeof v);
    p_ += sizeof v;
    return v;
  }
  bool done() const { return p_ == end_; }

 private:
  const char* p_;
  const char* end_;
};

std::string encode(const UpdateRecord& r) {
  Writer w;
  w.put(r.version);
  w.put(r.time_unix_ms);
  w.put(static_cast<uint64_t>(r.edit.remove.size()));
  for (const EditRegion& g : r.edit.remove) {
    w.put(static_cast<uint64_t>(g.polygon.size()));
    for (const Eigen::Vector2d& v : g.polygon) {
      w.put(v.x());
      w.put(v.y());
    }
    w.put(static_cast<uint8_t>(g.z_min.has_value()));
    w.put(g.z_min.value_or(0.0));
    w.put(static_cast<uint8_t>(g.z_max.has_value()));
    w.put(g.z_max.value_or(0.0));
  }
  w.put(static_cast<uint8_t>(r.edit.sensor_origin.has_value()));
  const Eigen::Vector3d o = r.edit.sensor_origin.value_or(Eigen::Vector3d::Zero());
  for (int a = 0; a < 3; ++a) w.put(o[a]);
  w.put(r.edit.clear_radius);
  w.put(r.edit.clear_margin);
  w.put(static_cast<uint64_t>(r.edit.add.size()));
  for (const Point& p : r.edit.add)
    for (int a = 0; a < 3; ++a) w.put(p[a]);
  w.put(r.points);
  for (int a = 0; a < 3; ++a) w.put(r.bounds.min[a]);
  for (int a = 0; a < 3; ++a) w.put(r.bounds.max[a]);
  w.put(r.spacing);
  w.put(r.ingest_ms);
  w.put(r.outliers_removed);
  return w.bytes;
}

UpdateRecord decode(const char* p, std::size_t n) {
  Reader rd(p, n);
  UpdateRecord r;
  r.version = rd.get<uint64_t>();
  r.time_unix_ms = rd.get<int64_t>();
  const uint64_t regions = rd.get<uint64_t>();
  if (regions > n) throw std::runtime_error("bad region count");
  for (uint64_t i = 0; i < regions; ++i) {
    EditRegion g;
    const uint64_t corners = rd.get<uint64_t>();
    if (corners > n) throw std::runtime_error("bad corner count");
    for (uint64_t c = 0; c < corners; ++c) {
      const double x = rd.get<double>(), y = rd.get<double>();
      g.polygon.emplace_back(x, y);
    }
    const bool has_min = rd.get<uint8_t>();
    const double z_min = rd.get<double>();
    const bool has_max = rd.get<uint8_t>();
    const double z_max = rd.get<double>();
    if (has_min) g.z_min = z_min;
    if (has_max) g.z_max = z_max;
    r.edit.remove.push_back(std::move(g));
  }
  const bool has_origin = rd.get<uint8_t>();
  Eigen::Vector3d o;
  for (int a = 0; a < 3; ++a) o[a] = rd.get<double>();
  if (has_origin) r.edit.sensor_origin = o;
  r.edit.clear_radius = rd.get<double>();
  r.edit.clear_margin = rd.get<double>();
  const uint64_t added = rd.get<uint64_t>();
  if (added > n / 12) throw std::runtime_error("bad point count");
  r.edit.add.resize(added);
  for (Point& q : r.edit.add)
    for (int a = 0; a < 3; ++a) q[a] = rd.get<float>();
  r.points = rd.get<uint64_t>();
  for (int a = 0; a < 3; ++a) r.bounds.min[a] = rd.get<double>();
  for (int a = 0; a < 3; ++a) r.bounds.max[a] = rd.get<double>();
  r.spacing = rd.get<double>();
  r.ingest_ms = rd.get<double>();
  r.outliers_removed = rd.get<uint64_t>();
  if (!rd.done()) throw std::runtime_error("trailing bytes");
  return r;
}

// A record as stored: magic, payload length, payload, checksum of the payload.
std::string frame(const std::string& payload) {
  const uint64_t head[2] = {kMagic, payload.size()};
  const uint64_t sum = fnv1a64(payload.data(), payload.size());
  std::string rec(reinterpret_cast<const char*>(head), sizeof head);
  rec += payload;
  rec.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  return rec;
}

// Records of fd from `offset` on; `end`: after the last good one.
std::vector<UpdateRecord> read_records(int fd, uint64_t offset, uint64_t& end) {
  std::vector<UpdateRecord> out;
  end = offset;
  struct stat st {};
  if (fstat(fd, &st) != 0) throw sys_error("cannot stat an update log");
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  std::string buf;
  while (end + 24 <= size) {
    uint64_t head[2];
    if (pread(fd, head, sizeof head, static_cast<off_t>(end)) != static_cast<ssize_t>(sizeof head)) break;
    if (head[0] != kMagic || head[1] > kMaxRecordBytes || end + 24 + head[1] > size) break;
    buf.resize(head[1] + 8);
    if (pread(fd, buf.data(), buf.size(), static_cast<off_t>(end + 16)) != static_cast<ssize_t>(buf.size())) break;
    uint64_t sum;
    std::memcpy(&sum, buf.data() + head[1], 8);
    if (sum != fnv1a64(buf.data(), head[1])) break;
    try {
      out.push_back(decode(buf.data(), head[1]));
    } catch (const std::exception&) {
      break;
    }
    end += 24 + head[1];
  }
  return out;
}

}  // namespace

std::vector<UpdateRecord> read_update_log(const std::string& path, uint64_t offset, uint64_t& end) {
  end = offset;
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return {};
    throw sys_error("cannot open " + path);
  }
  std::vector<UpdateRecord> out;
  try {
    out = read_records(fd, offset, end);
  } catch (...) {
    close(fd);
    throw;
  }
  close(fd);
  return out;
}

void rewrite_update_log(const std::string& path, const std::vector<UpdateRecord>& records, const std::string& tmp_path) {
  std::string all;
  for (const UpdateRecord& r : records) all += frame(encode(r));
  const std::size_t slash = path.rfind('/');
  write_file_durably(path.substr(0, slash), path.substr(slash + 1), {all}, tmp_path);
}

UpdateLogWriter::UpdateLogWriter(std::string path, const std::string& lock_path) : path_(std::move(path)) {
  lock_fd_ = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw sys_error("cannot open " + lock_path);
  while (flock(lock_fd_, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const auto err = sys_error("cannot lock " + lock_path);
    close(lock_fd_);
    throw err;
  }
}

UpdateLogWriter::~UpdateLogWriter() {
  flock(lock_fd_, LOCK_UN);
  close(lock_fd_);
}

std::vector<UpdateRecord> UpdateLogWriter::read_new(uint64_t offset, uint64_t& end) {
  const int fd = open(path_.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    end = 0;
    if (errno == ENOENT) return {};
    throw sys_error("cannot open " + path_);
  }
  std::vector<UpdateRecord> out;
  try {
    out = read_records(fd, offset, end);
    struct stat st {};
    // A torn record after the last good one (a crash mid-append): never acknowledged, cut off.
    if (fstat(fd, &st) == 0 && static_cast<uint64_t>(st.st_size) > end && ftruncate(fd, static_cast<off_t>(end)) != 0)
      throw sys_error("cannot cut a torn record off " + path_);
  } catch (...) {
    close(fd);
    throw;
  }
  close(fd);
  return out;
}

uint64_t UpdateLogWriter::append(const UpdateRecord& r) {
  struct stat st {};
  const bool created = stat(path_.c_str(), &st) != 0;
  const int fd = open(path_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw sys_error("cannot open " + path_);
  const std::string rec = frame(encode(r));
  uint64_t end = 0;
  try {
    if (fstat(fd, &st) != 0) throw sys_error("cannot stat " + path_);
    std::size_t done = 0;
    while (done < rec.size()) {
      const ssize_t w = pwrite(fd, rec.data() + done, rec.size() - done, st.st_size + static_cast<off_t>(done));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw sys_error("cannot append to " + path_);
      done += static_cast<std::size_t>(w);
    }
    if (fdatasync(fd) != 0) throw sys_error("cannot fsync " + path_);
    end = static_cast<uint64_t>(st.st_size) + rec.size();
  } catch (...) {
    close(fd);
    throw;
  }
  close(fd);
  if (created) fsync_dir(path_.substr(0, path_.rfind('/')));  // the file's name must survive a crash too
  return end;
}

}  // namespace muons::server
