#include "trial_claims.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "muons/error.hpp"

namespace muons::sim {

TrialClaims TrialClaims::create() {
  const char* tmp = std::getenv("TMPDIR");
  std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/muons-sim-claims-XXXXXX";
  const int fd = mkostemp(path.data(), O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot create the campaign's trial counter in " + path);
  // Gone from the directory at once, so a killed campaign leaves nothing behind; the workers
  // open it through this process's descriptor (each its own open file, as flock needs).
  unlink(path.c_str());
  return TrialClaims(fd, "/proc/" + std::to_string(getpid()) + "/fd/" + std::to_string(fd));
}

TrialClaims::TrialClaims(const std::string& path) : fd_(open(path.c_str(), O_RDWR | O_CLOEXEC)), path_(path) {
  if (fd_ < 0) throw InputError("--claims", "cannot open the campaign's trial counter " + path);
}

TrialClaims::TrialClaims(TrialClaims&& other) noexcept : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)) {}

TrialClaims::~TrialClaims() {
  if (fd_ >= 0) close(fd_);
}

std::size_t TrialClaims::next() {
  // An exclusive lock around read-increment-write: the processes share no memory. An empty
  // file reads as 0.
  while (flock(fd_, LOCK_EX) != 0)
    if (errno != EINTR) throw std::runtime_error("cannot lock the campaign's trial counter " + path_);
  uint64_t value = 0;
  const ssize_t got = pread(fd_, &value, sizeof value, 0);
  const uint64_t after = (got == sizeof value ? value : 0) + 1;
  const bool wrote = pwrite(fd_, &after, sizeof after, 0) == sizeof after;
  flock(fd_, LOCK_UN);
  if (got != 0 && got != sizeof value) throw std::runtime_error("the campaign's trial counter " + path_ + " is torn");
  if (!wrote) throw std::runtime_error("cannot advance the campaign's trial counter " + path_);
  return after - 1;
}

}  // namespace muons::sim
