#pragma once
// FNV-1a, 64 bit: stable across runs and platforms, for cache keys, trial seeds and checksums.
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace muons {

// The sum of no bytes: where a sum over pieces starts (each piece's sum carries on from h).
constexpr uint64_t kFnv1a64Empty = 1469598103934665603ull;

inline uint64_t fnv1a64(const void* data, std::size_t n, uint64_t h = kFnv1a64Empty) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}
inline uint64_t fnv1a64(std::string_view s) { return fnv1a64(s.data(), s.size()); }

}  // namespace muons
