#include "durable_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace muons::server {

std::runtime_error sys_error(const std::string& what) {
  return std::runtime_error(what + ": " + std::strerror(errno));
}

void make_dir(const std::string& path) {
  if (mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) throw sys_error("cannot create " + path);
}

void fsync_dir(const std::string& dir) {
  const int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) throw sys_error("cannot open " + dir);
  fsync(fd);
  close(fd);
}

void write_all(int fd, const void* data, std::size_t n, const std::string& path) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw sys_error("cannot write " + path);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d))
      if (e->d_name[0] != '.') out.emplace_back(e->d_name);
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void write_file_durably(const std::string& dir, const std::string& name, const std::vector<std::string_view>& parts,
                        const std::string& tmp_path) {
  const int fd = open(tmp_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw sys_error("cannot create " + tmp_path);
  try {
    for (std::string_view part : parts) write_all(fd, part.data(), part.size(), tmp_path);
    if (fsync(fd) != 0) throw sys_error("cannot fsync " + tmp_path);
  } catch (...) {
    close(fd);
    std::remove(tmp_path.c_str());
    throw;
  }
  close(fd);
  const std::string path = dir + "/" + name;
  if (std::rename(tmp_path.c_str(), path.c_str()) != 0) {
    std::remove(tmp_path.c_str());
    throw sys_error("cannot move " + path + " into place");
  }
  fsync_dir(dir);
}

TempFile::TempFile(std::string path) : path_(std::move(path)) {
  fd_ = open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw sys_error("cannot create " + path_);
}

TempFile::~TempFile() {
  close();
  std::remove(path_.c_str());
}

void TempFile::write(std::string_view bytes) { write_all(fd_, bytes.data(), bytes.size(), path_); }

void TempFile::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace muons::server
