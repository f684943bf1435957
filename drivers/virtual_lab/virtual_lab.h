// The virtual lab: a synthetic subject performing a prescribed motion in front of virtual
// cameras and force plates, with the noise of the 2025 paper (Table 1), and the truth.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/model.h"
#include "formats/opensim_files.h"

namespace myolive::vlab {

struct SynthOptions {
  std::string motion = "squat";
  double duration = 10;  // s
  double rate = 100;     // Hz
  uint64_t seed = 1;
  double mass = 70;    // kg
  double height = 0;   // m; 0: drawn from the seed (1.55–1.90 m)
  bool noise = true;   // false: noise-free markers and plates
  double camera_noise = 0.02e-3;  // σ, m (Table 1)
  double skin_noise = 10e-3;      // σ, m, low-pass filtered (Table 1)
  double skin_cutoff = 1.0;       // Hz
  double plate_noise = 0.3;       // σ, N and N·m
  double occlusion = 0;           // probability that a marker is hidden in a frame
  double occlusion_burst = 0;     // s with every marker hidden, once
  double occlusion_burst_at = -1; // start of the burst, s (default: the middle of the take)
  int ghosts = 0;                 // spurious points per frame
  bool unlabeled = false;         // shuffled unlabeled points (and labels.csv)
  // Wand and cluster markers (placement_free) placed off their nominal positions, as in a real
  // lab: each moved by a random vector of length up to this (m), drawn per take from the seed.
  double wand_offset = 0;
};

// Reference standing height of the default model (sole to vertex), m.
constexpr double kReferenceHeight = 1.65;

struct FootTruth {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // on the foot, world
  Eigen::Vector3d cop = Eigen::Vector3d::Zero();    // on the floor
  double free_moment = 0;                           // about z at the CoP
  int plate = -1;                                   // plate under the foot, −1 none
};

// A foot touching the ground (strike) or leaving it (off), at the motion's exact instant.
struct ContactEvent {
  int side = 0;  // model.feet order: 0 right
  bool strike = true;
  double time = 0;  // s
};

struct Take {
  biomech::Model model;  // the scaled subject
  double mass = 0, height = 0;
  std::vector<double> time;
  Eigen::MatrixXd z, zd, zdd, T;  // frames × n_z: truth
  std::vector<std::array<FootTruth, 2>> feet;
  // frames × (6 · plates): per plate force then moment about its origin, lab axes.
  Eigen::MatrixXd plates_true, plates;
  files::MarkerTable markers;                   // what the cameras saw
  std::vector<std::vector<std::string>> labels;  // unlabeled: true marker, "ghost" or ""
  std::vector<ContactEvent> events;             // the feet's contacts changing, in time order
  // frames × 3: the ground's velocity under the feet (a treadmill's belts; zero on the floor).
  Eigen::MatrixXd ground_velocity;
  int num_frames() const { return static_cast<int>(time.size()); }
};

// The truth of one instant: state, each foot's ground reaction and the efforts (the pelvis
// residual is zero but in free flight, where it is the numerical error of the motion).
struct FrameTruth {
  Eigen::VectorXd z, zd, zdd, T;
  std::array<FootTruth, 2> feet;
};
class Motion;
// Leaves kin with the poses and velocities and dyn->external with the feet's wrenches.
void CalcFrameTruth(const biomech::Model& model, const Motion& motion, double t,
                    biomech::KinematicsWorkspace* kin, biomech::DynamicsWorkspace* dyn,
                    FrameTruth* out);

// `reference` is the unscaled model with its protocol and plates. Throws std::invalid_argument
// on bad options.
Take GenerateTake(const biomech::Model& reference, const SynthOptions& options);

// Skin-motion artefact (2025 paper, Table 1): per column Gaussian noise low-pass filtered
// (second-order Butterworth, zero phase or, `zero_phase` false, causal) at `cutoff` and scaled
// to standard deviation `sigma` over the record.
Eigen::MatrixXd SkinArtefact(int n, int cols, double rate, double cutoff, double sigma,
                             std::mt19937_64& rng, bool zero_phase = true);

// The plates' samples of one frame of a take (noisy or true).
std::vector<biomech::PlateSample> PlateSamples(const Eigen::MatrixXd& plates, int frame);

}  // namespace myolive::vlab
