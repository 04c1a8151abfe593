// The dogctl subcommands. Each takes the arguments after its name and returns the process exit
// status: 0 success, 1 failure (printed on stderr), 2 usage error (kExitUsage).
#ifndef DOG_CLIENT_DOGCTL_COMMANDS_H_
#define DOG_CLIENT_DOGCTL_COMMANDS_H_

#include <span>
#include <string>

namespace dog::dogctl {

int RunReplayCommand(std::span<const std::string> args);
int RunRenderCommand(std::span<const std::string> args);
int RunBenchCommand(std::span<const std::string> args);
int RunDatasetCommand(std::span<const std::string> args);
int RunEvalCommand(std::span<const std::string> args);
int RunLabelCommand(std::span<const std::string> args);
int RunLabelImportCommand(std::span<const std::string> args);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_COMMANDS_H_
