#include "client/dogctl/output_files.h"

#include <cmath>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace dog::dogctl {

absl::Status EnsureDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return absl::PermissionDeniedError(
        absl::StrCat("cannot create directory '", dir, "': ", ec.message()));
  }
  return absl::OkStatus();
}

std::string JoinPath(const std::string& dir, const std::string& name) {
  return (std::filesystem::path(dir) / name).string();
}

double ShortestDouble(float value) {
  double out = 0.0;
  if (!std::isfinite(value) || !absl::SimpleAtod(absl::StrCat(value), &out)) return value;
  return out;
}

SplitArgs SplitPositionals(std::span<const std::string> args,
                           std::span<const std::string_view> bool_flags) {
  SplitArgs split;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.size() > 1 && arg[0] == '-') {
      split.flags.push_back(arg);
      if (arg == "--help" || arg == "-h" || arg.find('=') != std::string::npos) continue;
      const std::string_view name = std::string_view(arg).substr(arg.starts_with("--") ? 2 : 1);
      bool is_bool = false;
      for (std::string_view b : bool_flags) is_bool = is_bool || b == name;
      if (!is_bool && i + 1 < args.size()) split.flags.push_back(args[++i]);
      continue;
    }
    split.positionals.push_back(arg);
  }
  return split;
}

std::string FileStem(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

absl::StatusOr<NpyStream> NpyStream::Create(const std::string& path, io::NpyDtype dtype,
                                            std::vector<int64_t> shape) {
  auto preamble = io::NpyPreamble(dtype, shape);
  if (!preamble.ok()) return preamble.status();
  uint64_t elements = 1;
  for (int64_t d : shape) elements *= static_cast<uint64_t>(d);
  auto file = io::AtomicFile::Create(path);
  if (!file.ok()) return file.status();
  if (absl::Status s = file->Write(*preamble); !s.ok()) return s;
  return NpyStream(*std::move(file), elements * io::NpyItemSize(dtype));
}

absl::Status NpyStream::Append(std::span<const std::byte> bytes) {
  if (written_ + bytes.size() > expected_bytes_) {
    return absl::InternalError(absl::StrCat(file_.path(), ": more data than the declared shape (",
                                            expected_bytes_, " bytes)"));
  }
  written_ += bytes.size();
  return file_.Write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

absl::Status NpyStream::Close() {
  if (written_ != expected_bytes_) {
    return absl::InternalError(
        absl::StrCat(file_.path(), ": ", written_, " of ", expected_bytes_, " data bytes written"));
  }
  return file_.Commit();
}

}  // namespace dog::dogctl
