#pragma once
// File-system steps shared by the stores: a write that survives a crash whole or not at all
// (temporary file, fsync, rename, fsync of the directory), and directory listings.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace muons::server {

// A runtime_error saying what failed and errno's text.
std::runtime_error sys_error(const std::string& what);
void make_dir(const std::string& path);
void fsync_dir(const std::string& dir);
void write_all(int fd, const void* data, std::size_t n, const std::string& path);
// Sorted names in `dir`, hidden files left out; empty when it does not exist.
std::vector<std::string> list_dir(const std::string& dir);
// `bytes` as dir/name: written to `tmp_path`, fsynced, renamed into place, dir fsynced.
void write_file_durably(const std::string& dir, const std::string& name, const std::string& bytes,
                        const std::string& tmp_path);

}  // namespace muons::server
