#pragma once
// Small derived results kept in the cache directory (measured capability, feasible missions):
// written whole to a per-process temporary file and renamed into place, so campaign workers
// racing to write the same result never leave a torn file.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace muons::sim {

inline void write_cache_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace muons::sim
