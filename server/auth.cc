#include "server/auth.h"

#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace dog::server {
namespace {

bool Contains(const std::vector<std::string>& tokens, absl::string_view token) {
  bool found = false;
  for (const std::string& t : tokens) found |= TokenEquals(t, token);  // no early exit
  return found;
}

}  // namespace

bool TokenEquals(absl::string_view a, absl::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]);
  }
  return diff == 0;
}

absl::StatusOr<std::vector<std::string>> ReadTokenFile(const std::string& key,
                                                       const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(key, ": cannot read \"", path, "\""));
  std::stringstream text;
  text << in.rdbuf();
  std::vector<std::string> tokens;
  for (absl::string_view line : absl::StrSplit(text.str(), '\n')) {
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line.front() == '#') continue;
    tokens.emplace_back(line);
  }
  if (tokens.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(key, ": \"", path, "\" holds no token"));
  }
  return tokens;
}

absl::Status Authorizer::Update(const ServerConfig& config) {
  auto next = std::make_shared<Tokens>();
  if (!config.inference_token_file.empty()) {
    absl::StatusOr<std::vector<std::string>> t =
        ReadTokenFile("inference-token-file", config.inference_token_file);
    if (!t.ok()) return t.status();
    next->inference = *std::move(t);
  }
  if (!config.admin_token_file.empty()) {
    absl::StatusOr<std::vector<std::string>> t =
        ReadTokenFile("admin-token-file", config.admin_token_file);
    if (!t.ok()) return t.status();
    next->admin = *std::move(t);
  }
  std::lock_guard<std::mutex> lock(mu_);
  tokens_ = std::move(next);
  return absl::OkStatus();
}

std::shared_ptr<const Authorizer::Tokens> Authorizer::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tokens_;
}

bool Authorizer::inference_protected() const { return !Snapshot()->inference.empty(); }

absl::Status Authorizer::Check(absl::string_view value, AuthScope scope) const {
  const std::shared_ptr<const Tokens> tokens = Snapshot();
  const bool need = scope == AuthScope::kInference
                        ? !tokens->inference.empty()
                        : !tokens->admin.empty() || !tokens->inference.empty();
  if (!need) return absl::OkStatus();
  if (scope == AuthScope::kAdmin && tokens->admin.empty()) {
    return absl::PermissionDeniedError(
        "dog.v1.DogAdmin is disabled: inference tokens are configured but no admin-token-file");
  }
  absl::string_view token = absl::StripAsciiWhitespace(value);
  if (token.empty()) {
    return absl::UnauthenticatedError(
        "missing \"authorization: Bearer <token>\" metadata (this server requires a token)");
  }
  if (token.size() < 7 || !absl::EqualsIgnoreCase(token.substr(0, 7), "bearer ")) {
    return absl::UnauthenticatedError("authorization: expected \"Bearer <token>\"");
  }
  token = absl::StripAsciiWhitespace(token.substr(7));
  const bool admin = Contains(tokens->admin, token);
  if (scope == AuthScope::kAdmin) {
    if (admin) return absl::OkStatus();
    if (Contains(tokens->inference, token)) {
      return absl::PermissionDeniedError("this token may call DogInference but not DogAdmin");
    }
    return absl::UnauthenticatedError("authorization: unknown token");
  }
  if (admin || Contains(tokens->inference, token)) return absl::OkStatus();
  return absl::UnauthenticatedError("authorization: unknown token");
}

absl::Status Authorizer::Check(const grpc::CallbackServerContext& context, AuthScope scope) const {
  const auto& metadata = context.client_metadata();
  auto it = metadata.find("authorization");
  const absl::string_view value = it == metadata.end()
                                      ? absl::string_view()
                                      : absl::string_view(it->second.data(), it->second.size());
  return Check(value, scope);
}

}  // namespace dog::server
