#include "muons/tile_pages.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

namespace muons {

namespace {

std::size_t whole_pages(std::size_t bytes) { return (bytes + TilePages::kPage - 1) / TilePages::kPage * TilePages::kPage; }

[[noreturn]] void fail(const char* what) {
  if (errno == ENOMEM) throw std::bad_alloc();
  throw std::runtime_error(std::string("map memory: ") + what + ": " + std::strerror(errno));
}

}  // namespace

TilePages::TilePages(std::size_t bytes) : bytes_(whole_pages(bytes)) {
  if (bytes_ == 0) return;
  // Shared, not private: only a shared mapping's pages can be mapped again elsewhere (share()).
  // Anonymous shared memory is shmem: pages exist once written, and live while a mapping does.
  void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) fail("mmap");
  base_ = p;
}

TilePages::~TilePages() {
  if (base_) munmap(base_, bytes_);
}

TilePages::TilePages(TilePages&& o) noexcept : base_(std::exchange(o.base_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}

TilePages& TilePages::operator=(TilePages&& o) noexcept {
  if (this != &o) {
    if (base_) munmap(base_, bytes_);
    base_ = std::exchange(o.base_, nullptr);
    bytes_ = std::exchange(o.bytes_, 0);
  }
  return *this;
}

void TilePages::share(std::size_t offset, const TilePages& from, std::size_t from_offset, std::size_t bytes) {
  if (bytes == 0) return;
  if (offset % kPage || from_offset % kPage || offset + bytes > bytes_ || from_offset + bytes > from.bytes_)
    throw std::invalid_argument("TilePages::share: a range off the pages");
  // An old size of 0 maps the same pages of a shared mapping once more (mremap(2)), here in
  // place of this memory's own (never written, so never allocated) pages.
  char* src = static_cast<char*>(const_cast<void*>(from.base_)) + from_offset;
  char* dst = static_cast<char*>(base_) + offset;
  if (mremap(src, 0, bytes, MREMAP_MAYMOVE | MREMAP_FIXED, dst) == MAP_FAILED) fail("mremap");
}

void TilePages::populate(std::size_t offset, std::size_t bytes) {
  if (bytes == 0) return;
  if (offset % kPage || offset + bytes > bytes_) throw std::invalid_argument("TilePages::populate: a range off the pages");
#ifdef MADV_POPULATE_WRITE
  // One call faults the range in; a kernel without it (before 5.14) faults them as written.
  madvise(static_cast<char*>(base_) + offset, whole_pages(bytes), MADV_POPULATE_WRITE);
#endif
}

void TilePages::drop(std::size_t offset, std::size_t bytes) const {
  if (bytes == 0) return;
  if (offset % kPage || offset + bytes > bytes_) throw std::invalid_argument("TilePages::drop: a range off the pages");
  // Shared mappings (a file, shmem): the pages' contents stay behind the mapping.
  madvise(static_cast<char*>(base_) + offset, whole_pages(bytes), MADV_DONTNEED);
}

void TilePages::map_file(std::size_t offset, int fd, std::size_t file_offset, std::size_t bytes) {
  if (bytes == 0) return;
  if (offset % kPage || file_offset % kPage || offset + bytes > bytes_)
    throw std::invalid_argument("TilePages::map_file: a range off the pages");
  // Shared: a later version maps these pages again (share()), and none is ever written.
  if (mmap(static_cast<char*>(base_) + offset, bytes, PROT_READ, MAP_SHARED | MAP_FIXED, fd,
           static_cast<off_t>(file_offset)) == MAP_FAILED)
    fail("mmap of a map file");
}

void TilePages::seal() {
  if (base_ && mprotect(base_, bytes_, PROT_READ) != 0) fail("mprotect");
}

}  // namespace muons
