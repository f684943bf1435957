#include "server/biomech/model.h"

#include <Eigen/LU>
#include <algorithm>
#include <stdexcept>

namespace myolive::biomech {

namespace {
template <class I, class V>
I FindByName(const V& items, const std::string& name) {
  for (int i = 0; i < static_cast<int>(items.size()); ++i)
    if (items[i].name == name) return I(i);
  return I();
}
}  // namespace

BodyIndex Model::FindBody(const std::string& n) const { return FindByName<BodyIndex>(bodies, n); }
MarkerIndex Model::FindMarker(const std::string& n) const {
  return FindByName<MarkerIndex>(markers, n);
}
DofIndex Model::FindDof(const std::string& n) const {
  for (int i = 0; i < num_dofs; ++i)
    if (dof_names[i] == n) return DofIndex(i);
  return DofIndex();
}

double ScaleValue(const ScaleAxis& a, const Eigen::VectorXd& k) {
  if (a.count == 0) return 1.0;
  double s = 0;
  for (int i = 0; i < a.count; ++i) s += k[a.factor[i]];
  return s / a.count;
}

Eigen::Vector3d BodyScale(const Body& b, const Eigen::VectorXd& k) {
  return {ScaleValue(b.scale[0], k), ScaleValue(b.scale[1], k), ScaleValue(b.scale[2], k)};
}

FootContact FootContactPoints(const Model& model, int foot) {
  const Eigen::Vector3d scale = BodyScale(model.bodies[foot], model.k);
  FootContact c;
  c.heel = {-0.05 * scale.x(), 0, -kSoleDepth * scale.z()};
  c.ball = {0.1 * scale.x(), 0, -kSoleDepth * scale.z()};
  for (int b = foot + 1; b < model.num_bodies(); ++b)
    if (model.bodies[b].parent == foot) c.ball = model.bodies[b].p_PJ;
  return c;
}

void ApplyScaleFactors(const Eigen::VectorXd& k, Model* model) {
  model->k = k;
  for (Body& b : model->bodies) {
    const Eigen::Vector3d s_P =
        b.parent < 0 ? Eigen::Vector3d::Ones() : BodyScale(model->bodies[b.parent], k);
    b.p_PJ = s_P.cwiseProduct(b.p_PJ_ref);
  }
  for (Marker& m : model->markers)
    m.p_BM = BodyScale(model->bodies[m.body], k).cwiseProduct(m.p_BM_ref);
  for (MusclePoint& p : model->muscle_points) {
    p.scale = BodyScale(model->bodies[p.body], k);
    p.p_B = p.scale.cwiseProduct(p.p_B_ref);
  }
}

double CubicSpline::Value(double at) const {
  if (at <= x.front()) return a.front() + b.front() * (at - x.front());
  if (at >= x.back()) return a.back() + b.back() * (at - x.back());
  const size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), at) - x.begin()) - 1;
  const double t = at - x[i];
  return a[i] + t * (b[i] + t * (c[i] + t * d[i]));
}

double CubicSpline::Derivative(double at) const {
  if (at <= x.front()) return b.front();
  if (at >= x.back()) return b.back();
  const size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), at) - x.begin()) - 1;
  const double t = at - x[i];
  return b[i] + t * (2 * c[i] + 3 * t * d[i]);
}

CubicSpline MakeCubicSpline(const std::vector<double>& x, const std::vector<double>& y) {
  const int n = static_cast<int>(x.size());
  if (n < 1 || y.size() != x.size())
    throw std::invalid_argument("a spline needs as many values as knots, at least one");
  for (int i = 0; i + 1 < n; ++i)
    if (!(x[i + 1] > x[i])) throw std::invalid_argument("spline knots must increase strictly");
  CubicSpline s;
  s.x = x;
  s.a = y;
  s.b.assign(n, 0.0), s.c.assign(n, 0.0), s.d.assign(n, 0.0);
  if (n == 1) return s;
  // Second derivatives M at the knots: C² interior conditions plus the end conditions on the
  // third derivative, (M1 − M0)/h0 = 6 f[x0..x3] and (M_{n−1} − M_{n−2})/h_{n−2} = 6 f[x_{n−4}..x_{n−1}]
  // (zero with three knots: a parabola; a line with two). Solved densely: knots are few and
  // this runs once, at model build.
  Eigen::VectorXd M = Eigen::VectorXd::Zero(n);
  std::vector<double> h(n - 1), delta(n - 1);
  for (int i = 0; i + 1 < n; ++i) h[i] = x[i + 1] - x[i], delta[i] = (y[i + 1] - y[i]) / h[i];
  if (n >= 3) {
    auto third_difference = [&](int i) {  // f[x_i .. x_i+3]
      const double d01 = delta[i], d12 = delta[i + 1], d23 = delta[i + 2];
      const double f012 = (d12 - d01) / (x[i + 2] - x[i]), f123 = (d23 - d12) / (x[i + 3] - x[i + 1]);
      return (f123 - f012) / (x[i + 3] - x[i]);
    };
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
    A(0, 0) = -1, A(0, 1) = 1;
    A(n - 1, n - 2) = -1, A(n - 1, n - 1) = 1;
    if (n >= 4) {
      r[0] = 6 * h[0] * third_difference(0);
      r[n - 1] = 6 * h[n - 2] * third_difference(n - 4);
    }
    for (int i = 1; i + 1 < n; ++i) {
      A(i, i - 1) = h[i - 1], A(i, i) = 2 * (h[i - 1] + h[i]), A(i, i + 1) = h[i];
      r[i] = 6 * (delta[i] - delta[i - 1]);
    }
    M = A.partialPivLu().solve(r);
  }
  for (int i = 0; i + 1 < n; ++i) {
    s.b[i] = delta[i] - h[i] * (2 * M[i] + M[i + 1]) / 6;
    s.c[i] = M[i] / 2;
    s.d[i] = (M[i + 1] - M[i]) / (6 * h[i]);
  }
  // The last knot: the slope of the last piece there, for the linear extrapolation beyond it.
  s.b[n - 1] = s.b[n - 2] + h[n - 2] * (2 * s.c[n - 2] + 3 * h[n - 2] * s.d[n - 2]);
  return s;
}

}  // namespace myolive::biomech
