#pragma once
// How the worker processes of one campaign share out its trials: each takes the next trial
// index from a counter in a file they all open, so a worker that finishes early takes over
// the rest instead of idling while another runs a long tail (a fixed split by index gives
// one worker the dearer trials whenever their cost repeats with the split's period).
#include <cstddef>
#include <string>
#include <utility>

namespace muons::sim {

class TrialClaims {
 public:
  // A new counter at 0 in a temporary file that no directory lists: path() reaches it (through
  // /proc) while this object lives.
  static TrialClaims create();
  // The counter at `path`, made by create() in the process that started the workers.
  explicit TrialClaims(const std::string& path);
  TrialClaims(TrialClaims&& other) noexcept;
  TrialClaims(const TrialClaims&) = delete;
  TrialClaims& operator=(const TrialClaims&) = delete;
  ~TrialClaims();

  // The next unclaimed index (0, 1, 2, ... across all processes; each index once).
  std::size_t next();
  const std::string& path() const { return path_; }

 private:
  TrialClaims(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
};

}  // namespace muons::sim
