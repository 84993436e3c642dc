#include "muons/tile_pages.hpp"

#include <gtest/gtest.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace muons {
namespace {

constexpr std::size_t kPage = TilePages::kPage;

TEST(TilePages, FreshPagesAreZeroAndWritable) {
  TilePages p(3 * kPage - 10);
  ASSERT_EQ(p.bytes(), 3 * kPage);  // whole pages
  const auto* c = static_cast<const unsigned char*>(p.data());
  for (std::size_t k = 0; k < p.bytes(); k += 97) ASSERT_EQ(c[k], 0);
  std::memset(p.data(), 0x5a, p.bytes());
  EXPECT_EQ(static_cast<const unsigned char*>(p.data())[p.bytes() - 1], 0x5a);
  EXPECT_EQ(TilePages(0).data(), nullptr);
}

TEST(TilePages, ASharedRangeIsTheSamePagesAndOutlivesItsSource) {
  TilePages next(4 * kPage);
  std::memset(next.data(), 1, next.bytes());
  {
    TilePages before(4 * kPage);
    auto* b = static_cast<unsigned char*>(before.data());
    std::memset(b, 7, before.bytes());
    next.share(kPage, before, 2 * kPage, 2 * kPage);
    const auto* n = static_cast<const unsigned char*>(next.data());
    EXPECT_EQ(n[kPage], 7);
    EXPECT_EQ(n[0], 1);          // outside the range: its own pages
    EXPECT_EQ(n[3 * kPage], 1);
    b[2 * kPage + 5] = 42;  // the same physical pages: a write shows through (never done to a sealed map)
    EXPECT_EQ(n[kPage + 5], 42);
  }
  const auto* n = static_cast<const unsigned char*>(next.data());
  EXPECT_EQ(n[kPage + 5], 42);
  EXPECT_EQ(n[3 * kPage - 1], 7);
}

// Pages of `p` in memory, of [offset, offset + bytes).
std::size_t resident(const TilePages& p, std::size_t offset, std::size_t bytes) {
  std::vector<unsigned char> in(bytes / kPage);
  if (mincore(static_cast<char*>(const_cast<void*>(p.data())) + offset, bytes, in.data()) != 0) return SIZE_MAX;
  return static_cast<std::size_t>(std::count_if(in.begin(), in.end(), [](unsigned char c) { return c & 1; }));
}

TEST(TilePages, APopulatedRangeIsInMemoryZeroAndWritable) {
  TilePages p(8 * kPage);
  EXPECT_EQ(resident(p, 0, p.bytes()), 0u) << "fresh pages are allocated once written";
  p.populate(2 * kPage, 3 * kPage - 100);  // whole pages: 2, 3 and 4
  const auto* c = static_cast<const unsigned char*>(p.data());
#ifdef MADV_POPULATE_WRITE
  TilePages probe(kPage);
  if (madvise(probe.data(), kPage, MADV_POPULATE_WRITE) == 0) {
    EXPECT_EQ(resident(p, 2 * kPage, 3 * kPage), 3u);
    EXPECT_EQ(resident(p, 0, 2 * kPage), 0u);
    EXPECT_EQ(resident(p, 5 * kPage, 3 * kPage), 0u);
  }
#endif
  for (std::size_t k = 2 * kPage; k < 5 * kPage; k += 61) ASSERT_EQ(c[k], 0);
  std::memset(static_cast<char*>(p.data()) + 2 * kPage, 3, 3 * kPage);
  EXPECT_EQ(c[5 * kPage - 1], 3);
  EXPECT_THROW(p.populate(1, kPage), std::invalid_argument);
  EXPECT_THROW(p.populate(7 * kPage, 2 * kPage), std::invalid_argument);
}

TEST(TilePages, RangesOffThePagesAreRefused) {
  TilePages a(2 * kPage), b(2 * kPage);
  EXPECT_THROW(a.share(1, b, 0, kPage), std::invalid_argument);
  EXPECT_THROW(a.share(0, b, kPage, 2 * kPage), std::invalid_argument);
  EXPECT_THROW(a.share(kPage, b, 0, 2 * kPage), std::invalid_argument);
}

TEST(TilePagesDeathTest, ASealedMapCannotBeWritten) {
  TilePages p(kPage);
  static_cast<unsigned char*>(p.data())[0] = 3;
  p.seal();
  EXPECT_EQ(static_cast<const unsigned char*>(p.data())[0], 3);
  EXPECT_DEATH(static_cast<volatile unsigned char*>(p.data())[0] = 4, "");
}

TEST(TileArray, RunsStartOnPagesForEveryElementSize) {
  static_assert(TileArray<uint8_t>::capacity_for(1) * sizeof(uint8_t) % kPage == 0);
  static_assert(TileArray<float>::capacity_for(4097) == 2 * TileArray<float>::kAlign);
  TileArray<float> before(TileArray<float>::kAlign * 2), next(TileArray<float>::kAlign * 3);
  for (std::size_t k = 0; k < before.size(); ++k) before[k] = static_cast<float>(k);
  before.seal();
  next.share(TileArray<float>::kAlign * 2, before, TileArray<float>::kAlign, 10);
  EXPECT_EQ(next[TileArray<float>::kAlign * 2 + 9], static_cast<float>(TileArray<float>::kAlign + 9));
  EXPECT_EQ(next[0], 0.0f);
}

}  // namespace
}  // namespace muons
