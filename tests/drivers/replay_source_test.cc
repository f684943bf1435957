// The replay source: a virtual-lab take (TRC + MOT) played as if live — paced, shuffled, labels
// dropped, plates with every frame, looping.
#include "drivers/replay/replay_source.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "drivers/replay/forces_file.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/models/model_loader.h"

namespace myolive::replay {
namespace {

TEST(ReplaySource, PlaysATrcWithItsPlatesPacedShuffledAndLooping) {
  biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  vlab::SynthOptions o;
  o.motion = "gait";
  o.duration = 0.5;
  o.seed = 3;
  const vlab::Take take = vlab::GenerateTake(model, o);
  const std::string dir = std::filesystem::temp_directory_path() / "myolive_replay_test";
  std::filesystem::create_directories(dir);
  files::WriteTrcFile(dir + "/m.trc", take.markers);
  std::vector<std::vector<biomech::PlateSample>> truth;
  for (int f = 0; f < take.num_frames(); ++f) truth.push_back(vlab::PlateSamples(take.plates, f));
  files::WriteStorageFile(dir + "/f.mot", PlateForcesToStorage(model, take.time, truth));
  ReplayOptions ro;
  ro.speed = 5;
  ro.loop = true;
  auto src = OpenReplay(dir + "/m.trc", ro, &model, dir + "/f.mot");
  const auto start = std::chrono::steady_clock::now();
  pipeline::SourceFrame f;
  const int n = take.num_frames();
  for (int i = 0; i < 2 * n; ++i) {
    ASSERT_TRUE(src->Next(&f));
    const int fr = i % n;
    EXPECT_NEAR(f.time, take.time[fr] + (i / n) * n / take.markers.rate, 1e-9);
    // The same points in another order.
    int visible = 0;
    for (int m = 0; m < take.markers.num_markers(); ++m) visible += take.markers.xyz.row(fr).segment<3>(3 * m).allFinite();
    ASSERT_EQ(f.points.cols(), visible);
    ASSERT_EQ(f.plates.size(), model.force_plates.size());
    EXPECT_LT((f.plates[0].f_W - truth[fr][0].f_W).norm(), 1e-3);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(elapsed, 0.9 * (2 * n - 1) / take.markers.rate / 5);  // paced at 5× the recorded rate
  EXPECT_EQ(src->status().frames, static_cast<uint64_t>(2 * n));
  src->Stop();
  EXPECT_FALSE(src->Next(&f));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace myolive::replay
