#pragma once
// The server's log (spdlog, to stderr): human-readable by default or one JSON object per
// line, with one line per request (method, map, outcome, status, duration, peer).
#include <memory>
#include <string>

namespace spdlog {
class logger;
}

namespace muons::server {

class RequestLog {
 public:
  RequestLog(bool json, const std::string& level);
  void request(const std::string& method, const std::string& map, const std::string& outcome,
               const std::string& code, double duration_ms, const std::string& peer);
  void info(const std::string& message);
  void warn(const std::string& message);
  void error(const std::string& message);

 private:
  std::string field(const std::string& key, const std::string& value, bool first = false) const;
  bool json_;
  std::shared_ptr<spdlog::logger> log_;
};

}  // namespace muons::server
