#include "request_log.hpp"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "muons/error.hpp"
#include "muons/plan_json.hpp"

namespace muons::server {
RequestLog::RequestLog(bool json, const std::string& level) : json_(json) {
  log_ = std::make_shared<spdlog::logger>("muons", std::make_shared<spdlog::sinks::stderr_sink_mt>());
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw InputError("--log-level", "unknown level '" + level + "' (trace, debug, info, warn, error, off)");
  log_->set_level(lvl);
  log_->flush_on(spdlog::level::trace);
  log_->set_pattern(json ? R"({"time":"%Y-%m-%dT%H:%M:%S.%e%z","level":"%l",%v})" : "%Y-%m-%d %H:%M:%S.%e %-5l %v");
}

std::string RequestLog::field(const std::string& key, const std::string& value, bool first) const {
  if (json_) return std::string(first ? "" : ",") + "\"" + key + "\":\"" + json_escape(value) + "\"";
  return std::string(first ? "" : " ") + key + "=" + (value.empty() ? "-" : value);
}

void RequestLog::request(const std::string& method, const std::string& map, const std::string& outcome,
                         const std::string& code, double duration_ms, const std::string& peer) {
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.1f", duration_ms);
  std::string line = json_ ? "\"msg\":\"request\"," : "request ";
  line += field("method", method, true) + field("map", map) + field("outcome", outcome) + field("code", code);
  line += json_ ? std::string(",\"duration_ms\":") + ms : std::string(" duration_ms=") + ms;
  line += field("peer", peer);
  log_->info(line);
}

void RequestLog::info(const std::string& m) { log_->info(json_ ? "\"msg\":\"" + json_escape(m) + "\"" : m); }
void RequestLog::warn(const std::string& m) { log_->warn(json_ ? "\"msg\":\"" + json_escape(m) + "\"" : m); }
void RequestLog::error(const std::string& m) { log_->error(json_ ? "\"msg\":\"" + json_escape(m) + "\"" : m); }

}  // namespace muons::server
