#include "server/biomech/butterworth.h"

#include <cmath>

namespace myolive::biomech {

Biquad ButterworthLowPass(double fc, double fs) {
  const double K = std::tan(M_PI * fc / fs);
  const double n = 1.0 / (1.0 + std::sqrt(2.0) * K + K * K);
  Biquad f;
  f.b0 = K * K * n;
  f.b1 = 2 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2 * (K * K - 1) * n;
  f.a2 = (1 - std::sqrt(2.0) * K + K * K) * n;
  return f;
}

namespace {
template <class Column>
void Run(const Biquad& f, Column&& x, int begin, int end, int step) {
  // Direct form I, state initialised to the steady state of the first sample.
  double x1 = x[begin], x2 = x[begin], y1 = x[begin], y2 = x[begin];
  for (int i = begin; i != end; i += step) {
    const double y = f.b0 * x[i] + f.b1 * x1 + f.b2 * x2 - f.a1 * y1 - f.a2 * y2;
    x2 = x1, x1 = x[i], y2 = y1, y1 = y;
    x[i] = y;
  }
}
}  // namespace

void FilterForward(const Biquad& f, Eigen::Ref<Eigen::MatrixXd> x) {
  const int n = static_cast<int>(x.rows());
  if (n == 0) return;
  for (int c = 0; c < x.cols(); ++c) Run(f, x.col(c), 0, n, 1);
}

void FilterForwardBackward(const Biquad& f, Eigen::Ref<Eigen::MatrixXd> x) {
  const int n = static_cast<int>(x.rows());
  if (n == 0) return;
  for (int c = 0; c < x.cols(); ++c) {
    Run(f, x.col(c), 0, n, 1);
    Run(f, x.col(c), n - 1, -1, -1);
  }
}

}  // namespace myolive::biomech
