// dogserve: the DOG inference server. Parses flags / YAML into a ServerConfig, serves until
// SIGTERM or SIGINT, then shuts down gracefully (health NOT_SERVING, stop accepting, drain
// in-flight work up to drain-timeout-s) and exits 0. SIGHUP re-reads the config file and loads,
// reloads or unloads models to match it (DogServer::ReloadConfig). Exit 2: bad command line or
// config; exit 1: the server could not start.
//
// Signals: SIGTERM/SIGINT/SIGHUP are blocked in every thread (the mask is set before any thread
// starts and inherited by gRPC's threads) and taken synchronously by sigwait() on the main
// thread — no signal handler, no global state.
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "server/config.h"
#include "server/dog_server.h"
#include "server/memory_trimmer.h"

namespace {

int Serve(const dog::server::ServerConfig& config, const sigset_t& signals) {
  absl::StatusOr<std::unique_ptr<dog::server::DogServer>> server =
      dog::server::DogServer::Start(config);
  if (!server.ok()) {
    std::fprintf(stderr, "dogserve: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  if ((*server)->metrics_port() != 0) {
    std::printf("dogserve: serving gRPC on %s, metrics on http://%s/metrics\n",
                (*server)->address().c_str(),
                dog::server::WithPort(config.metrics_listen, (*server)->metrics_port()).c_str());
  } else {
    std::printf("dogserve: serving gRPC on %s, metrics endpoint disabled\n",
                (*server)->address().c_str());
  }
  std::fflush(stdout);

  int signal_number = 0;
  for (;;) {
    if (sigwait(&signals, &signal_number) != 0) {
      std::fprintf(stderr, "dogserve: sigwait failed\n");
      return 1;
    }
    if (signal_number != SIGHUP) break;
    std::printf("dogserve: received SIGHUP, reloading the configuration\n");
    std::fflush(stdout);
    // Errors are logged by the server; it keeps serving with the running configuration.
    (void)(*server)->ReloadConfig();
  }
  std::printf(
      "dogserve: received %s, draining (NOT_SERVING; new calls still served for %g s, then "
      "in-flight work for up to %g s)\n",
      signal_number == SIGTERM ? "SIGTERM" : "SIGINT", config.shutdown_grace_s,
      config.drain_timeout_s);
  std::fflush(stdout);
  (*server)->Shutdown();
  std::printf("dogserve: stopped\n");
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  const std::vector<std::string> args(argv, argv + argc);
  absl::StatusOr<dog::server::CommandLine> command_line = dog::server::ParseCommandLine(args);
  if (!command_line.ok()) {
    std::fprintf(stderr, "dogserve: %s\n", std::string(command_line.status().message()).c_str());
    return 2;
  }
  if (command_line->help) {
    std::fputs(dog::server::UsageText().c_str(), stdout);
    return 0;
  }
  dog::server::KeepFreedFrameMemory();
  return Serve(command_line->config, signals);
}
