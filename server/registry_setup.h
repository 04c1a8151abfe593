// The one place that decides which servables a server loads (DESIGN §3: explicit registration,
// no static initializers). Today: the Nuss baseline. A CNN model plugs in here: load
// models/<name>/<version>/model.onnx through core/engine, wrap the session in a Servable that
// lists TASK_SEGMENT (and TASK_ORIENT when it has orientation heads), Register() it.
#ifndef DOG_SERVER_REGISTRY_SETUP_H_
#define DOG_SERVER_REGISTRY_SETUP_H_

#include <memory>

#include "absl/status/statusor.h"
#include "server/config.h"
#include "server/model_registry.h"

namespace dog::server {

absl::StatusOr<std::unique_ptr<ModelRegistry>> BuildModelRegistry(const ServerConfig& config);

}  // namespace dog::server

#endif  // DOG_SERVER_REGISTRY_SETUP_H_
