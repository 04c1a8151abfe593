// TLS, mTLS and bearer tokens, positive and negative, plus the reflection switch and the metrics
// endpoint's contents. Certificates are generated at test time with the openssl command-line
// tool (skipped when it is not installed); no key is ever committed.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/admin_client.h"
#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "gtest/gtest.h"
#include "tests/server/grpc_probe.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

// A CA, a server certificate for 127.0.0.1/localhost and a client certificate signed by it, and
// a second ("rogue") CA with its own client certificate. EC P-256 keys (fast to generate).
class Certificates {
 public:
  explicit Certificates(const ModelRepo& dir) : dir_(dir.dir()) {}
  bool Generate() {
    const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string cd = absl::StrCat("cd '", dir_, "' && ");
    return Run(cd + "printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > server.ext") &&
           Run(cd + "printf 'extendedKeyUsage=clientAuth\\n' > client.ext") &&
           MakeCa(cd, key, "ca") && MakeCa(cd, key, "rogue_ca") &&
           MakeLeaf(cd, key, "server", "ca", "server.ext") &&
           MakeLeaf(cd, key, "client", "ca", "client.ext") &&
           MakeLeaf(cd, key, "rogue_client", "rogue_ca", "client.ext");
  }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

 private:
  static bool Run(const std::string& command) {
    return std::system(("(" + command + ") > /dev/null 2>&1").c_str()) == 0;
  }
  static bool MakeCa(const std::string& cd, const std::string& key, const std::string& name) {
    return Run(cd + "openssl req -x509 " + key + " -keyout " + name + ".key -out " + name +
               ".pem -days 1 -subj /CN=" + name);
  }
  static bool MakeLeaf(const std::string& cd, const std::string& key, const std::string& name,
                       const std::string& ca, const std::string& ext) {
    return Run(cd + "openssl req " + key + " -keyout " + name + ".key -out " + name +
               ".csr -subj /CN=" + name) &&
           Run(cd + "openssl x509 -req -in " + name + ".csr -CA " + ca + ".pem -CAkey " + ca +
               ".key -CAcreateserial -out " + name + ".pem -days 1 -extfile " + ext);
  }
  std::string dir_;
};

class SecurityTest : public ServerTest {
 protected:
  void SetUp() override {
    repo_.Write("inference.tokens", "# inference\ninference-secret\n\n");
    repo_.Write("admin.tokens", "admin-secret\n");
  }
  void RequireOpenssl() {
    if (std::system("openssl version > /dev/null 2>&1") != 0) {
      GTEST_SKIP() << "the openssl command-line tool is not installed (Debian package openssl)";
    }
    ASSERT_TRUE(certs_.Generate()) << "openssl failed to generate the test certificates";
  }
  absl::Status Call(client::ClientOptions options) {
    options.deadline = std::chrono::milliseconds(5000);
    // The certificate names 127.0.0.1 and localhost; gRPC matches the target's host name.
    absl::StatusOr<client::DogClient> c =
        client::DogClient::Connect(absl::StrCat("localhost:", server().port()), std::move(options));
    if (!c.ok()) return c.status();
    return c->Baseline(RequestFor(dog::testing::MakeDemoGrid(16, 16, 1))).status();
  }
  absl::Status AdminCall(const std::string& token) {
    client::ClientOptions options;
    options.token = token;
    absl::StatusOr<client::DogClient> c = client::DogClient::Connect(server().address(), options);
    if (!c.ok()) return c.status();
    return client::AdminClient(*c).ListLoaded().status();
  }

  ModelRepo repo_;
  Certificates certs_{repo_};
};

TEST_F(SecurityTest, TlsServesTrustingClientsOnly) {
  RequireOpenssl();
  ServerConfig config = TestConfig();
  config.tls_cert = certs_.Path("server.pem");
  config.tls_key = certs_.Path("server.key");
  absl::StatusOr<std::unique_ptr<DogServer>> s = DogServer::Start(config);
  ASSERT_TRUE(s.ok()) << s.status();
  server_ = *std::move(s);
  client::ClientOptions tls;
  tls.root_certs_path = certs_.Path("ca.pem");
  const absl::Status good = Call(tls);
  EXPECT_TRUE(good.ok()) << good;
  EXPECT_EQ(Call(client::ClientOptions{}).code(), absl::StatusCode::kUnavailable);  // plaintext
  client::ClientOptions wrong_ca;
  wrong_ca.root_certs_path = certs_.Path("rogue_ca.pem");
  EXPECT_EQ(Call(wrong_ca).code(), absl::StatusCode::kUnavailable);
}

TEST_F(SecurityTest, MutualTlsRequiresAClientCertificateFromTheConfiguredCa) {
  RequireOpenssl();
  ServerConfig config = TestConfig();
  config.tls_cert = certs_.Path("server.pem");
  config.tls_key = certs_.Path("server.key");
  config.tls_client_ca = certs_.Path("ca.pem");
  absl::StatusOr<std::unique_ptr<DogServer>> s = DogServer::Start(config);
  ASSERT_TRUE(s.ok()) << s.status();
  server_ = *std::move(s);
  client::ClientOptions mtls;
  mtls.root_certs_path = certs_.Path("ca.pem");
  mtls.client_cert_path = certs_.Path("client.pem");
  mtls.client_key_path = certs_.Path("client.key");
  EXPECT_TRUE(Call(mtls).ok()) << Call(mtls);
  client::ClientOptions no_cert;
  no_cert.root_certs_path = certs_.Path("ca.pem");
  EXPECT_EQ(Call(no_cert).code(), absl::StatusCode::kUnavailable);
  client::ClientOptions rogue = mtls;
  rogue.client_cert_path = certs_.Path("rogue_client.pem");
  rogue.client_key_path = certs_.Path("rogue_client.key");
  EXPECT_EQ(Call(rogue).code(), absl::StatusCode::kUnavailable);
}

TEST_F(SecurityTest, BadTlsFilesAreConfigErrors) {
  ServerConfig config = TestConfig();
  config.tls_cert = repo_.Path("missing.pem");
  config.tls_key = repo_.Path("missing.key");
  const absl::Status s = DogServer::Start(config).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("tls-cert: cannot read"));
  config.tls_key = "";
  EXPECT_THAT(std::string(CheckConfig(config).message()), HasSubstr("both (TLS) or neither"));
}

TEST_F(SecurityTest, InferenceAndAdminTokensAreSeparate) {
  ServerConfig config = TestConfig();
  config.inference_token_file = repo_.Path("inference.tokens");
  config.admin_token_file = repo_.Path("admin.tokens");
  StartServer(config);
  client::ClientOptions none;
  const absl::Status missing = Call(none);
  EXPECT_EQ(missing.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(std::string(missing.message()), HasSubstr("authorization: Bearer"));
  client::ClientOptions wrong;
  wrong.token = "inference-secreT";
  EXPECT_EQ(Call(wrong).code(), absl::StatusCode::kUnauthenticated);
  client::ClientOptions inference;
  inference.token = "inference-secret";
  EXPECT_TRUE(Call(inference).ok());
  client::ClientOptions admin;
  admin.token = "admin-secret";
  EXPECT_TRUE(Call(admin).ok());  // admin tokens may infer too

  EXPECT_EQ(AdminCall("").code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(AdminCall("inference-secret").code(), absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(AdminCall("admin-secret").ok());

  // Streams and the model listing are checked too; health is not (probes send no metadata).
  absl::StatusOr<client::DogClient> anonymous = client::DogClient::Connect(server().address());
  ASSERT_TRUE(anonymous.ok());
  EXPECT_EQ(anonymous->ListModels().status().code(), absl::StatusCode::kUnauthenticated);
  auto session = anonymous->OpenStream();
  ASSERT_TRUE(session.ok());
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_EQ((*session)->Finish().code(), absl::StatusCode::kUnauthenticated);
  auto channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  EXPECT_EQ(*HealthCheck(channel, "dog.v1.DogInference"), 1);
  EXPECT_THAT(server().metrics().SerializeText(),
              HasSubstr("dog_rejected_requests_total{reason=\"unauthenticated\"}"));
}

TEST_F(SecurityTest, InferenceTokensWithoutAdminTokensCloseTheAdminService) {
  ServerConfig config = TestConfig();
  config.inference_token_file = repo_.Path("inference.tokens");
  StartServer(config);
  const absl::Status s = AdminCall("inference-secret");
  EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_THAT(std::string(s.message()), HasSubstr("no admin-token-file"));
  repo_.Write("empty.tokens", "# nothing\n");
  config.admin_token_file = repo_.Path("empty.tokens");
  EXPECT_THAT(std::string(DogServer::Start(config).status().message()),
              HasSubstr("holds no token"));
}

TEST_F(SecurityTest, ReflectionCanBeSwitchedOff) {
  StartServer();
  auto channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  const absl::StatusOr<std::string> on = ReflectionListServices(channel);
  ASSERT_TRUE(on.ok()) << on.status();
  EXPECT_THAT(*on, HasSubstr("dog.v1.DogAdmin"));
  TearDown();
  ServerConfig config = TestConfig();
  config.reflection = false;
  StartServer(config);
  channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  const absl::StatusOr<std::string> off = ReflectionListServices(channel);
  EXPECT_FALSE(off.ok()) << "reflection answered although it is off";
}

TEST_F(SecurityTest, MetricsEndpointCarriesNoRequestData) {
  ServerConfig config = TestConfig();
  config.metrics_listen = "127.0.0.1:0";
  StartServer(config);
  Grid grid = dog::testing::MakeDemoGrid(32, 32, 1);
  grid.source_id = "vehicle-secret-42";
  v1::InferenceRequest request = RequestFor(grid);
  request.set_model_name("client-chosen-name");
  ASSERT_TRUE(client().Baseline(request).ok());
  request.set_model_name("client-chosen-name");
  (void)client().Segment(request);
  const absl::StatusOr<std::string> text = HttpGet(server().metrics_port(), "/metrics");
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_THAT(*text, HasSubstr("dog_requests_total"));
  EXPECT_THAT(*text, ::testing::Not(HasSubstr("vehicle-secret-42")));
  EXPECT_THAT(*text, ::testing::Not(HasSubstr("client-chosen-name")));
}

}  // namespace
}  // namespace dog::server::testing
