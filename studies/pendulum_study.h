// The 2025 paper's double-pendulum benchmark (§3): the sensors of Table 1 on the closed-form
// motion, the EKF-D (server/biomech/ekf_d.h on PendulumPlant) and the EKF-K with inverse
// dynamics run over them, and the knee torque's error and delay against the truth.
//
// Sensors: the four markers in the x–z plane with the skin artefact (SkinArtefact: Gaussian,
// second-order Butterworth at 1 Hz run forward and backward, scaled to σ_m per coordinate over
// the record) plus camera noise σ_c, the plate's F2x, F2y, τ2 with σ_r. Filters start from the
// true positions and velocities at t = 0, the unknown efforts (τ1; the EKF-K's accelerations)
// at zero; errors are taken from t = 0.5 s (the paper leaves out "the initial frames").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "drivers/virtual_lab/pendulum.h"
#include "server/biomech/ekf_d.h"

namespace myolive::vlab {

struct PendulumNoise {  // Table 1
  double camera = 0.02e-3, skin = 10e-3, skin_cutoff = 1, plate = 0.3;
  bool skin_zero_phase = true;  // the artefact's filter run forward and backward, or causal
};

struct PendulumSensors {
  PendulumParams params;
  double rate = 100;
  std::vector<double> time;
  Eigen::MatrixXd markers;  // 8 × frames: (x, up) of M1…M4
  Eigen::MatrixXd plates;   // 3 × frames: F2x, F2y, τ2
};

// `noise` false: exact sensors.
PendulumSensors MakePendulumSensors(const PendulumParams& p, double rate, double duration,
                                    bool noise, const PendulumNoise& n, uint64_t seed);

struct PendulumEstimate {
  std::vector<double> tau1;  // per frame
  std::vector<Eigen::Vector4d> z;
  bool diverged = false;     // non-finite or runaway state, or a failed correction
  double cpu_seconds = 0;    // the filter alone
};

// `lag` > 0: τ1 from a fixed-lag smoother over that many frames (biomech::FixedLagSmoother; the
// last `lag` frames keep the filter's), the estimate a live stream would give `lag` frames late.
PendulumEstimate RunPendulumEkfD(const PendulumSensors& s, const biomech::EkfDOptions& o, int lag = 0);
// EKF-K (third order, σ_a per step, markers σ_s) then τ1 by inverse dynamics of the lower
// segment with the measured plate (the θ2 row of M z̈ − Q₀ = Bᵀ T).
PendulumEstimate RunPendulumEkfK(const PendulumSensors& s, double sigma_a, double sigma_s);

// RMS of τ̂1(t) − τ1(t − delay) over t ≥ from, in % of the weight (m1 + m2) g.
double TorqueRmsPercent(const PendulumSensors& s, const PendulumEstimate& e, double delay,
                        double from = 0.5);
// A run that diverged or whose positions left the truth by more than `tolerance` (m or rad)
// after `from`: it lost track.
bool LostTrack(const PendulumSensors& s, const PendulumEstimate& e, double tolerance = 0.5,
               double from = 0.5);
// The delay that minimises that RMS, in [−0.05, 0.1] s (golden-section search to 0.01 ms); NaN
// for a run that diverged.
double TorqueDelay(const PendulumSensors& s, const PendulumEstimate& e, double from = 0.5);

// Table 2's EKF-D options (σ_t = 2 kN per effort, σ_s = 10 mm, σ_p = 0.3) at the given rate.
biomech::EkfDOptions PaperEkfDOptions(double rate);

}  // namespace myolive::vlab
