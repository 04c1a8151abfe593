// The built dogserve binary: command line, exit codes, and the SIGTERM drain (in-flight requests
// complete, exit status 0). The binary's path comes from CMake (DOGSERVE_PATH).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "client/dog_client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/grpc_probe.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

extern char** environ;

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

// A child dogserve with stdout and stderr on pipes.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    int out[2];
    int err[2];
    EXPECT_EQ(pipe(out), 0);
    EXPECT_EQ(pipe(err), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err[1], 2);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    posix_spawn_file_actions_addclose(&actions, err[0]);
    std::vector<std::string> all = {DOGSERVE_PATH};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid_, DOGSERVE_PATH, &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    close(out[1]);
    close(err[1]);
    out_ = fdopen(out[0], "r");
    err_fd_ = err[0];
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      Wait();
    }
    if (out_ != nullptr) fclose(out_);
    if (err_fd_ >= 0) close(err_fd_);
  }

  // Next stdout line ("" at EOF).
  std::string ReadLine() {
    char buf[1024];
    if (fgets(buf, sizeof(buf), out_) == nullptr) return "";
    return buf;
  }
  std::string ReadAllStdout() {
    std::string all;
    for (std::string line = ReadLine(); !line.empty(); line = ReadLine()) all += line;
    return all;
  }
  std::string ReadAllStderr() {
    std::string all;
    char buf[1024];
    for (ssize_t n; (n = read(err_fd_, buf, sizeof(buf))) > 0;) all.append(buf, n);
    return all;
  }
  // Exit status, or -1 when killed by a signal.
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  FILE* out_ = nullptr;
  int err_fd_ = -1;
};

// The value of the dog_inflight_requests gauge in a Prometheus text exposition, 0 if absent.
int InflightRequests(const std::string& exposition) {
  constexpr std::string_view kName = "dog_inflight_requests ";
  const std::size_t at = exposition.find(std::string("\n") + std::string(kName));
  if (at == std::string::npos) return 0;
  const std::size_t from = at + 1 + kName.size();
  double value = 0;
  if (!absl::SimpleAtod(exposition.substr(from, exposition.find('\n', from) - from), &value)) {
    return 0;
  }
  return static_cast<int>(value);
}

TEST(DogserveBinaryTest, HelpExitsZero) {
  Child child({"--help"});
  EXPECT_THAT(child.ReadAllStdout(), HasSubstr("Usage: dogserve"));
  EXPECT_EQ(child.Wait(), 0);
}

TEST(DogserveBinaryTest, BadCommandLineAndBadConfigExitTwo) {
  {
    Child child({"--workers", "zero"});
    EXPECT_THAT(child.ReadAllStderr(), HasSubstr("--workers: expected an integer"));
    EXPECT_EQ(child.Wait(), 2);
  }
  const std::string path = ::testing::TempDir() + "/unknown_key.yaml";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("listen: 127.0.0.1:0\nwrokers: 2\n", f);
  std::fclose(f);
  Child child({"--config", path});
  EXPECT_THAT(child.ReadAllStderr(), HasSubstr("unknown config key \"wrokers\""));
  EXPECT_EQ(child.Wait(), 2);
}

TEST(DogserveBinaryTest, SigtermDrainsInFlightRequestsAndExitsZero) {
  Child child({"--config", "configs/dogserve.yaml", "--listen", "127.0.0.1:0", "--metrics-listen",
               "127.0.0.1:0", "--workers", "1", "--drain-timeout-s", "60", "--shutdown-grace-s",
               "10"});
  const std::string line = child.ReadLine();
  // "dogserve: serving gRPC on 127.0.0.1:PORT, metrics on http://127.0.0.1:PORT/metrics"
  ASSERT_THAT(line, HasSubstr("dogserve: serving gRPC on 127.0.0.1:"));
  const std::size_t grpc_at = line.find("on ") + 3;
  const std::string address = line.substr(grpc_at, line.find(',') - grpc_at);
  const std::size_t metrics_at = line.find("http://127.0.0.1:") + 17;
  int metrics_port = 0;
  ASSERT_TRUE(
      absl::SimpleAtoi(line.substr(metrics_at, line.find("/metrics") - metrics_at), &metrics_port))
      << line;

  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(60000);
  absl::StatusOr<client::DogClient> client = client::DogClient::Connect(address, options);
  ASSERT_TRUE(client.ok()) << client.status();
  // Frames large enough that the worker is still on the first when the last has arrived (at
  // 1200 x 1200 the first was sometimes answered before the fourth was received).
  const v1::InferenceRequest request =
      RequestFor(dog::testing::MakeDemoGrid(2000, 2000, 6), PlaneDtype::kUint8);
  constexpr int kCalls = 4;
  std::vector<absl::StatusOr<v1::InferenceResponse>> results(kCalls, absl::UnknownError("not run"));
  std::vector<std::thread> threads;
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back([&, i] { results[i] = client->Baseline(request); });
  }
  // Wait until the server holds at least two (one computing, one or more queued). Waiting for
  // all four was flaky on a loaded 2-core machine: the first was sometimes answered before the
  // last had arrived. Calls still arriving after the signal are served within the grace period.
  int held = 0;
  for (int i = 0; i < 1000 && held < 2; ++i) {
    const absl::StatusOr<std::string> text = HttpGet(metrics_port, "/metrics");
    held = text.ok() ? InflightRequests(*text) : 0;
    if (held < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // SIGTERM and join before any assertion, so that a failure is reported, not a terminate().
  const int killed = kill(child.pid(), SIGTERM);
  for (auto& t : threads) t.join();
  ASSERT_GE(held, 2) << "the server never held a queued request next to the one it computed";
  ASSERT_EQ(killed, 0);
  for (int i = 0; i < kCalls; ++i) {
    ASSERT_TRUE(results[i].ok()) << "call " << i << ": " << results[i].status();
    EXPECT_EQ(results[i]->rows(), 2000u);
  }
  const std::string rest = child.ReadAllStdout();
  EXPECT_THAT(rest, HasSubstr("received SIGTERM, draining"));
  EXPECT_THAT(rest, HasSubstr("stopped"));
  EXPECT_EQ(child.Wait(), 0);
}

TEST(DogserveBinaryTest, SighupReloadsTheConfigAndMissingOptionalModelsAreLogLines) {
  ModelRepo repo;
  repo.Add("a", "1", "vgg_fcn32s");
  repo.Add("b", "1", "alex_fcn32s");
  const std::string head =
      "listen: 127.0.0.1:0\nmetrics-listen: \"\"\nbackend: cpu\nmodels-dir: " + repo.dir() +
      "\nmodels:\n  - name: shipped\n    optional: true\n";
  repo.Write("dogserve.yaml", head + "  - name: a\n");
  Child child({"--config", repo.Path("dogserve.yaml")});
  const std::string line = child.ReadLine();
  ASSERT_THAT(line, HasSubstr("dogserve: serving gRPC on 127.0.0.1:"));
  const std::size_t at = line.find("on ") + 3;
  absl::StatusOr<client::DogClient> client =
      client::DogClient::Connect(line.substr(at, line.find(',') - at));
  ASSERT_TRUE(client.ok()) << client.status();
  auto served = [&](const std::string& name) {
    const absl::StatusOr<v1::ListModelsResponse> list = client->ListModels();
    if (!list.ok()) return false;
    for (const v1::ModelInfo& m : list->models()) {
      if (m.name() == name) return true;
    }
    return false;
  };
  EXPECT_TRUE(served("a"));
  EXPECT_FALSE(served("b"));
  repo.Write("dogserve.yaml", head + "  - name: b\n");
  ASSERT_EQ(kill(child.pid(), SIGHUP), 0);
  bool swapped = false;
  for (int i = 0; i < 1000 && !swapped; ++i) {
    swapped = served("b") && !served("a");
    if (!swapped) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(swapped) << "SIGHUP did not swap model a for model b";
  ASSERT_EQ(kill(child.pid(), SIGTERM), 0);
  EXPECT_THAT(child.ReadAllStdout(), HasSubstr("received SIGHUP, reloading the configuration"));
  EXPECT_EQ(child.Wait(), 0);
  const std::string err = child.ReadAllStderr();
  EXPECT_THAT(err, HasSubstr("optional model \"shipped\" skipped"));
  EXPECT_THAT(err, HasSubstr("unloaded model \"a\" version \"1\""));
}

}  // namespace
}  // namespace dog::server::testing
