// A map saved in a directory: meta.vN.bin (which file holds each tile, then the layout, the
// density cells, the ray-cast tiles' extents, the options and stats) and one file per 32 m
// tile with that tile's run of each per-point array, page by page as it lies in memory
// (tile_T.vG.bin: G the version that wrote it; a later version names the files of the tiles it
// shares). Opening maps the tile files in place: no point is read until a query asks for it,
// and the kernel may drop and read pages again.
#include "muons/terrain_map.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "map_file.hpp"
#include "muons/density_grid.hpp"
#include "muons/hash.hpp"
#include "muons/surface_caster.hpp"

namespace muons {
namespace {

constexpr char kMagic[8] = {'M', 'U', 'O', 'N', 'S', 'M', 'A', 'P'};
constexpr uint32_t kFormat = 2;  // 2: the runs derived from the column starts, not stored

[[noreturn]] void damaged(const std::string& path, const std::string& what) {
  throw std::runtime_error("map file " + path + ": " + what);
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* c = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), c, c + sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<uint64_t>(v.size()));
    for (const T& x : v) put(x);
  }
  void put_bounds(const Bounds& b) {
    for (int k = 0; k < 3; ++k) put(b.min[k]);
    for (int k = 0; k < 3; ++k) put(b.max[k]);
  }
  const std::vector<char>& bytes() const { return bytes_; }
  void seal() { put(fnv1a64(bytes_.data(), bytes_.size())); }  // the sum of all before it, last

 private:
  std::vector<char> bytes_;
};

class Reader {
 public:
  Reader(std::vector<char> bytes, std::string path) : bytes_(std::move(bytes)), path_(std::move(path)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (at_ + sizeof(T) > bytes_.size()) damaged(path_, "ends early");
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector(std::size_t most) {
    const auto n = get<uint64_t>();
    if (n > most || n * sizeof(T) > bytes_.size() - at_) damaged(path_, "a table larger than the file or the map");
    std::vector<T> v(n);
    for (auto& x : v) x = get<T>();
    return v;
  }
  Bounds get_bounds() {
    Bounds b;
    for (int k = 0; k < 3; ++k) b.min[k] = get<float>();
    for (int k = 0; k < 3; ++k) b.max[k] = get<float>();
    return b;
  }
  bool at_end() const { return at_ == bytes_.size(); }
  const std::string& path() const { return path_; }

 private:
  std::vector<char> bytes_;
  std::size_t at_ = 0;
  std::string path_;
};

// Written whole or not at all: a reader never sees a torn file under the final name.
void write_file(const std::string& path, const void* data, std::size_t n) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  const char* p = static_cast<const char*>(data);
  std::size_t left = n;
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(e));
    }
    p += w, left -= static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  std::filesystem::rename(tmp, path);
}

std::string tile_name(std::size_t t, uint64_t generation) {
  return "tile_" + std::to_string(t) + ".v" + std::to_string(generation) + ".bin";
}
std::string meta_name(uint64_t version) { return "meta.v" + std::to_string(version) + ".bin"; }

Reader read_meta(const std::string& dir, uint64_t version) {
  const std::string meta = dir + "/" + meta_name(version);
  std::vector<char> bytes;
  std::ifstream in(meta, std::ios::binary);
  if (!in) throw std::runtime_error("map file " + meta + ": cannot be read");
  bytes.assign(std::istreambuf_iterator<char>(in), {});
  for (std::size_t k = 0; k < sizeof kMagic; ++k)
    if (k >= bytes.size() || bytes[k] != kMagic[k]) damaged(meta, "not a saved muons map");
  uint64_t sum = 0;
  if (bytes.size() < sizeof kMagic + sizeof sum) damaged(meta, "ends early");
  std::memcpy(&sum, bytes.data() + bytes.size() - sizeof sum, sizeof sum);
  if (sum != fnv1a64(bytes.data(), bytes.size() - sizeof sum)) damaged(meta, "its checksum does not match (torn or changed)");
  bytes.resize(bytes.size() - sizeof sum);
  Reader r(std::move(bytes), meta);
  for (char c : kMagic)
    if (r.get<char>() != c) damaged(meta, "not a saved muons map");
  if (r.get<uint32_t>() != kFormat || r.get<uint32_t>() != sizeof(Point)) damaged(meta, "saved by another format of muons");
  if (r.get<uint64_t>() != version) damaged(meta, "holds another version");
  return r;
}

// The sections of a tile's file: each array's run, whole pages each.
template <class T>
std::size_t section_bytes(uint32_t count) {
  return TileArray<T>::capacity_for(count) * sizeof(T);
}
std::size_t tile_file_bytes(uint32_t count) {
  return section_bytes<Point>(count) * 2 + section_bytes<float>(count) * 2 + section_bytes<uint8_t>(count);
}

}  // namespace


void MapFile::save(const TerrainMap& m, const std::string& dir, uint64_t version, const TerrainMap* before) {
  if (version == 0) throw std::invalid_argument("TerrainMap::save: versions start at 1");
  std::filesystem::create_directories(dir);
  const ColumnGrid& g = m.grid_;
  // The files of before's that hold tiles this map shares with it.
  std::shared_ptr<const TerrainMap::Saved> was;
  if (before && m.shares_with_ == before->id_) {
    std::lock_guard<std::mutex> lock(before->saved_mu_);
    if (before->saved_ && before->saved_->dir == dir) was = before->saved_;
  }
  auto saved = std::make_shared<TerrainMap::Saved>();
  saved->dir = dir;
  saved->version = version;
  saved->generation.assign(g.runs().size(), 0);
  // Tiles first, the description last: a directory with meta.vN.bin holds every tile it names.
  std::vector<char> buf;
  for (std::size_t t = 0; t < g.runs().size(); ++t) {
    const ColumnGrid::Run& r = g.runs()[t];
    if (!r.count) continue;
    const int32_t old = was && t < m.shared_tile_.size() ? m.shared_tile_[t] : -1;
    if (old >= 0 && was->generation[static_cast<std::size_t>(old)] != 0) {
      saved->generation[t] = was->generation[static_cast<std::size_t>(old)];
      continue;
    }
    saved->generation[t] = version;
    write_tile(dir, t, version, {g.points().data() + r.begin, m.normals_.data() + r.begin, m.roughness_.data() + r.begin,
                                 m.local_spacing_.data() + r.begin, m.isolated_.data() + r.begin, r.count}, buf);
  }
  const std::vector<SurfaceCaster::Extent> extents = m.caster_->extents();
  write_meta(dir, version,
             {saved->generation, m.options_, m.stray_lattice_, m.thinned_, m.resorted_, m.origin_, m.stats_, g.lattice(),
              g.start(), g.runs(), m.density_, m.caster_->disc_factor(), extents});
  std::lock_guard<std::mutex> lock(m.saved_mu_);
  m.saved_ = std::move(saved);
}

void MapFile::write_tile(const std::string& dir, std::size_t t, uint64_t generation, const TileArrays& a,
                         std::vector<char>& buf) {
  buf.assign(tile_file_bytes(a.count), 0);
  std::size_t at = 0;
  const auto section = [&](const void* data, std::size_t elem, std::size_t bytes) {
    std::memcpy(buf.data() + at, data, a.count * elem);
    at += bytes;
  };
  section(a.points, sizeof(Point), section_bytes<Point>(a.count));
  section(a.normals, sizeof(Point), section_bytes<Point>(a.count));
  section(a.roughness, sizeof(float), section_bytes<float>(a.count));
  section(a.local_spacing, sizeof(float), section_bytes<float>(a.count));
  section(a.isolated, sizeof(uint8_t), section_bytes<uint8_t>(a.count));
  write_file(dir + "/" + tile_name(t, generation), buf.data(), buf.size());
}

void MapFile::write_meta(const std::string& dir, uint64_t version, const Meta& m) {
  Writer w;
  for (char c : kMagic) w.put(c);
  w.put(kFormat);
  w.put(static_cast<uint32_t>(sizeof(Point)));
  w.put(version);
  w.put_vector(m.generation);
  static_assert(std::is_trivially_copyable_v<MapOptions> && std::is_trivially_copyable_v<ColumnLattice>);
  w.put(m.options);
  w.put(m.stray_lattice);
  w.put(static_cast<uint8_t>(m.thinned));
  w.put(static_cast<uint8_t>(m.resorted));
  for (int k = 0; k < 3; ++k) w.put(m.origin[k]);
  const MapStats& s = m.stats;
  w.put(static_cast<uint64_t>(s.points));
  w.put_bounds(s.bounds);
  w.put(s.spacing);
  w.put(s.roughness_radius);
  w.put(static_cast<uint64_t>(s.isolated_points));
  w.put(static_cast<uint64_t>(s.outliers_removed));
  w.put(static_cast<uint64_t>(s.thinned));
  w.put(s.total_ms);

  // The runs' places follow from the column starts (ColumnGrid::tile_runs); their bounds do not.
  w.put(m.lattice);
  w.put_vector(m.start);
  w.put(static_cast<uint64_t>(m.runs.size()));
  for (const ColumnGrid::Run& r : m.runs) w.put_bounds(r.bounds);

  const DensityGrid& d = m.density;
  w.put(static_cast<uint64_t>(d.levels_.size()));
  for (const DensityGrid::Level& l : d.levels_) {
    w.put(l.cell), w.put(l.nx), w.put(l.ny);
    w.put_vector(l.count);
  }
  w.put(d.base_.x0), w.put(d.base_.y0), w.put(d.base_.cell), w.put(d.base_.nx), w.put(d.base_.ny);
  w.put_vector(d.base_.spacing);
  w.put_vector(d.base_.occupied);
  w.put_vector(d.spacing_steps_);
  w.put_vector(d.cells_up_to_);
  w.put(d.median_), w.put(d.x0_), w.put(d.y0_), w.put(d.base_cell_), w.put(d.min_count_);

  w.put(m.disc_factor);
  static_assert(std::is_trivially_copyable_v<SurfaceCaster::Extent>);
  w.put_vector(m.extents);
  w.seal();
  write_file(dir + "/" + meta_name(version), w.bytes().data(), w.bytes().size());
}

std::shared_ptr<const TerrainMap> MapFile::open(const std::string& dir, uint64_t version, const TerrainMap* saved_from) {
  Reader r = read_meta(dir, version);
  const std::string& meta = r.path();
  auto saved = std::make_shared<TerrainMap::Saved>();
  saved->dir = dir;
  saved->version = version;
  saved->generation = r.get_vector<uint64_t>(uint64_t{1} << 24);

  std::shared_ptr<TerrainMap> m(new TerrainMap());
  m->options_ = r.get<MapOptions>();
  m->stray_lattice_ = r.get<ColumnLattice>();
  m->thinned_ = r.get<uint8_t>() != 0;
  m->resorted_ = r.get<uint8_t>() != 0;
  for (int k = 0; k < 3; ++k) m->origin_[k] = r.get<double>();
  MapStats& s = m->stats_;
  s.points = r.get<uint64_t>();
  s.bounds = r.get_bounds();
  s.spacing = r.get<float>();
  s.roughness_radius = r.get<float>();
  s.isolated_points = r.get<uint64_t>();
  s.outliers_removed = r.get<uint64_t>();
  s.thinned = r.get<uint64_t>();
  s.total_ms = r.get<double>();

  const auto lattice = r.get<ColumnLattice>();
  if (lattice.nx <= 0 || lattice.ny <= 0 || lattice.columns() > (uint64_t{1} << 32))
    damaged(meta, "a column lattice out of range");
  std::vector<uint32_t> start = r.get_vector<uint32_t>(lattice.columns() + 1);
  if (start.size() != lattice.columns() + 1 || start.front() != 0) damaged(meta, "not one start per column");
  for (std::size_t c = 0; c + 1 < start.size(); ++c)
    if (start[c + 1] < start[c]) damaged(meta, "column starts that go back");
  // Placed as every build places them: each tile's columns are exactly its run.
  std::vector<ColumnGrid::Run> runs;
  try {
    runs = ColumnGrid::tile_runs(start, lattice);
  } catch (const std::exception& e) {
    damaged(meta, e.what());
  }
  if (r.get<uint64_t>() != runs.size() || saved->generation.size() != runs.size()) damaged(meta, "not one run per tile");
  for (auto& run : runs) run.bounds = r.get_bounds();
  const std::size_t index_end = runs.back().begin + TileArray<Point>::capacity_for(runs.back().count);

  // The arrays: each tile's run mapped from its file, in place.
  auto points = std::make_shared<TileArray<Point>>(index_end);
  m->normals_ = TileArray<Point>(index_end);
  m->roughness_ = TileArray<float>(index_end);
  m->local_spacing_ = TileArray<float>(index_end);
  m->isolated_ = TileArray<uint8_t>(index_end);
  for (std::size_t t = 0; t < runs.size(); ++t) {
    const ColumnGrid::Run& run = runs[t];
    if (!run.count) continue;
    if (saved->generation[t] == 0 || saved->generation[t] > version) damaged(meta, "a tile's file of no earlier version");
    const std::string path = dir + "/" + tile_name(t, saved->generation[t]);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) damaged(path, std::string("cannot be opened: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || static_cast<uint64_t>(st.st_size) != tile_file_bytes(run.count)) {
      ::close(fd);
      damaged(path, "not the size its tile's " + std::to_string(run.count) + " points take");
    }
    std::size_t at = 0;
    points->map_file(run.begin, fd, at, run.count), at += section_bytes<Point>(run.count);
    m->normals_.map_file(run.begin, fd, at, run.count), at += section_bytes<Point>(run.count);
    m->roughness_.map_file(run.begin, fd, at, run.count), at += section_bytes<float>(run.count);
    m->local_spacing_.map_file(run.begin, fd, at, run.count), at += section_bytes<float>(run.count);
    m->isolated_.map_file(run.begin, fd, at, run.count);
    ::close(fd);  // the mappings keep the file
  }
  points->seal();
  m->normals_.seal();
  m->roughness_.seal();
  m->local_spacing_.seal();
  m->isolated_.seal();
  std::vector<uint32_t> begin = ColumnGrid::column_begins(runs, start, lattice);
  try {
    m->grid_ = ColumnGrid(std::move(points), std::move(runs), std::move(begin), std::move(start), lattice);
  } catch (const std::invalid_argument& e) {
    damaged(meta, e.what());
  }
  if (m->grid_.size() != s.points) damaged(meta, "its columns hold another number of points than its stats");

  DensityGrid& d = m->density_;
  const auto levels = r.get<uint64_t>();
  if (levels > 64) damaged(meta, "too many density levels");
  d.levels_.resize(levels);
  for (DensityGrid::Level& l : d.levels_) {
    l.cell = r.get<float>(), l.nx = r.get<int>(), l.ny = r.get<int>();
    l.count = r.get_vector<uint32_t>(uint64_t{1} << 32);
    if (l.nx < 0 || l.ny < 0 || l.count.size() != static_cast<std::size_t>(l.nx) * l.ny) damaged(meta, "a density level's cells");
  }
  d.base_.x0 = r.get<float>(), d.base_.y0 = r.get<float>(), d.base_.cell = r.get<float>();
  d.base_.nx = r.get<int>(), d.base_.ny = r.get<int>();
  const std::size_t cells = static_cast<std::size_t>(std::max(0, d.base_.nx)) * std::max(0, d.base_.ny);
  d.base_.spacing = r.get_vector<float>(cells);
  d.base_.occupied = r.get_vector<uint8_t>(cells);
  if (d.base_.spacing.size() != cells || d.base_.occupied.size() != cells) damaged(meta, "the density cells");
  d.spacing_steps_ = r.get_vector<float>(cells + 1);
  d.cells_up_to_ = r.get_vector<uint32_t>(cells + 1);
  if (d.spacing_steps_.size() != d.cells_up_to_.size()) damaged(meta, "the density steps");
  d.median_ = r.get<float>(), d.x0_ = r.get<float>(), d.y0_ = r.get<float>();
  d.base_cell_ = r.get<float>(), d.min_count_ = r.get<int>();

  const auto factor = r.get<float>();
  const std::size_t tiles = static_cast<std::size_t>(SurfaceCaster::tiles_along(lattice.nx)) * SurfaceCaster::tiles_along(lattice.ny);
  const auto extents = r.get_vector<SurfaceCaster::Extent>(tiles);
  try {
    m->caster_ = std::make_unique<SurfaceCaster>(m->grid_, m->local_spacing_.view(), factor, extents);
  } catch (const std::invalid_argument& e) {
    damaged(meta, e.what());
  }
  if (!r.at_end()) damaged(meta, "more bytes than it describes");
  if (saved_from) {  // the very map written as this version: its scenes are this map's
    std::shared_ptr<const TerrainMap::Saved> was;
    {
      std::lock_guard<std::mutex> lock(saved_from->saved_mu_);
      was = saved_from->saved_;
    }
    if (was && was->dir == dir && was->version == version && was->generation == saved->generation)
      m->caster_->share_built(*saved_from->caster_);
  }
  m->saved_ = std::move(saved);
  m->on_files_ = true;
  return m;
}

void TerrainMap::save(const std::string& dir, uint64_t version, const TerrainMap* before) const {
  MapFile::save(*this, dir, version, before);
}

std::shared_ptr<const TerrainMap> TerrainMap::open(const std::string& dir, uint64_t version, const TerrainMap* saved_from) {
  return MapFile::open(dir, version, saved_from);
}

void TerrainMap::keep_saved(const std::string& dir, uint64_t version) {
  Reader r = read_meta(dir, version);
  const auto generation = r.get_vector<uint64_t>(uint64_t{1} << 24);
  std::vector<std::string> gone;
  for (const auto& f : std::filesystem::directory_iterator(dir)) {
    const std::string name = f.path().filename().string();
    // A later version's files (another saver's, in progress) stay; of the rest only what
    // `version` names.
    unsigned long long t = 0, g = 0;
    int used = 0;
    bool keep = true;
    if (std::sscanf(name.c_str(), "tile_%llu.v%llu.bin%n", &t, &g, &used) == 2 && used > 0)
      keep = g > version || (name.size() == static_cast<std::size_t>(used) && t < generation.size() && generation[t] == g);
    else if (std::sscanf(name.c_str(), "meta.v%llu.bin%n", &g, &used) == 1 && used > 0)
      keep = g > version || name == meta_name(version);
    if (!keep) gone.push_back(f.path().string());
  }
  for (const std::string& f : gone) std::filesystem::remove(f);
}

}  // namespace muons
