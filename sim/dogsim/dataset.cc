#include "sim/dogsim/dataset.h"

#include <zlib.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/atomic_file.h"
#include "sim/dogsim/recording.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {
namespace {

std::string JsonEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += absl::StrFormat("\\u%04x", c);
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

absl::StatusOr<std::vector<DatasetEntry>> PlanDataset(const DatasetOptions& o) {
  std::vector<std::string> families = o.scenarios;
  const std::vector<ScenarioInfo> known = ScenarioFamilies();
  if (families.empty()) {
    for (const ScenarioInfo& f : known) families.push_back(f.name);
  }
  for (int n : {o.train_seeds, o.val_seeds, o.test_seeds}) {
    if (n < 0 || n > 999) {
      return absl::InvalidArgumentError(
          absl::StrCat("dataset seeds per split = ", n, "; expected 0..999"));
    }
  }
  std::vector<DatasetEntry> plan;
  const char* splits[] = {"train", "val", "test"};
  const int counts[] = {o.train_seeds, o.val_seeds, o.test_seeds};
  for (int s = 0; s < 3; ++s) {
    for (const std::string& fam : families) {
      int family_index = -1;
      for (size_t k = 0; k < known.size(); ++k) {
        if (known[k].name == fam) family_index = static_cast<int>(k);
      }
      if (family_index < 0) {
        return absl::InvalidArgumentError(absl::StrCat("dataset scenario '", fam, "' is unknown"));
      }
      for (int k = 0; k < counts[s]; ++k) {
        DatasetEntry e;
        e.split = splits[s];
        e.scenario = fam;
        e.seed = o.base_seed + 1'000'000ull * s + 1'000ull * family_index + k;
        e.file = absl::StrCat(e.split, "/", fam, "-s", e.seed, ".dogrec");
        plan.push_back(std::move(e));
      }
    }
  }
  return plan;
}

absl::StatusOr<uint32_t> FileCrc32(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  uLong crc = crc32(0L, Z_NULL, 0);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n > 0) crc = crc32(crc, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(n));
  }
  return static_cast<uint32_t>(crc);
}

absl::Status GenerateRecording(const SimulatorConfig& config, int frames, const std::string& path,
                               const std::function<void(int, int, double)>& progress,
                               PlaneDtype dtype) {
  absl::StatusOr<std::unique_ptr<Simulator>> sim = Simulator::Create(config);
  if (!sim.ok()) return sim.status();
  absl::StatusOr<SimRecordingWriter> writer = SimRecordingWriter::Create(
      path, config.scenario, config.seed, ConfigParameters(config), dtype);
  if (!writer.ok()) return writer.status();
  SimFrame frame = (*sim)->NewFrame();
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = 0; f < frames; ++f) {
    if (absl::Status s = (*sim)->Next(&frame); !s.ok()) return s;
    if (absl::Status s = writer->AppendFrame(frame.grid, frame.truth); !s.ok()) return s;
    if (progress) {
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress(f + 1, frames, (f + 1) / std::max(sec, 1e-9));
    }
  }
  return writer->Close();
}

absl::Status WriteDataset(const DatasetOptions& o,
                          const std::function<void(int, int, int, int)>& progress) {
  absl::StatusOr<std::vector<DatasetEntry>> plan = PlanDataset(o);
  if (!plan.ok()) return plan.status();
  std::error_code ec;
  for (const char* split : {"train", "val", "test"}) {
    std::filesystem::create_directories(std::filesystem::path(o.out_dir) / split, ec);
    if (ec) {
      return absl::InternalError(
          absl::StrCat("cannot create ", o.out_dir, "/", split, ": ", ec.message()));
    }
  }
  std::string recs;
  for (size_t i = 0; i < plan->size(); ++i) {
    const DatasetEntry& e = (*plan)[i];
    SimulatorConfig c = o.base;
    c.scenario = e.scenario;
    c.seed = e.seed;
    const std::string path = (std::filesystem::path(o.out_dir) / e.file).string();
    if (absl::Status s = GenerateRecording(
            c, o.frames, path,
            [&](int f, int n, double) {
              if (progress) progress(static_cast<int>(i), static_cast<int>(plan->size()), f, n);
            },
            o.dtype);
        !s.ok()) {
      return s;
    }
    absl::StatusOr<uint32_t> crc = FileCrc32(path);
    if (!crc.ok()) return crc.status();
    const auto bytes = std::filesystem::file_size(path, ec);
    absl::StrAppend(&recs, recs.empty() ? "" : ",\n",
                    absl::StrFormat("    {\"file\": \"%s\", \"split\": \"%s\", \"scenario\": "
                                    "\"%s\", \"seed\": %d, \"frames\": %d, \"bytes\": %d, "
                                    "\"crc32\": \"%08x\"}",
                                    JsonEscape(e.file), e.split, e.scenario, e.seed, o.frames,
                                    static_cast<uint64_t>(bytes), *crc));
  }
  // Parameters shared by every recording (scenario and seed vary per recording).
  std::string params;
  SimulatorConfig shown = o.base;
  for (const auto& [k, v] : ConfigParameters(shown)) {
    if (k == "scenario" || k == "seed") continue;
    absl::StrAppend(&params, params.empty() ? "" : ",\n",
                    absl::StrFormat("    \"%s\": \"%s\"", JsonEscape(k), JsonEscape(v)));
  }
  std::set<std::string> fams;
  for (const DatasetEntry& e : *plan) fams.insert(e.scenario);
  std::string fam_list;
  for (const std::string& f : fams)
    absl::StrAppend(&fam_list, fam_list.empty() ? "" : ", ", "\"", f, "\"");
  const std::string manifest = absl::StrFormat(
      "{\n  \"format\": \"dogsim-dataset\",\n  \"version\": %d,\n  \"producer\": \"%s\",\n"
      "  \"split_policy\": \"whole recordings per (scenario, seed); disjoint seeds per split\",\n"
      "  \"scenarios\": [%s],\n  \"frames_per_recording\": %d,\n  \"dtype\": \"%s\",\n  "
      "\"parameters\": {\n%s\n  },\n"
      "  \"recordings\": [\n%s\n  ]\n}\n",
      kDatasetFormatVersion, kProducer, fam_list, o.frames, DtypeName(o.dtype), params, recs);
  const std::string manifest_path = (std::filesystem::path(o.out_dir) / "manifest.json").string();
  // The manifest is written last and atomically (temp file + rename): its presence means the
  // dataset is complete, so an interrupted run must never leave a partial one.
  return io::WriteFileAtomic(manifest_path, manifest);
}

}  // namespace dog::sim
