// The loaded models. Built once at start-up (registry_setup.h says which servables exist —
// one explicit function, no self-registration) and immutable afterwards, so lookups need no lock.
//
// Resolution for a task:
//   - TASK_BASELINE always resolves to the default baseline servable (the request's model_name is
//     ignored by Baseline, inference.proto).
//   - TASK_SEGMENT / TASK_ORIENT: UNAVAILABLE naming the missing kind of model when no loaded
//     model serves the task; else an empty name selects the task's default (first registered),
//     an unknown name or version is NOT_FOUND, a model that does not serve the task is
//     INVALID_ARGUMENT. An empty version selects the newest (numeric versions compare as numbers).
#ifndef DOG_SERVER_MODEL_REGISTRY_H_
#define DOG_SERVER_MODEL_REGISTRY_H_

#include <memory>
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

  absl::StatusOr<std::shared_ptr<const Servable>> Resolve(v1::Task task, absl::string_view name,
                                                          absl::string_view version) const;

  // NOT_FOUND naming the model (and version) when it is not loaded.
  absl::StatusOr<std::shared_ptr<const Servable>> Find(absl::string_view name,
                                                       absl::string_view version) const;

  v1::ListModelsResponse List() const;

  // Sorted unique names of the loaded models, for messages and health service names.
  std::vector<std::string> Names() const;

 private:
  std::vector<std::shared_ptr<const Servable>> servables_;  // registration order
};

// "3" > "10" is false: versions that are both decimal numbers compare numerically, others
// lexicographically. True when a is newer than b.
bool VersionNewer(absl::string_view a, absl::string_view b);

}  // namespace dog::server

#endif  // DOG_SERVER_MODEL_REGISTRY_H_
