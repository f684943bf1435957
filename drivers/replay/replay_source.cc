#include "drivers/replay/replay_source.h"

#include "drivers/replay/forces_file.h"

#include <algorithm>
#include <filesystem>
#include <thread>

namespace myolive::replay {

ReplaySource::ReplaySource(std::string name, files::MarkerTable markers,
                           std::vector<std::vector<biomech::PlateSample>> samples,
                           ReplayOptions options)
    : name_(std::move(name)), markers_(std::move(markers)), samples_(std::move(samples)),
      options_(options), rng_(options.seed), order_(markers_.num_markers()) {
  if (markers_.num_frames() == 0) throw files::FormatError(name_ + ": no frames to replay");
}

bool ReplaySource::Next(pipeline::SourceFrame* f) {
  if (stop_) return false;
  if (next_ == static_cast<size_t>(markers_.num_frames())) {
    if (!options_.loop) return false;
    next_ = 0;
    ++loops_;
  }
  if (frames_ == 0) start_ = std::chrono::steady_clock::now();
  const double span = markers_.num_frames() / markers_.rate;
  const double t = loops_ * span + next_ / markers_.rate;
  if (options_.speed > 0) {
    const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(t / options_.speed));
    while (!stop_ && std::chrono::steady_clock::now() < due)
      std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
    if (stop_) return false;
  }
  const int fr = static_cast<int>(next_++);
  f->time = markers_.time[fr] + loops_ * span;
  f->arrival = std::chrono::steady_clock::now();
  for (size_t c = 0; c < order_.size(); ++c) order_[c] = static_cast<int>(c);
  std::shuffle(order_.begin(), order_.end(), rng_);
  int n = 0;
  for (int c : order_) n += markers_.xyz.row(fr).segment<3>(3 * c).allFinite();
  f->points.resize(3, n);
  int k = 0;
  for (int c : order_) {
    const Eigen::Vector3d p = markers_.xyz.row(fr).segment<3>(3 * c).transpose();
    if (p.allFinite()) f->points.col(k++) = p;
  }
  f->plates = samples_.empty() ? std::vector<biomech::PlateSample>() : samples_[fr];
  ++frames_;
  return true;
}

pipeline::SourceStatus ReplaySource::status() const {
  pipeline::SourceStatus s;
  s.frames = frames_;
  s.rate = markers_.rate * options_.speed;
  return s;
}

std::unique_ptr<ReplaySource> OpenReplay(const std::string& path, ReplayOptions options,
                                         biomech::Model* model, const std::string& forces) {
  const std::string ext = files::LowerExtension(path);
  const std::string name = "replay " + std::filesystem::path(path).filename().string();
  if (ext == ".trc") {
    files::MarkerTable markers = files::ReadTrcFile(path);
    std::vector<std::vector<biomech::PlateSample>> samples;
    if (!forces.empty()) {
      const PlateForces plates = PlateForcesFromStorage(*model, files::ReadStorageFile(forces));
      samples.resize(markers.num_frames());
      for (int f = 0; f < markers.num_frames(); ++f) plates.At(markers.time[f], &samples[f]);
    }
    return std::make_unique<ReplaySource>(name, std::move(markers), std::move(samples), options);
  }
  if (!forces.empty()) throw files::FormatError(forces + ": a C3D replay takes its plates from the C3D");
  if (ext != ".c3d") throw files::FormatError(path + ": a replay reads .trc or .c3d");
  C3dTrial t = ToTrial(files::ReadC3dFile(path));
  if (!t.plates.empty()) model->force_plates = t.plates;
  else t.samples.clear();
  return std::make_unique<ReplaySource>(name, CameraPoints(t.markers, *model), std::move(t.samples), options);
}

}  // namespace myolive::replay
