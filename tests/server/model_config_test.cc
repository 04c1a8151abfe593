// The model and security keys of the server config: the `models:` list, model-defaults, version
// policies, flags, checks; and the shipped configs/dogserve.yaml.
#include "server/model_config.h"

#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/config.h"

namespace dog::server {
namespace {

using ::testing::HasSubstr;

absl::StatusOr<ServerConfig> FromYaml(const std::string& yaml) {
  ServerConfig config;
  if (absl::Status s = ApplyYamlConfig(yaml, &config); !s.ok()) return s;
  if (absl::Status s = CheckConfig(config); !s.ok()) return s;
  return config;
}

TEST(ModelConfigTest, ModelsListWithDefaultsAndOverrides) {
  const absl::StatusOr<ServerConfig> c = FromYaml(R"(
models-dir: /srv/models:/var/lib/models
backend: cpu
default-model: vgg
model-scan: true
model-defaults:
  max-batch: 8
  max-queue-delay-us: 500
  sessions: 2
models:
  - name: vgg
    versions: [1, "2"]
    max-batch: 2
    wait-when-idle: true
  - name: alex
    versions: all
    optional: true
    precision: bf16
    queue-size: 7
  - name: latest_only
    versions: latest
)");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->models_dir, "/srv/models:/var/lib/models");
  EXPECT_EQ(SplitRepositories(c->models_dir),
            (std::vector<std::string>{"/srv/models", "/var/lib/models"}));
  EXPECT_EQ(c->backend, "cpu");
  EXPECT_EQ(c->default_model, "vgg");
  EXPECT_TRUE(c->model_scan);
  ASSERT_EQ(c->models.size(), 3u);
  EXPECT_EQ(c->models[0].versions, (std::vector<std::string>{"1", "2"}));
  EXPECT_FALSE(c->models[0].optional);
  EXPECT_TRUE(c->models[1].all_versions);
  EXPECT_TRUE(c->models[1].optional);
  EXPECT_TRUE(c->models[2].versions.empty());
  EXPECT_FALSE(c->models[2].all_versions);
  const ModelSettings vgg = EffectiveSettings(c->model_defaults, c->models[0]);
  EXPECT_EQ(vgg.max_batch, 2);
  EXPECT_EQ(vgg.max_queue_delay_us, 500);
  EXPECT_EQ(vgg.sessions, 2);
  EXPECT_TRUE(vgg.wait_when_idle);
  const ModelSettings alex = EffectiveSettings(c->model_defaults, c->models[1]);
  EXPECT_FALSE(alex.wait_when_idle);  // the default: lone frames of an idle model run at once
  EXPECT_EQ(alex.max_batch, 8);
  EXPECT_EQ(alex.precision, "bf16");
  EXPECT_EQ(alex.queue_size, 7);
}

TEST(ModelConfigTest, BadModelEntriesNameTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"models:\n  - versions: [1]\n", "models[0].name: required key is missing"},
      {"models:\n  - name: a\n    max-bacth: 2\n", "unknown config key \"models[0].max-bacth\""},
      {"models:\n  - name: a\n    max-batch: 0\n", "models[0].max-batch: expected 1..256"},
      {"models:\n  - name: a\n    sessions: many\n", "models[0].sessions: expected an integer"},
      {"models:\n  - name: a\n    backend: tpu\n", "models[0].backend: expected auto, cpu or cuda"},
      {"models:\n  - name: a\n    precision: int8\n", "expected fp32, tf32, bf16 or fp16"},
      {"models:\n  - name: a\n  - name: a\n", "models[1].name: expected a name not listed before"},
      {"models:\n  - name: ../etc\n", "models[0].name: expected a folder name"},
      {"models:\n  - name: nuss_baseline\n", "other than the built-in nuss_baseline"},
      {"models:\n  - name: a\n    optional: maybe\n", "models[0].optional: expected true or false"},
      {"models:\n  - name: a\n    versions: [all, 2]\n", "not a mix"},
      {"models: vgg\n", "models: expected a list"},
      {"models:\n  - a\n", "models[0]: expected a mapping"},
      {"model-defaults:\n  max-queue-delay-us: -1\n", "model-defaults.max-queue-delay-us"},
      {"model-defaults:\n  wait-when-idle: often\n",
       "model-defaults.wait-when-idle: expected true or false"},
      {"models:\n  - name: a\n    wait-when-idle: 2\n",
       "models[0].wait-when-idle: expected true or false"},
      {"model-defaults:\n  wat: 1\n", "unknown config key \"model-defaults.wat\""},
      {"backend: gpu\n", "backend: expected auto, cpu or cuda"},
      {"model-scan: sometimes\n", "model-scan: expected true or false"},
      {"tls-cert: a.pem\n", "tls-cert, tls-key: expected both"},
      {"tls-client-ca: ca.pem\n", "tls-client-ca: needs tls-cert"},
      {"default-model: a/b\n", "default-model: expected a model name"},
  };
  for (const auto& [yaml, message] : cases) {
    const absl::StatusOr<ServerConfig> c = FromYaml(yaml);
    ASSERT_FALSE(c.ok()) << yaml;
    EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument) << yaml;
    EXPECT_THAT(std::string(c.status().message()), HasSubstr(message)) << yaml;
  }
}

TEST(ModelConfigTest, DevicesPlaceAModelOnChosenDevicesOrAll) {
  const absl::StatusOr<ServerConfig> c = FromYaml(R"(
model-defaults:
  devices: [0, 1]
models:
  - name: everywhere
    devices: all
  - name: second
    devices: 1
  - name: listed
    devices: [2, 0]
  - name: inherits
)");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->model_defaults.devices, (DevicePlacement{false, {0, 1}}));
  const auto settings = [&](int i) { return EffectiveSettings(c->model_defaults, c->models[i]); };
  EXPECT_TRUE(settings(0).devices.all);
  EXPECT_EQ(settings(1).devices.ordinals, (std::vector<int>{1}));
  EXPECT_EQ(settings(2).devices.ordinals, (std::vector<int>{2, 0}));
  EXPECT_EQ(settings(3).devices.ordinals, (std::vector<int>{0, 1}));
  EXPECT_EQ(ModelSettings{}.devices.ordinals, (std::vector<int>{0}));  // default: device 0

  const absl::StatusOr<CommandLine> flag =
      ParseCommandLine({"dogserve", "--model-defaults.devices=all"});
  ASSERT_TRUE(flag.ok()) << flag.status();
  EXPECT_TRUE(flag->config.model_defaults.devices.all);
  const absl::StatusOr<CommandLine> list =
      ParseCommandLine({"dogserve", "--model-defaults.devices", "0,3"});
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(list->config.model_defaults.devices.ordinals, (std::vector<int>{0, 3}));
}

TEST(ModelConfigTest, BadDevicesNameTheKeyAndTheExpectedValue) {
  const std::pair<const char*, const char*> cases[] = {
      {"models:\n  - name: a\n    devices: gpu1\n",
       "models[0].devices: expected \"all\" or device ordinals 0..63"},
      {"models:\n  - name: a\n    devices: [0, 0]\n",
       "models[0].devices: device 0 is listed twice"},
      {"models:\n  - name: a\n    devices: [all, 1]\n",
       "models[0].devices: expected \"all\" or a list"},
      {"models:\n  - name: a\n    devices: 64\n", "expected \"all\" or device ordinals 0..63"},
      {"models:\n  - name: a\n    devices: -1\n", "expected \"all\" or device ordinals 0..63"},
      {"models:\n  - name: a\n    devices: [[0]]\n", "models[0].devices: expected device ordinals"},
      {"model-defaults:\n  devices: \"1,1\"\n", "model-defaults.devices: device 1 is listed twice"},
      {"model-defaults:\n  devices: [0, x]\n", "model-defaults.devices: expected \"all\""},
  };
  for (const auto& [yaml, message] : cases) {
    const absl::StatusOr<ServerConfig> c = FromYaml(yaml);
    ASSERT_FALSE(c.ok()) << yaml;
    EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument) << yaml;
    EXPECT_THAT(std::string(c.status().message()), HasSubstr(message)) << yaml;
  }
}

TEST(ModelConfigTest, ResolveDevicesAgainstWhatTheBackendSees) {
  EXPECT_EQ(*ResolveDevices(DevicePlacement{true, {}}, 4, "cuda", "devices"),
            (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(*ResolveDevices(DevicePlacement{true, {}}, 1, "cpu", "devices"), (std::vector<int>{0}));
  EXPECT_EQ(*ResolveDevices(DevicePlacement{false, {1, 0}}, 2, "cuda", "devices"),
            (std::vector<int>{1, 0}));
  const auto missing = ResolveDevices(DevicePlacement{false, {0, 2}}, 2, "cuda", "devices");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(missing.status().message(),
            "devices: device 2 is not visible: the cuda backend sees 2 devices (0..1)");
  EXPECT_EQ(ResolveDevices(DevicePlacement{false, {1}}, 1, "cpu", "devices").status().message(),
            "devices: device 1 is not visible: the cpu backend sees 1 device (0)");
}

TEST(ModelConfigTest, FlagsSetModelAndSecurityKeysAndAreReappliedOnReread) {
  const absl::StatusOr<CommandLine> c = ParseCommandLine(
      {"dogserve", "--models-dir", "m", "--backend=cpu", "--model-defaults.max-batch", "3",
       "--model-scan", "true", "--reflection=false", "--inference-token-file", "t"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->config.models_dir, "m");
  EXPECT_EQ(c->config.model_defaults.max_batch, 3);
  EXPECT_TRUE(c->config.model_scan);
  EXPECT_FALSE(c->config.reflection);
  EXPECT_EQ(c->config.inference_token_file, "t");
  const absl::StatusOr<ServerConfig> again = RereadConfig(c->config);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->model_defaults.max_batch, 3);
  EXPECT_EQ(again->backend, "cpu");
  EXPECT_THAT(std::string(ParseCommandLine({"dogserve", "--models", "x"}).status().message()),
              HasSubstr("unknown flag --models"));
}

TEST(ModelConfigTest, ShippedConfigParsesAndServesWhateverExists) {
  const absl::StatusOr<CommandLine> c =
      ParseCommandLine({"dogserve", "--config", "configs/dogserve.yaml"});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(c->config.model_scan);
  EXPECT_EQ(c->config.backend, "auto");
  for (const ModelSpec& spec : c->config.models) EXPECT_TRUE(spec.optional) << spec.name;
  EXPECT_TRUE(c->config.tls_cert.empty());
  EXPECT_TRUE(c->config.inference_token_file.empty());
}

TEST(ModelConfigTest, SafeNames) {
  EXPECT_TRUE(IsSafeModelName("vgg_fcn8s-v2.1"));
  for (const char* bad : {"", ".hidden", "a/b", "..", "a b", "ä"}) {
    EXPECT_FALSE(IsSafeModelName(bad)) << bad;
  }
}

}  // namespace
}  // namespace dog::server
