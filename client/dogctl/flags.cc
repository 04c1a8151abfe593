#include "client/dogctl/flags.h"

#include <cstdio>
#include <optional>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace dog::dogctl {

FlagParser::FlagParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {}

void FlagParser::AddString(std::string name, std::string value_name, std::string help,
                           std::string* out) {
  Flag& flag = NewFlag(std::move(name), Kind::kString, std::move(help), out);
  flag.value_name = std::move(value_name);
  flag.default_text = *out;
}

void FlagParser::AddInt(std::string name, std::string value_name, std::string help, int64_t* out,
                        int64_t min_value, int64_t max_value) {
  Flag& flag = NewFlag(std::move(name), Kind::kInt, std::move(help), out);
  flag.value_name = std::move(value_name);
  flag.min_int = min_value;
  flag.max_int = max_value;
  flag.default_text = absl::StrCat(*out);
}

void FlagParser::AddDouble(std::string name, std::string value_name, std::string help, double* out,
                           double min_value, double max_value) {
  Flag& flag = NewFlag(std::move(name), Kind::kDouble, std::move(help), out);
  flag.value_name = std::move(value_name);
  flag.min_double = min_value;
  flag.max_double = max_value;
  flag.default_text = absl::StrCat(*out);
}

void FlagParser::AddChoice(std::string name, std::vector<std::string> choices, std::string help,
                           std::string* out) {
  Flag& flag = NewFlag(std::move(name), Kind::kChoice, std::move(help), out);
  flag.value_name = absl::StrJoin(choices, "|");
  flag.choices = std::move(choices);
  flag.default_text = *out;
}

void FlagParser::AddBool(std::string name, std::string help, bool* out) {
  NewFlag(std::move(name), Kind::kBool, std::move(help), out);
}

FlagParser::Flag& FlagParser::NewFlag(std::string name, Kind kind, std::string help, void* out) {
  Flag& flag = flags_.emplace_back();
  flag.name = std::move(name);
  flag.kind = kind;
  flag.help = std::move(help);
  flag.out = out;
  return flag;
}

void FlagParser::AddPositional(std::string name, std::string help, std::string* out,
                               bool required) {
  positionals_.push_back(Positional{std::move(name), std::move(help), out, required});
}

void FlagParser::Require(const std::string& name) {
  if (Flag* flag = Find(name)) flag->required = true;
}

FlagParser::Flag* FlagParser::Find(const std::string& name) {
  for (Flag& flag : flags_) {
    if (flag.name == name) return &flag;
  }
  return nullptr;
}

const FlagParser::Flag* FlagParser::Find(const std::string& name) const {
  for (const Flag& flag : flags_) {
    if (flag.name == name) return &flag;
  }
  return nullptr;
}

bool FlagParser::IsSet(const std::string& name) const {
  const Flag* flag = Find(name);
  return flag != nullptr && flag->set;
}

absl::Status FlagParser::Assign(Flag& flag, const std::string& value) {
  const std::string label = absl::StrCat("--", flag.name);
  switch (flag.kind) {
    case Kind::kString:
      if (value.empty()) return absl::InvalidArgumentError(absl::StrCat(label, ": empty value"));
      *static_cast<std::string*>(flag.out) = value;
      break;
    case Kind::kInt: {
      int64_t parsed = 0;
      if (!absl::SimpleAtoi(value, &parsed)) {
        return absl::InvalidArgumentError(
            absl::StrCat(label, ": expected an integer, got '", value, "'"));
      }
      if (parsed < flag.min_int || parsed > flag.max_int) {
        return absl::InvalidArgumentError(absl::StrCat(
            label, ": expected a value in [", flag.min_int, ", ", flag.max_int, "], got ", parsed));
      }
      *static_cast<int64_t*>(flag.out) = parsed;
      break;
    }
    case Kind::kDouble: {
      double parsed = 0;
      if (!absl::SimpleAtod(value, &parsed)) {
        return absl::InvalidArgumentError(
            absl::StrCat(label, ": expected a number, got '", value, "'"));
      }
      if (!(parsed >= flag.min_double && parsed <= flag.max_double)) {
        return absl::InvalidArgumentError(absl::StrCat(label, ": expected a value in [",
                                                       flag.min_double, ", ", flag.max_double,
                                                       "], got ", value));
      }
      *static_cast<double*>(flag.out) = parsed;
      break;
    }
    case Kind::kChoice: {
      bool known = false;
      for (const std::string& choice : flag.choices) known = known || choice == value;
      if (!known) {
        return absl::InvalidArgumentError(absl::StrCat(
            label, ": expected one of ", absl::StrJoin(flag.choices, ", "), "; got '", value, "'"));
      }
      *static_cast<std::string*>(flag.out) = value;
      break;
    }
    case Kind::kBool:
      *static_cast<bool*>(flag.out) = true;
      break;
  }
  flag.set = true;
  return absl::OkStatus();
}

absl::Status FlagParser::Parse(std::span<const std::string> args) {
  std::size_t next_positional = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      help_requested_ = true;
      return absl::OkStatus();
    }
    if (arg.size() > 2 && arg.starts_with("--")) {
      std::string name = arg.substr(2);
      std::optional<std::string> inline_value;
      if (auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name.resize(eq);
      }
      Flag* flag = Find(name);
      if (flag == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name));
      }
      if (flag->kind == Kind::kBool) {
        if (inline_value.has_value()) {
          return absl::InvalidArgumentError(
              absl::StrCat("--", name, ": takes no value, got '", *inline_value, "'"));
        }
        if (absl::Status s = Assign(*flag, ""); !s.ok()) return s;
        continue;
      }
      if (!inline_value.has_value()) {
        if (i + 1 >= args.size()) {
          return absl::InvalidArgumentError(
              absl::StrCat("--", name, ": missing value (expected ", flag->value_name, ")"));
        }
        inline_value = args[++i];
      }
      if (absl::Status s = Assign(*flag, *inline_value); !s.ok()) return s;
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-' && arg != "-") {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag ", arg));
    }
    if (next_positional >= positionals_.size()) {
      return absl::InvalidArgumentError(absl::StrCat("unexpected argument '", arg, "'"));
    }
    *positionals_[next_positional++].out = arg;
  }
  for (std::size_t p = next_positional; p < positionals_.size(); ++p) {
    if (positionals_[p].required) {
      return absl::InvalidArgumentError(absl::StrCat("missing argument ", positionals_[p].name));
    }
  }
  for (const Flag& flag : flags_) {
    if (flag.required && !flag.set) {
      return absl::InvalidArgumentError(
          absl::StrCat("--", flag.name, ": required (expected ", flag.value_name, ")"));
    }
  }
  return absl::OkStatus();
}

std::string FlagParser::Usage() const {
  std::string usage = absl::StrCat("Usage: ", command_);
  for (const Positional& p : positionals_) {
    absl::StrAppend(&usage, p.required ? " " : " [", p.name, p.required ? "" : "]");
  }
  absl::StrAppend(&usage, " [flags]\n\n", summary_, "\n");
  if (!positionals_.empty()) {
    absl::StrAppend(&usage, "\nArguments:\n");
    for (const Positional& p : positionals_) {
      absl::StrAppend(&usage, "  ", p.name, "\n      ", p.help, "\n");
    }
  }
  absl::StrAppend(&usage, "\nFlags:\n");
  for (const Flag& flag : flags_) {
    absl::StrAppend(&usage, "  --", flag.name);
    if (flag.kind != Kind::kBool) absl::StrAppend(&usage, " ", flag.value_name);
    absl::StrAppend(&usage, "\n      ", flag.help);
    if (flag.required) {
      absl::StrAppend(&usage, " (required)");
    } else if (flag.kind != Kind::kBool && !flag.default_text.empty()) {
      absl::StrAppend(&usage, " (default: ", flag.default_text, ")");
    }
    absl::StrAppend(&usage, "\n");
  }
  absl::StrAppend(&usage, "  --help\n      Show this help and exit.\n");
  return usage;
}

int ReportUsageError(const FlagParser& parser, const absl::Status& status) {
  std::fprintf(stderr, "%s: error: %s\nRun '%s --help' for usage.\n", parser.command().c_str(),
               std::string(status.message()).c_str(), parser.command().c_str());
  return kExitUsage;
}

}  // namespace dog::dogctl
