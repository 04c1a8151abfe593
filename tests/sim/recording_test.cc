// Recordings are reproducible byte for byte; dataset splits never share a seed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include "core/io/record_log.h"
#include "dog/v1/ground_truth.pb.h"
#include "sim/dogsim/dataset.h"
#include "tests/sim/sim_test_worlds.h"

namespace dog::sim {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

SimulatorConfig TinyConfig(uint64_t seed) {
  SimulatorConfig c = testing::SmallConfig(96);
  c.scenario = "intersection";
  c.seed = seed;
  c.lidar = LidarParams{};
  c.lidar.beams = 720;
  c.filter.persistent_particles = 40'000;
  c.filter.newborn_particles = 4'000;
  c.scene_warmup_s = 3.0;
  c.filter_warmup_frames = 2;
  return c;
}

TEST(RecordingTest, SameSeedGivesByteIdenticalRecording) {
  const std::string dir = ::testing::TempDir();
  const std::string a = dir + "/sim_a.dogrec", b = dir + "/sim_b.dogrec",
                    other = dir + "/sim_c.dogrec";
  ASSERT_TRUE(GenerateRecording(TinyConfig(11), 4, a, nullptr).ok());
  SimulatorConfig threads1 = TinyConfig(11);
  threads1.threads = 1;
  ASSERT_TRUE(GenerateRecording(threads1, 4, b, nullptr).ok());
  ASSERT_TRUE(GenerateRecording(TinyConfig(12), 4, other, nullptr).ok());
  const std::string ba = ReadAll(a), bb = ReadAll(b), bc = ReadAll(other);
  ASSERT_GT(ba.size(), 1000u);
  EXPECT_TRUE(ba == bb) << "same seed, different bytes";
  EXPECT_FALSE(ba == bc) << "different seeds, same bytes";

  // Structure: header, then (grid, ground truth) per frame with matching frame indices.
  auto reader = io::RecordReader::Open(a);
  ASSERT_TRUE(reader.ok());
  std::vector<io::RecordType> types;
  uint64_t truth_frame = 0;
  while (true) {
    auto rec = reader->Next();
    ASSERT_TRUE(rec.ok()) << rec.status();
    if (!rec->has_value()) break;
    types.push_back((*rec)->type);
    if ((*rec)->type == io::RecordType::kGroundTruth) {
      v1::GroundTruth gt;
      ASSERT_TRUE(gt.ParseFromString((*rec)->payload));
      EXPECT_EQ(gt.frame_index(), truth_frame++);
      EXPECT_EQ(gt.cell_class().size(), 96u * 96u);
      EXPECT_EQ(gt.heading().data().size(), 96u * 96u * 4u);
    }
  }
  ASSERT_EQ(types.size(), 1u + 2u * 4u);
  EXPECT_EQ(types[0], io::RecordType::kHeader);
  for (size_t i = 1; i < types.size(); i += 2) {
    EXPECT_EQ(types[i], io::RecordType::kGrid);
    EXPECT_EQ(types[i + 1], io::RecordType::kGroundTruth);
  }
}

TEST(DatasetTest, SplitsNeverShareASeedAndCoverEveryFamily) {
  DatasetOptions o;
  o.train_seeds = 7;
  o.val_seeds = 2;
  o.test_seeds = 3;
  o.base_seed = 42;
  auto plan = PlanDataset(o);
  ASSERT_TRUE(plan.ok());
  std::map<std::string, std::set<uint64_t>> seeds;
  std::map<std::string, std::set<std::string>> families;
  std::set<std::string> files;
  for (const DatasetEntry& e : *plan) {
    seeds[e.split].insert(e.seed);
    families[e.split].insert(e.scenario);
    EXPECT_TRUE(files.insert(e.file).second) << "duplicate file " << e.file;
  }
  EXPECT_EQ(plan->size(), 5u * (7 + 2 + 3));
  for (const char* a : {"train", "val", "test"}) {
    EXPECT_EQ(families[a].size(), 5u) << a;
    for (const char* b : {"train", "val", "test"}) {
      if (std::string(a) == b) continue;
      for (uint64_t s : seeds[a]) EXPECT_EQ(seeds[b].count(s), 0u) << a << "/" << b << " " << s;
    }
  }
  o.scenarios = {"nowhere"};
  EXPECT_EQ(PlanDataset(o).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(DatasetTest, WritesManifestWithChecksums) {
  DatasetOptions o;
  o.out_dir = ::testing::TempDir() + "/sim_dataset";
  std::filesystem::remove_all(o.out_dir);
  o.scenarios = {"parking_lot"};
  o.train_seeds = 1;
  o.val_seeds = 1;
  o.test_seeds = 1;
  o.frames = 2;
  o.base = TinyConfig(0);
  ASSERT_TRUE(WriteDataset(o, nullptr).ok());
  const std::string manifest = ReadAll(o.out_dir + "/manifest.json");
  EXPECT_NE(manifest.find("\"version\": 1"), std::string::npos);
  auto plan = PlanDataset(o);
  ASSERT_TRUE(plan.ok());
  for (const DatasetEntry& e : *plan) {
    auto crc = FileCrc32(o.out_dir + "/" + e.file);
    ASSERT_TRUE(crc.ok()) << e.file;
    char hex[16];
    std::snprintf(hex, sizeof hex, "%08x", *crc);
    EXPECT_NE(manifest.find(hex), std::string::npos) << e.file;
    EXPECT_NE(manifest.find(e.file), std::string::npos);
  }
}

}  // namespace
}  // namespace dog::sim
