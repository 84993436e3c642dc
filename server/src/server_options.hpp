#pragma once
// muons-server's configuration: command-line flags, each also settable through an
// environment variable MUONS_<FLAG> (upper case, '-' as '_'), flags winning.
#include <string>

#include "map_store.hpp"

namespace muons::server {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "muons-data";
  std::string vehicle_profiles;  // a profile file stored at start (empty: none)
  int workers = 2;
  int queue = 8;
  StoreLimits limits;
  std::string tls_cert, tls_key;
  std::string auth_token_file;
  std::string metrics_listen = "127.0.0.1:9464";  // "off" disables
  bool log_json = false;
  std::string log_level = "info";
  double shutdown_grace_s = 10;
  std::string port_file;  // written once listening: the gRPC port, then the metrics port
};

extern const char* kServerUsage;

// Throws InputError naming the flag.
ServerOptions parse_server_options(int argc, char** argv);

}  // namespace muons::server
