#include "server_options.hpp"

#include <cstdlib>
#include <thread>

#include "cli_args.hpp"
#include "muons/error.hpp"

namespace muons::server {

const char* kServerUsage = R"(usage: muons-server [options]
The muons planning service (gRPC): map uploads, MUONS plans and terrain assessment.
  --listen ADDR            gRPC address (default 127.0.0.1:50051; loopback only unless changed)
  --data-dir DIR           where maps and vehicle profiles are stored (default ./muons-data)
  --vehicle-profiles FILE  store these vehicle profiles at start (JSON: one profile or {"profiles": [...]};
                           docs/VEHICLES.md); a bad one stops the server, naming the field
  --workers N              plans run at once (default: hardware threads)
  --queue N                plans that may wait for a worker, in arrival order (default 2 x workers); beyond: RESOURCE_EXHAUSTED
  --max-upload-bytes N     largest upload accepted (default 536870912)
  --max-points N           most points in one map (default 20000000)
  --max-map-extent M       widest map in x or y, metres (default 100000); wider uploads are refused
  --max-loaded-points N    points the maps hold in memory (default 60000000): raw squares, then ray-cast tiles, then whole maps least recently used go first
  --map-versions-kept N    versions of each map kept for plans that name one ("id@3"; default 16); older ones are
                           folded into the map's file
  --tls-cert FILE --tls-key FILE   serve TLS with this PEM certificate chain and key
  --auth-token-file FILE   require "authorization: Bearer <token>" on every RPC except health
  --metrics-listen ADDR    Prometheus metrics over HTTP (default 127.0.0.1:9464; "off" to disable)
  --log-format human|json  (default human)
  --log-level LEVEL        trace, debug, info, warn, error (default info)
  --shutdown-grace S       seconds in-flight requests get on SIGTERM before they are cancelled
                           (default 10, at most 3600)
  --port-file FILE         write the gRPC port and the metrics port there once listening
Every flag can also be set as an environment variable, e.g. MUONS_DATA_DIR=/data.
)";

ServerOptions parse_server_options(int argc, char** argv) {
  const std::set<std::string> keys = {"listen", "data-dir", "workers", "queue", "max-upload-bytes", "max-points", "max-map-extent",
                                      "max-loaded-points", "map-versions-kept", "tls-cert", "tls-key", "auth-token-file", "metrics-listen",
                                      "log-format", "log-level", "shutdown-grace", "port-file", "vehicle-profiles"};
  cli::Args args(argc, argv, keys, {});
  const auto get = [&](const std::string& key) -> std::optional<std::string> {
    if (auto v = args.get(key)) return v;
    std::string env = "MUONS_";
    for (char c : key) env += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (const char* v = std::getenv(env.c_str())) return std::string(v);
    return std::nullopt;
  };
  const auto positive = [&](const std::string& key, long long dflt) {
    auto v = get(key);
    if (!v) return dflt;
    const long long n = cli::parse_int("--" + key, *v);
    if (n <= 0) throw InputError("--" + key, "must be > 0");
    return n;
  };
  // HOST:PORT (or unix:PATH for gRPC): gRPC and civetweb would take a port past 65535 modulo
  // 65536 and listen somewhere else unseen.
  const auto address = [](const std::string& key, const std::string& value) {
    if (key == "listen" && value.rfind("unix:", 0) == 0) return value;
    const auto colon = value.rfind(':');
    const std::string port = colon == std::string::npos ? value : value.substr(colon + 1);
    if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
        std::stoi(port) > 65535)
      throw InputError("--" + key, "must be HOST:PORT with PORT in [0, 65535], got '" + value + "'");
    return value;
  };
  ServerOptions o;
  o.workers = static_cast<int>(positive("workers", std::max(1u, std::thread::hardware_concurrency())));
  o.queue = 2 * o.workers;  // FIFO: an accepted plan waits at most two plan times
  if (auto v = get("queue")) {
    o.queue = static_cast<int>(cli::parse_int("--queue", *v));
    if (o.queue < 0) throw InputError("--queue", "must be >= 0");
  }
  if (auto v = get("listen")) o.listen = address("listen", *v);
  if (auto v = get("data-dir")) o.data_dir = *v;
  if (auto v = get("vehicle-profiles")) o.vehicle_profiles = *v;
  o.limits.max_upload_bytes = positive("max-upload-bytes", static_cast<long long>(o.limits.max_upload_bytes));
  o.limits.max_points = positive("max-points", static_cast<long long>(o.limits.max_points));
  o.limits.max_extent_m = static_cast<double>(positive("max-map-extent", static_cast<long long>(o.limits.max_extent_m)));
  o.limits.max_loaded_points = positive("max-loaded-points", static_cast<long long>(o.limits.max_loaded_points));
  o.limits.versions_kept = positive("map-versions-kept", static_cast<long long>(o.limits.versions_kept));
  if (auto v = get("tls-cert")) o.tls_cert = *v;
  if (auto v = get("tls-key")) o.tls_key = *v;
  if (o.tls_cert.empty() != o.tls_key.empty()) throw InputError("--tls-cert", "--tls-cert and --tls-key go together");
  if (auto v = get("auth-token-file")) o.auth_token_file = *v;
  if (auto v = get("metrics-listen")) o.metrics_listen = *v == "off" ? "" : address("metrics-listen", *v);
  if (auto v = get("log-format")) {
    if (*v != "human" && *v != "json") throw InputError("--log-format", "must be human or json");
    o.log_json = *v == "json";
  }
  if (auto v = get("log-level")) o.log_level = *v;
  if (auto v = get("shutdown-grace")) {
    o.shutdown_grace_s = cli::parse_double("--shutdown-grace", *v);
    if (!(o.shutdown_grace_s >= 0 && o.shutdown_grace_s <= 3600))
      throw InputError("--shutdown-grace", "must be in [0, 3600] s");
  }
  if (auto v = get("port-file")) o.port_file = *v;
  return o;
}

}  // namespace muons::server
