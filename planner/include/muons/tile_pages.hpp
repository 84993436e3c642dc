#pragma once
// Memory for a map's per-point arrays that the versions of a map share page by page. A map's
// points are stored tile by tile, each tile's run starting on a page (ColumnGrid's tiled
// layout); an update maps the runs of the tiles it did not touch from the version before (the
// same physical pages, no copy, no fresh page) and writes only the tiles it redid. The pages
// are shared anonymous memory (shmem), which the kernel can map twice (mremap), and sealed
// read-only once written: a version in use never changes.
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace muons {

// A read-only view of an array (a map's points, normals, roughness). Indices follow the map's
// tiled layout, whose runs leave gaps: visit points through ColumnGrid::for_each_point or
// its columns, never 0..size().
template <class T>
class ArrayView {
 public:
  ArrayView() = default;
  ArrayView(const T* data, std::size_t size) : data_(data), size_(size) {}
  const T& operator[](std::size_t k) const { return data_[k]; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }  // the index space, gaps included

 private:
  const T* data_ = nullptr;
  std::size_t size_ = 0;
};

class TilePages {
 public:
  static constexpr std::size_t kPage = 4096;
  TilePages() = default;
  // Fresh, zero-filled, writable memory of `bytes` (rounded up to pages); throws
  // std::bad_alloc when the kernel gives none (no memory, or vm.max_map_count reached).
  explicit TilePages(std::size_t bytes);
  ~TilePages();
  TilePages(TilePages&& o) noexcept;
  TilePages& operator=(TilePages&& o) noexcept;
  TilePages(const TilePages&) = delete;
  TilePages& operator=(const TilePages&) = delete;

  // Makes [offset, offset + bytes) the same pages as `from`'s [from_offset, from_offset + bytes):
  // offsets on pages, and the source range one that a single share() or the fresh memory made.
  void share(std::size_t offset, const TilePages& from, std::size_t from_offset, std::size_t bytes);
  // Allocates the pages of [offset, offset + bytes) now, in one call (an array about to be
  // filled: cheaper than a fault a page); offset on a page.
  void populate(std::size_t offset, std::size_t bytes);
  // Bytes [offset, offset + bytes) (a page multiple) leave this process's resident memory, their
  // contents kept: the next read maps them again from the file or the shared memory behind them.
  void drop(std::size_t offset, std::size_t bytes) const;
  // Makes [offset, offset + bytes) the file `fd`'s [file_offset, ...), read-only and paged in
  // when read (a saved map's tile: TerrainMap::open); offsets on pages. Such a range can be
  // shared like fresh memory, and the kernel may drop its pages and read them again.
  void map_file(std::size_t offset, int fd, std::size_t file_offset, std::size_t bytes);
  // Read-only from now on (and so are the pages other versions share from here).
  void seal();

  void* data() { return base_; }
  const void* data() const { return base_; }
  std::size_t bytes() const { return bytes_; }

 private:
  void* base_ = nullptr;
  std::size_t bytes_ = 0;
};

// An array of plain T on TilePages: elements start as zero bytes and are never destroyed (an
// Eigen vector qualifies, though Eigen does not declare it trivially copyable).
template <class T>
class TileArray {
  static_assert(std::is_trivially_destructible_v<T>, "TileArray holds plain data");

 public:
  // A tile's run starts on a multiple of kAlign elements: a page for every element size.
  static constexpr std::size_t kAlign = TilePages::kPage;
  static constexpr std::size_t capacity_for(std::size_t n) { return (n + kAlign - 1) / kAlign * kAlign; }

  TileArray() = default;
  explicit TileArray(std::size_t n) : pages_(n * sizeof(T)), size_(n) {}
  T* data() { return static_cast<T*>(pages_.data()); }
  const T* data() const { return static_cast<const T*>(pages_.data()); }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t k) { return data()[k]; }
  const T& operator[](std::size_t k) const { return data()[k]; }
  ArrayView<T> view() const { return {data(), size_}; }
  // Elements [at, at + capacity_for(n)) become `from`'s [from_at, ...): both multiples of kAlign.
  void share(std::size_t at, const TileArray& from, std::size_t from_at, std::size_t n) {
    pages_.share(at * sizeof(T), from.pages_, from_at * sizeof(T), capacity_for(n) * sizeof(T));
  }
  // Elements [at, at + n) about to be written: their pages allocated at once (at a multiple of kAlign).
  void populate(std::size_t at, std::size_t n) { pages_.populate(at * sizeof(T), n * sizeof(T)); }
  // Elements [at, at + capacity_for(n)) out of resident memory until read again (a multiple of kAlign).
  void drop(std::size_t at, std::size_t n) const { pages_.drop(at * sizeof(T), capacity_for(n) * sizeof(T)); }
  // Elements [at, at + capacity_for(n)) become the file's bytes from file_offset (a page multiple).
  void map_file(std::size_t at, int fd, std::size_t file_offset, std::size_t n) {
    pages_.map_file(at * sizeof(T), fd, file_offset, capacity_for(n) * sizeof(T));
  }
  void seal() { pages_.seal(); }

 private:
  TilePages pages_;
  std::size_t size_ = 0;
};

}  // namespace muons
