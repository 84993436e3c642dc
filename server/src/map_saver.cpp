#include "map_saver.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <filesystem>
#include <utility>

namespace muons::server {

MapSaver::MapSaver(std::function<bool(const std::string& id)> wanted, Saved saved)
    : wanted_(std::move(wanted)), saved_callback_(std::move(saved)), thread_([this] { run(); }) {}

MapSaver::~MapSaver() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void MapSaver::save(const std::string& id, const std::string& dir, uint64_t version, std::shared_ptr<const TerrainMap> map,
                    std::shared_ptr<const TerrainMap> before) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    jobs_.push_back({id, dir, version, std::move(map), std::move(before)});
  }
  cv_.notify_all();
}

void MapSaver::wait_idle() {
  std::unique_lock<std::mutex> lock(mu_);
  idle_.wait(lock, [&] { return jobs_.empty() && !busy_; });
}

void MapSaver::run() {
  // Behind plans and updates, on the CPU and the disk: saving is never what a client waits for.
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  setpriority(PRIO_PROCESS, tid, 10);
  constexpr int kWhoProcess = 1, kClassBestEffort = 2, kClassShift = 13, kLowest = 7;  // linux/ioprio.h
  syscall(SYS_ioprio_set, kWhoProcess, static_cast<int>(tid), (kClassBestEffort << kClassShift) | kLowest);
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, and everything queued is saved
      job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = true;
    }
    try {
      if (wanted_(job.id)) {
        job.map->save(job.dir, job.version, job.before.get());
        TerrainMap::keep_saved(job.dir, job.version);
        ++saved_;
        saved_callback_(job.id, job.dir, job.version, job.map);
      }
      if (!wanted_(job.id)) std::filesystem::remove_all(job.dir);  // deleted meanwhile
    } catch (const std::exception&) {
      ++failed_;  // the map is ingested from its points when next loaded
    }
    job = {};  // the maps go before the saver says it is idle
    {
      std::lock_guard<std::mutex> lock(mu_);
      busy_ = false;
    }
    idle_.notify_all();
  }
}

}  // namespace muons::server
