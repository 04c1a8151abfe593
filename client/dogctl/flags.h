// A small command-line flag parser for dogctl subcommands: "--name value", "--name=value",
// boolean "--name", positional arguments, "--help". Errors name the flag and the expected value.
#ifndef DOG_CLIENT_DOGCTL_FLAGS_H_
#define DOG_CLIENT_DOGCTL_FLAGS_H_

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace dog::dogctl {

// Exit status of dogctl for usage errors (bad or missing flags).
inline constexpr int kExitUsage = 2;

class FlagParser {
 public:
  // `command` is the full command name ("dogctl replay"); `summary` one line of what it does.
  FlagParser(std::string command, std::string summary);

  // Registers flags. The pointers must outlive Parse(); their current values are the defaults
  // shown in Usage(). `value_name` is the placeholder in Usage ("ADDR", "N").
  void AddString(std::string name, std::string value_name, std::string help, std::string* out);
  void AddInt(std::string name, std::string value_name, std::string help, int64_t* out,
              int64_t min_value, int64_t max_value);
  void AddDouble(std::string name, std::string value_name, std::string help, double* out,
                 double min_value, double max_value);
  // One of `choices`.
  void AddChoice(std::string name, std::vector<std::string> choices, std::string help,
                 std::string* out);
  // A flag without value; present -> true.
  void AddBool(std::string name, std::string help, bool* out);
  // Positional arguments, in order; required ones must come before optional ones.
  void AddPositional(std::string name, std::string help, std::string* out, bool required = true);
  // A flag that must be given (checked by Parse unless --help was requested).
  void Require(const std::string& name);

  // Parses `args` (without the program and subcommand names). INVALID_ARGUMENT naming the flag
  // for unknown flags, missing values, unparsable or out-of-range numbers, bad choices, missing
  // required flags or positionals, and extra positionals. "--help"/"-h" stops parsing and sets
  // help_requested() (Parse then returns OK).
  absl::Status Parse(std::span<const std::string> args);
  bool help_requested() const { return help_requested_; }
  // Whether the flag appeared on the command line.
  bool IsSet(const std::string& name) const;

  // Multi-line help text: usage line, summary, positionals and flags with defaults.
  std::string Usage() const;
  const std::string& command() const { return command_; }

 private:
  enum class Kind { kString, kInt, kDouble, kChoice, kBool };
  struct Flag {
    std::string name;
    Kind kind = Kind::kString;
    std::string value_name;
    std::string help;
    void* out = nullptr;
    int64_t min_int = 0, max_int = 0;
    double min_double = 0, max_double = 0;
    std::vector<std::string> choices;
    std::string default_text;
    bool required = false;
    bool set = false;
  };
  struct Positional {
    std::string name;
    std::string help;
    std::string* out;
    bool required;
  };

  Flag& NewFlag(std::string name, Kind kind, std::string help, void* out);
  Flag* Find(const std::string& name);
  const Flag* Find(const std::string& name) const;
  absl::Status Assign(Flag& flag, const std::string& value);

  std::string command_;
  std::string summary_;
  std::vector<Flag> flags_;
  std::vector<Positional> positionals_;
  bool help_requested_ = false;
};

// Prints "<command>: error: <message>" and a hint to use --help on stderr; returns kExitUsage.
int ReportUsageError(const FlagParser& parser, const absl::Status& status);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_FLAGS_H_
