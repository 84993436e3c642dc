// muons-server: the planning service. See `muons-server --help` and README.md.
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <malloc.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "cli_args.hpp"
#include "grpc/health/v1/health.pb.h"
#include "map_store.hpp"
#include "metrics.hpp"
#include "muons/error.hpp"
#include "muons/version.hpp"
#include "plan_pool.hpp"
#include "planning_service.hpp"
#include "reflection_service.hpp"
#include "request_log.hpp"
#include "server_options.hpp"

int main(int argc, char** argv) {
  using namespace muons;
  using namespace muons::server;
  if (cli::print_version_if_asked(argc, argv, "muons-server")) return 0;
  if (cli::wants_help(argc, argv)) {
    std::cout << kServerUsage;
    return 0;
  }
  // Two malloc arenas (unless MALLOC_ARENA_MAX says otherwise): with glibc's default of eight
  // per core, maps built and freed on many gRPC threads left RSS creeping up 14 % in 4 minutes
  // of the soak; with two it stayed within 1 % and 40 % lower (docs/BENCHMARKS.md).
  if (!std::getenv("MALLOC_ARENA_MAX")) mallopt(M_ARENA_MAX, 2);
  // Signals are taken by one thread with sigwait; block them everywhere else first.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  ServerOptions opt;
  try {
    opt = parse_server_options(argc, argv);
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-server: error: %s\n", e.what());
    return 2;
  }
  try {
    RequestLog log(opt.log_json, opt.log_level);
    std::string token;
    if (!opt.auth_token_file.empty()) {
      token = cli::trim(cli::read_file(opt.auth_token_file, "--auth-token-file"));
      if (token.empty()) throw InputError("--auth-token-file", opt.auth_token_file + " is empty");
    }
    MapStore store(opt.data_dir, opt.limits);
    for (const std::string& f : store.set_aside()) log.warn("damaged map file set aside: " + f);
    Metrics metrics(opt.metrics_listen);
    PlanPool pool(opt.workers, opt.queue);
    ProfileStore profiles(opt.data_dir);
    if (!opt.vehicle_profiles.empty())
      for (const VehicleProfile& p : load_vehicle_profiles(opt.vehicle_profiles)) {
        profiles.put(p);
        log.info("vehicle profile \"" + p.name + "\" stored from " + opt.vehicle_profiles);
      }
    for (const std::string& f : profiles.damaged()) log.warn("vehicle profile file not read: " + f);
    PlanningService service(store, profiles, pool, metrics, log, token);
    const std::string planning_name = muons::v1::PlanningService::service_full_name();
    auto reflection = make_reflection_services({planning_name, "grpc.health.v1.Health"},
                                               [&](grpc::ServerContext* ctx) { return service.check_auth(ctx); });
    // Link health.proto's descriptors so reflection can describe grpc.health.v1.Health.
    (void)grpc::health::v1::HealthCheckRequest::descriptor();

    grpc::EnableDefaultHealthCheckService(true);
    std::shared_ptr<grpc::ServerCredentials> creds = grpc::InsecureServerCredentials();
    if (!opt.tls_cert.empty()) {
      grpc::SslServerCredentialsOptions ssl;
      ssl.pem_key_cert_pairs.push_back({cli::read_file(opt.tls_key, "--tls-key"), cli::read_file(opt.tls_cert, "--tls-cert")});
      creds = grpc::SslServerCredentials(ssl);
    }
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort(opt.listen, creds, &port);
    builder.RegisterService(&service);
    for (auto& s : reflection) builder.RegisterService(s.get());
    builder.SetMaxReceiveMessageSize(8 << 20);
    grpc::ResourceQuota quota("muons-server");
    quota.SetMaxThreads(opt.workers + opt.queue + 16);
    builder.SetResourceQuota(quota);
    // Idle polling threads notice a shutdown within this time.
    builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::CQ_TIMEOUT_MSEC, 50);
    std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
    if (!server || port == 0) {
      log.error("cannot listen on " + opt.listen);
      return 1;
    }
    auto* health = server->GetHealthCheckService();
    health->SetServingStatus(planning_name, true);
    health->SetServingStatus("", true);

    std::ostringstream hello;
    hello << "muons-server " << kVersion << " listening on " << opt.listen.substr(0, opt.listen.rfind(':')) << ":" << port
          << (opt.tls_cert.empty() ? " (plaintext" : " (TLS") << (token.empty() ? ", no auth)" : ", bearer token)")
          << "; metrics " << (metrics.port() ? "on port " + std::to_string(metrics.port()) : std::string("off"))
          << "; data " << opt.data_dir << " with " << store.stored_count() << " maps; " << opt.workers
          << " workers, queue " << opt.queue;
    log.info(hello.str());
    if (!opt.port_file.empty()) {
      const std::string tmp = opt.port_file + ".tmp";
      std::ofstream(tmp) << port << "\n" << metrics.port() << "\n";
      std::rename(tmp.c_str(), opt.port_file.c_str());
    }

    std::thread waiter([&] {
      int sig = 0;
      sigwait(&signals, &sig);
      log.info(std::string("received ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") + ", shutting down (grace " +
               std::to_string(opt.shutdown_grace_s) + " s)");
      health->Shutdown();
      const auto grace = std::chrono::system_clock::now() +
                         std::chrono::duration_cast<std::chrono::system_clock::duration>(
                             std::chrono::duration<double>(opt.shutdown_grace_s));
      std::thread([&] {  // past the grace period, running plans are cancelled
        std::this_thread::sleep_until(grace);
        service.begin_shutdown();
      }).detach();
      server->Shutdown(grace);
    });
    server->Wait();
    waiter.join();
    server.reset();
    // The maps are durable already; their tiles (a cache) are saved to the end, so that the
    // next start opens them rather than ingesting.
    store.wait_for_saves();
    log.info("stopped");
    // Every map is already durable on disk. Exit now rather than wait the seconds that
    // civetweb (metrics) and gRPC's background threads take to wind down in destructors.
    std::fflush(nullptr);
    std::_Exit(0);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-server: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-server: error: %s\n", e.what());
    return 1;
  }
}
