#include "server/model_registry.h"

#include <algorithm>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"

namespace dog::server {
namespace {

bool IsDecimal(absl::string_view s) {
  return !s.empty() && s.size() <= 18 &&
         std::all_of(s.begin(), s.end(), [](char c) { return absl::ascii_isdigit(c); });
}

absl::string_view TaskNoun(v1::Task task) {
  switch (task) {
    case v1::TASK_SEGMENT:
      return "segmentation";
    case v1::TASK_ORIENT:
      return "orientation";
    case v1::TASK_BASELINE:
      return "baseline";
    default:
      return "task";
  }
}

std::string QuotedNames(const std::vector<std::string>& names) {
  return absl::StrJoin(names, ", ", [](std::string* out, const std::string& n) {
    absl::StrAppend(out, "\"", n, "\"");
  });
}

}  // namespace

bool VersionNewer(absl::string_view a, absl::string_view b) {
  if (IsDecimal(a) && IsDecimal(b)) return std::stoll(std::string(a)) > std::stoll(std::string(b));
  return a > b;
}

bool Serves(const Servable& servable, v1::Task task) {
  const auto& tasks = servable.info().tasks();
  return std::find(tasks.begin(), tasks.end(), task) != tasks.end();
}

std::shared_ptr<const ModelRegistry::State> ModelRegistry::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

absl::Status ModelRegistry::CheckServable(const Servable* servable) {
  if (servable == nullptr) return absl::InvalidArgumentError("servable is null");
  const v1::ModelInfo& info = servable->info();
  if (info.name().empty() || info.version().empty()) {
    return absl::InvalidArgumentError("a servable needs a non-empty name and version");
  }
  if (info.tasks().empty()) {
    return absl::InvalidArgumentError(absl::StrCat("model \"", info.name(), "\" serves no task"));
  }
  return absl::OkStatus();
}

absl::Status ModelRegistry::Register(std::shared_ptr<const Servable> servable) {
  if (absl::Status s = CheckServable(servable.get()); !s.ok()) return s;
  const v1::ModelInfo& info = servable->info();
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& s : state_->servables) {
    if (s->info().name() == info.name() && s->info().version() == info.version()) {
      return absl::AlreadyExistsError(absl::StrCat("model \"", info.name(), "\" version \"",
                                                   info.version(), "\" is already registered"));
    }
  }
  auto next = std::make_shared<State>(*state_);
  next->servables.push_back(std::move(servable));
  state_ = std::move(next);
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const Servable>> ModelRegistry::Replace(
    std::shared_ptr<const Servable> servable) {
  if (absl::Status s = CheckServable(servable.get()); !s.ok()) return s;
  const v1::ModelInfo& info = servable->info();
  std::lock_guard<std::mutex> lock(mu_);
  auto next = std::make_shared<State>(*state_);
  std::shared_ptr<const Servable> old;
  for (auto& s : next->servables) {
    if (s->info().name() == info.name() && s->info().version() == info.version()) {
      old = std::move(s);
      s = std::move(servable);
      break;
    }
  }
  if (old == nullptr) next->servables.push_back(std::move(servable));
  state_ = std::move(next);
  return old;
}

absl::StatusOr<std::shared_ptr<const Servable>> ModelRegistry::Unregister(
    absl::string_view name, absl::string_view version) {
  std::lock_guard<std::mutex> lock(mu_);
  auto next = std::make_shared<State>(*state_);
  for (auto it = next->servables.begin(); it != next->servables.end(); ++it) {
    if ((*it)->info().name() == name && (*it)->info().version() == version) {
      std::shared_ptr<const Servable> removed = std::move(*it);
      next->servables.erase(it);
      state_ = std::move(next);
      return removed;
    }
  }
  return absl::NotFoundError(
      absl::StrCat("model \"", name, "\" version \"", version, "\" is not loaded"));
}

void ModelRegistry::SetDefaultModel(std::string name) {
  std::lock_guard<std::mutex> lock(mu_);
  auto next = std::make_shared<State>(*state_);
  next->default_model = std::move(name);
  state_ = std::move(next);
}

std::vector<std::shared_ptr<const Servable>> ModelRegistry::All() const {
  return Snapshot()->servables;
}

absl::StatusOr<std::shared_ptr<const Servable>> ModelRegistry::Find(
    absl::string_view name, absl::string_view version) const {
  return FindIn(*Snapshot(), name, version);
}

absl::StatusOr<std::shared_ptr<const Servable>> ModelRegistry::FindIn(const State& state,
                                                                      absl::string_view name,
                                                                      absl::string_view version) {
  std::shared_ptr<const Servable> best;
  std::vector<std::string> versions;
  for (const auto& s : state.servables) {
    if (s->info().name() != name) continue;
    versions.push_back(s->info().version());
    if (!version.empty()) {
      if (s->info().version() == version) return s;
    } else if (best == nullptr || VersionNewer(s->info().version(), best->info().version())) {
      best = s;
    }
  }
  if (best != nullptr) return best;
  if (versions.empty()) {
    return absl::NotFoundError(absl::StrCat(
        "model \"", name, "\" is not loaded; loaded models: ", QuotedNames(NamesIn(state))));
  }
  return absl::NotFoundError(
      absl::StrCat("model \"", name, "\" version \"", version,
                   "\" is not loaded; loaded versions: ", QuotedNames(versions)));
}

std::shared_ptr<const Servable> ModelRegistry::DefaultFor(const State& state, v1::Task task) {
  if (!state.default_model.empty() && task != v1::TASK_BASELINE) {
    for (const auto& s : state.servables) {
      if (s->info().name() == state.default_model && Serves(*s, task)) return s;
    }
  }
  for (const auto& s : state.servables) {
    if (Serves(*s, task)) return s;
  }
  return nullptr;
}

absl::StatusOr<std::shared_ptr<const Servable>> ModelRegistry::Resolve(
    v1::Task task, absl::string_view name, absl::string_view version) const {
  const std::shared_ptr<const State> state = Snapshot();
  const std::shared_ptr<const Servable> default_for_task = DefaultFor(*state, task);
  if (default_for_task == nullptr) {
    return absl::UnavailableError(
        absl::StrCat("no ", TaskNoun(task), " model is loaded (requested \"",
                     name.empty() ? absl::string_view("default") : name,
                     "\"); this server serves only ", QuotedNames(NamesIn(*state))));
  }
  if (task == v1::TASK_BASELINE) {
    // Baseline ignores model_name (inference.proto); newest version of the default baseline.
    return FindIn(*state, default_for_task->info().name(), "");
  }
  if (name.empty()) return FindIn(*state, default_for_task->info().name(), version);
  absl::StatusOr<std::shared_ptr<const Servable>> found = FindIn(*state, name, version);
  if (!found.ok()) return found.status();
  if (!Serves(**found, task)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model_name: model \"", name, "\" does not serve the ", TaskNoun(task), " task"));
  }
  return found;
}

v1::ListModelsResponse ModelRegistry::List() const {
  const std::shared_ptr<const State> state = Snapshot();
  v1::ListModelsResponse response;
  for (const auto& s : state->servables) *response.add_models() = s->info();
  for (v1::Task task : {v1::TASK_SEGMENT, v1::TASK_BASELINE}) {
    if (auto s = DefaultFor(*state, task); s != nullptr) {
      response.set_default_model(s->info().name());
      break;
    }
  }
  return response;
}

std::vector<std::string> ModelRegistry::Names() const { return NamesIn(*Snapshot()); }

std::vector<std::string> ModelRegistry::NamesIn(const State& state) {
  std::vector<std::string> names;
  for (const auto& s : state.servables) names.push_back(s->info().name());
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

}  // namespace dog::server
