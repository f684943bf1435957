// Second-order Butterworth low-pass filter (bilinear transform), causal and zero-phase
// (forward–backward, as in the 2023 paper's offline reference, §3.2).
#pragma once

#include <Eigen/Core>

namespace myolive::biomech {

struct Biquad {
  double b0, b1, b2, a1, a2;
};
Biquad ButterworthLowPass(double cutoff_hz, double sample_hz);

// Filters each column of x in place: forward only (causal), with the filter state started at
// the first sample (no start-up transient for a constant signal).
void FilterForward(const Biquad& f, Eigen::Ref<Eigen::MatrixXd> x);
// Forward then backward: zero phase, effective cutoff (√2 − 1)^¼ · f_c (Eq. 25).
void FilterForwardBackward(const Biquad& f, Eigen::Ref<Eigen::MatrixXd> x);

}  // namespace myolive::biomech
