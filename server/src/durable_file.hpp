#pragma once
// File-system steps shared by the stores: a write that survives a crash whole or not at all
// (temporary file, fsync, rename, fsync of the directory), and directory listings.
#include <cstddef>
#include <stdexcept>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace muons::server {

// A runtime_error saying what failed and errno's text.
std::runtime_error sys_error(const std::string& what);
void make_dir(const std::string& path);
void fsync_dir(const std::string& dir);
void write_all(int fd, const void* data, std::size_t n, const std::string& path);
// Sorted names in `dir`, hidden files left out; empty when it does not exist.
std::vector<std::string> list_dir(const std::string& dir);
// `parts`, one after the other, as dir/name: written to `tmp_path`, fsynced, renamed into
// place, dir fsynced. A crash leaves the old file or the new one, never part of it.
void write_file_durably(const std::string& dir, const std::string& name, const std::vector<std::string_view>& parts,
                        const std::string& tmp_path);

// A file written once and removed when it goes out of scope (an update's scan while it is read).
class TempFile {
 public:
  explicit TempFile(std::string path);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  void write(std::string_view bytes);
  void close();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace muons::server
