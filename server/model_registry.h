// The loaded models. Filled at start-up (registry_setup.h says which servables exist — one
// explicit function, no self-registration) and changed afterwards only by the model manager
// (load / unload / reload). Thread-safe: readers take a snapshot (a shared_ptr to an immutable
// list) under a short lock, writers publish a new list (copy on write), so a request that
// resolved a servable keeps it alive until it is answered even when it is unloaded meanwhile.
//
// Resolution for a task:
//   - TASK_BASELINE always resolves to the default baseline servable (the request's model_name is
//     ignored by Baseline, inference.proto).
//   - TASK_SEGMENT / TASK_ORIENT: UNAVAILABLE naming the missing kind of model when no loaded
//     model serves the task; else an empty name selects the task's default (the configured
//     default model when it is loaded and serves the task, else the first registered one),
//     an unknown name or version is NOT_FOUND, a model that does not serve the task is
//     INVALID_ARGUMENT. An empty version selects the newest (numeric versions compare as numbers).
#ifndef DOG_SERVER_MODEL_REGISTRY_H_
#define DOG_SERVER_MODEL_REGISTRY_H_

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "dog/v1/inference.pb.h"
#include "server/servable.h"

namespace dog::server {

class ModelRegistry {
 public:
  // ALREADY_EXISTS when (name, version) is registered; INVALID_ARGUMENT for an empty name or
  // version, or a servable that serves no task.
  absl::Status Register(std::shared_ptr<const Servable> servable);

  // Publishes `servable`, replacing the registered one of the same (name, version) in place
  // (keeping its position) or appending it. Returns the replaced servable (null when none).
  // INVALID_ARGUMENT like Register().
  absl::StatusOr<std::shared_ptr<const Servable>> Replace(std::shared_ptr<const Servable> servable);

  // Removes (name, version); returns it. NOT_FOUND when it is not registered.
  absl::StatusOr<std::shared_ptr<const Servable>> Unregister(absl::string_view name,
                                                             absl::string_view version);

  // The model used for Segment/Orient requests that name none, when it is loaded ("" = first).
  void SetDefaultModel(std::string name);

  // Every registered servable, in registration order.
  std::vector<std::shared_ptr<const Servable>> All() const;

  absl::StatusOr<std::shared_ptr<const Servable>> Resolve(v1::Task task, absl::string_view name,
                                                          absl::string_view version) const;

  // NOT_FOUND naming the model (and version) when it is not loaded.
  absl::StatusOr<std::shared_ptr<const Servable>> Find(absl::string_view name,
                                                       absl::string_view version) const;

  v1::ListModelsResponse List() const;

  // Sorted unique names of the loaded models, for messages and health service names.
  std::vector<std::string> Names() const;

 private:
  struct State {
    std::vector<std::shared_ptr<const Servable>> servables;  // registration order
    std::string default_model;
  };
  std::shared_ptr<const State> Snapshot() const;
  static absl::Status CheckServable(const Servable* servable);
  static absl::StatusOr<std::shared_ptr<const Servable>> FindIn(const State& state,
                                                                absl::string_view name,
                                                                absl::string_view version);
  static std::shared_ptr<const Servable> DefaultFor(const State& state, v1::Task task);
  static std::vector<std::string> NamesIn(const State& state);

  mutable std::mutex mu_;  // guards state_ (the pointer, not the pointee)
  std::shared_ptr<const State> state_ = std::make_shared<const State>();
};

// "3" > "10" is false: versions that are both decimal numbers compare numerically, others
// lexicographically. True when a is newer than b.
bool VersionNewer(absl::string_view a, absl::string_view b);

}  // namespace dog::server

#endif  // DOG_SERVER_MODEL_REGISTRY_H_
