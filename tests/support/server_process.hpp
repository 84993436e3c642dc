#pragma once
// Starts a real muons-server on a free loopback port (port 0, read back from --port-file)
// and stops it with SIGTERM (or SIGKILL) when asked or when destroyed.
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace muons::test {

class ServerProcess {
 public:
  ServerProcess(const std::string& data_dir, std::vector<std::string> extra = {}) : data_dir_(data_dir) {
    const std::string port_file = data_dir + ".port";
    std::remove(port_file.c_str());
    std::vector<std::string> args = {MUONS_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir", data_dir,
                                     "--port-file", port_file, "--metrics-listen", "127.0.0.1:0"};
    args.insert(args.end(), extra.begin(), extra.end());
    log_ = data_dir + ".log";
    pid_ = fork();
    if (pid_ == 0) {
      freopen(log_.c_str(), "a", stderr);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    for (int i = 0; i < 1000; ++i) {  // up to 10 s
      std::ifstream in(port_file);
      if (in >> port_ >> metrics_port_) return;
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("muons-server exited at start; see " + log_);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    stop(SIGKILL);
    throw std::runtime_error("muons-server did not start within 10 s; see " + log_);
  }
  ~ServerProcess() { stop(SIGTERM); }

  // Sends `sig` and waits for the process (SIGKILL after 15 s). Returns the exit status.
  int stop(int sig = SIGTERM) {
    if (pid_ <= 0) return -1;
    kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 1500; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int metrics_port() const { return metrics_port_; }
  int pid() const { return pid_; }
  const std::string& log_path() const { return log_; }
  std::shared_ptr<grpc::Channel> channel() const {
    return grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
  }

 private:
  std::string data_dir_, log_;
  pid_t pid_ = -1;
  int port_ = 0, metrics_port_ = 0;
};

}  // namespace muons::test
