#include "server/config.h"

#include <fstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::server {
namespace {

using ::testing::HasSubstr;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

absl::StatusOr<CommandLine> Parse(std::vector<std::string> args) {
  args.insert(args.begin(), "dogserve");
  return ParseCommandLine(args);
}

TEST(ConfigTest, DefaultsMatchTheDesign) {
  const absl::StatusOr<CommandLine> c = Parse({});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_FALSE(c->help);
  EXPECT_EQ(c->config.listen, "0.0.0.0:50051");
  EXPECT_EQ(c->config.metrics_listen, "0.0.0.0:9464");
  EXPECT_GE(c->config.max_receive_mib, 64);
  EXPECT_FLOAT_EQ(c->config.baseline.occupancy_threshold, 0.7f);
}

TEST(ConfigTest, FlagsInBothSpellings) {
  const absl::StatusOr<CommandLine> c =
      Parse({"--listen", "127.0.0.1:1", "--metrics-listen=127.0.0.1:2", "--workers", "5",
             "--queue-size=7", "--max-receive-mib", "128", "--drain-timeout-s", "2.5",
             "--shutdown-grace-s=0.25"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->config.listen, "127.0.0.1:1");
  EXPECT_EQ(c->config.metrics_listen, "127.0.0.1:2");
  EXPECT_EQ(c->config.workers, 5);
  EXPECT_EQ(c->config.queue_size, 7);
  EXPECT_EQ(c->config.max_receive_mib, 128);
  EXPECT_DOUBLE_EQ(c->config.drain_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(c->config.shutdown_grace_s, 0.25);
}

TEST(ConfigTest, HelpIsRecognised) {
  const absl::StatusOr<CommandLine> c = Parse({"--workers", "3", "--help"});
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->help);
  EXPECT_THAT(UsageText(), HasSubstr("--max-receive-mib"));
}

TEST(ConfigTest, FileIsLoadedAndFlagsOverrideIt) {
  const std::string path = WriteFile("dogserve.yaml",
                                     "listen: 127.0.0.1:7000\n"
                                     "workers: 3\n"
                                     "baseline:\n"
                                     "  mahalanobis-threshold: 4.5\n"
                                     "clustering:\n"
                                     "  min-pts: 5\n");
  const absl::StatusOr<CommandLine> c = Parse({"--workers", "9", "--config", path});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->config.listen, "127.0.0.1:7000");
  EXPECT_EQ(c->config.workers, 9);  // flag wins, whatever the order on the command line
  EXPECT_FLOAT_EQ(c->config.baseline.mahalanobis_threshold, 4.5f);
  EXPECT_EQ(c->config.clustering.min_pts, 5);
}

TEST(ConfigTest, ShippedDefaultConfigParses) {
  const absl::StatusOr<CommandLine> c = Parse({"--config", "configs/dogserve.yaml"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->config.listen, "0.0.0.0:50051");
  EXPECT_EQ(c->config.metrics_listen, "0.0.0.0:9464");
}

TEST(ConfigTest, ErrorsNameTheKey) {
  struct Case {
    std::vector<std::string> args;
    std::string yaml;  // when set, passed as --config
    std::string message_part;
  };
  const std::vector<Case> cases = {
      {{"--bogus", "1"}, "", "unknown flag --bogus"},
      {{"--workers", "many"}, "", "--workers: expected an integer, got \"many\""},
      {{"--workers", "0"}, "", "workers: expected 1..256, got 0"},
      {{"--queue-size"}, "", "--queue-size: missing value"},
      {{"positional"}, "", "unexpected argument"},
      {{"--max-receive-mib", "4096"}, "", "max-receive-mib"},
      {{"--drain-timeout-s", "nan"}, "", "drain-timeout-s"},
      {{"--shutdown-grace-s", "601"}, "", "shutdown-grace-s: expected 0..600"},
      {{}, "workerz: 2\n", "unknown config key \"workerz\""},
      {{}, "baseline:\n  occupancy: 0.5\n", "unknown config key \"baseline.occupancy\""},
      {{}, "queue-size: [1, 2]\n", "queue-size: expected a single value"},
      {{}, "workers: two\n", "workers: expected an integer"},
      {{}, "baseline:\n  occupancy-threshold: 2\n", "occupancy_threshold"},
      {{}, "listen: [\n", "invalid YAML"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    if (!c.yaml.empty()) {
      args.push_back("--config");
      args.push_back(WriteFile("bad.yaml", c.yaml));
    }
    const absl::StatusOr<CommandLine> parsed = Parse(args);
    EXPECT_EQ(parsed.status().code(), absl::StatusCode::kInvalidArgument)
        << c.message_part << ": " << parsed.status();
    EXPECT_THAT(std::string(parsed.status().message()), HasSubstr(c.message_part));
  }
  const absl::StatusOr<CommandLine> missing = Parse({"--config", "/nonexistent/dogserve.yaml"});
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace dog::server
