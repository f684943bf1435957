// LabelFromAnyPose (labeling.h): a beam search over the segments' rigid marker clusters.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "server/biomech/euler_zyx.h"
#include "server/biomech/labeling.h"

namespace myolive::biomech {

namespace {

constexpr size_t kMaxHypotheses = 4096;  // per segment, before the beam keeps its best

struct Hypothesis {
  std::vector<int> point_of_marker;  // −1: missing
  std::vector<char> used;            // per point
  std::vector<Eigen::Matrix3d> R;    // per body, world
  std::vector<Eigen::Vector3d> p;    // per body origin (its joint centre), world
  double cost = 0, sse = 0, worst_turn = 0;  // worst_turn: the largest turn cost (in tolerance² units)
  int matched = 0;
};

// Rigid fit of body-frame points a onto world points b (≥ 3, not collinear): R, t and the sum
// of squared residuals.
double RigidFit(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  double s = 1;
  FitSimilarity(a, b, false, 1, 1, &s, R, t);
  return (((*R) * a).colwise() + *t - b).squaredNorm();
}

// Signed angle about unit axis a taking u to v (both projected onto the plane normal to a).
double AngleAbout(const Eigen::Vector3d& a, Eigen::Vector3d u, Eigen::Vector3d v) {
  u -= a * a.dot(u), v -= a * a.dot(v);
  return std::atan2(a.dot(u.cross(v)), u.dot(v));
}

// Each segment's long axis (body frame, unit; zero if it has neither children nor markers):
// towards its first child's joint, else towards its markers' centre.
std::vector<Eigen::Vector3d> LongAxes(const Model& m) {
  const int nb = m.num_bodies();
  std::vector<Eigen::Vector3d> axis(nb, Eigen::Vector3d::Zero());
  for (int b = nb - 1; b >= 0; --b)
    if (m.bodies[b].parent >= 0) axis[m.bodies[b].parent] = m.bodies[b].p_PJ;  // the first child last
  for (int b = 0; b < nb; ++b) {
    if (axis[b].isZero())
      for (const Marker& k : m.markers)
        if (k.body == b) axis[b] += k.p_BM;
    if (axis[b].norm() > 1e-6) axis[b].normalize();
  }
  return axis;
}

// The coordinates that give the bodies' orientations R (world) and the root's position.
Eigen::VectorXd PoseOf(const Model& m, const std::vector<Eigen::Matrix3d>& R, const Eigen::Vector3d& root) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(m.num_dofs);
  for (int b = 0; b < m.num_bodies(); ++b) {
    const Body& B = m.bodies[b];
    double* q = z.data() + B.first_dof;
    const Eigen::Matrix3d R_PB = B.parent < 0 ? R[b] : Eigen::Matrix3d(R[B.parent].transpose() * R[b]);
    switch (B.joint) {
      case JointType::kFree:
        z.segment<3>(B.first_dof) = root;
        z.segment<3>(B.first_dof + 3) = EulerZYXAngles(R[b]);
        break;
      case JointType::kSpherical:
        z.segment<3>(B.first_dof) = EulerZYXAngles(R[b]);
        break;
      case JointType::kRevolute:
        q[0] = AngleAbout(B.axis[0], B.axis[0].unitOrthogonal(), R_PB * B.axis[0].unitOrthogonal());
        break;
      case JointType::kUniversal: {
        // R_PB = Rot(a0, q0) Rot(a1, q1): Rot(a0, q0) takes a1 to R_PB a1.
        q[0] = AngleAbout(B.axis[0], B.axis[1], R_PB * B.axis[1]);
        const Eigen::Matrix3d R1 = Eigen::AngleAxisd(q[0], B.axis[0]).toRotationMatrix().transpose() * R_PB;
        q[1] = AngleAbout(B.axis[1], B.axis[1].unitOrthogonal(), R1 * B.axis[1].unitOrthogonal());
        break;
      }
    }
  }
  return z;
}

}  // namespace

std::string TwinMarkers(const Model& m, double tolerance) {
  const std::vector<Eigen::Vector3d> axis = LongAxes(m);
  for (int i = 0; i < m.num_markers(); ++i)
    for (int j = i + 1; j < m.num_markers(); ++j) {
      const Marker &a = m.markers[i], &b = m.markers[j];
      if (a.body != b.body || m.bodies[a.body].parent < 0) continue;
      // Mirror images across the bone: as far along its axis and from it.
      const Eigen::Vector3d& u = axis[a.body];
      const double along = std::abs(u.dot(a.p_BM) - u.dot(b.p_BM));
      const double off = std::abs((a.p_BM - u * u.dot(a.p_BM)).norm() - (b.p_BM - u * u.dot(b.p_BM)).norm());
      if (along < tolerance && off < tolerance) return a.name + " and " + b.name;
    }
  return "";
}

InitialLabeling LabelFromAnyPose(const Model& m, const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                 const AnyPoseLabelingOptions& o) {
  InitialLabeling out;
  const int nm = m.num_markers(), nb = m.num_bodies();
  std::vector<int> finite;  // the usable points
  for (int j = 0; j < points.cols() && static_cast<int>(finite.size()) < kMaxPoints; ++j)
    if (points.col(j).allFinite()) finite.push_back(j);
  const int np = static_cast<int>(finite.size());
  out.point_of_marker.assign(nm, -1);
  if (nm == 0 || np < 3 || !TwinMarkers(m, o.tolerance).empty()) return out;
  std::vector<std::vector<int>> markers_of(nb);
  for (int i = 0; i < nm; ++i) markers_of[m.markers[i].body].push_back(i);
  const std::vector<Eigen::Vector3d> axis = LongAxes(m);
  // A segment turned from its parent (the reference pose's relation): the cost grows with the
  // turn, faster about its long axis — a cluster of a joint centre and two markers as far from
  // it (a heel and a toe) fits as well turned 180°.
  auto turn_cost = [&](int b, const Eigen::Matrix3d& R_P, const Eigen::Matrix3d& R_B) {
    if (axis[b].isZero()) return 0.0;
    const Eigen::Quaterniond q(R_P.transpose() * R_B);
    const double psi = 2 * std::atan2(q.vec().dot(axis[b]), q.w());
    const double r = std::remainder(psi, 2 * M_PI) / o.max_twist;
    const double turn = Eigen::AngleAxisd(q).angle() / o.max_turn;  // any turn, milder
    return (r * r + turn * turn) * o.tolerance * o.tolerance;
  };
  // A wand marker's place on its segment is the least certain (calibrated from the static, if it
  // saw it): its distances get the wider tolerance, its fit residual weighs less.
  auto tol_of = [&](int i) { return m.markers[i].placement_free ? o.wand_tolerance : o.tolerance; };
  const double miss = o.tolerance * o.tolerance;  // a missing marker costs a match at the tolerance
  auto X = [&](int j) -> Eigen::Vector3d { return points.col(finite[j]); };

  Hypothesis start;
  start.point_of_marker.assign(nm, -1);
  start.used.assign(np, 0);
  start.R.assign(nb, Eigen::Matrix3d::Identity());
  start.p.assign(nb, Eigen::Vector3d::Zero());
  std::vector<Hypothesis> beam{start}, next;
  for (int b = 0; b < nb; ++b) {
    const Body& B = m.bodies[b];
    const std::vector<int>& mk = markers_of[b];
    const bool root = B.parent < 0;
    next.clear();
    for (const Hypothesis& h : beam) {
      // The joint centre (the body's origin) from the parent's pose; the root has none.
      const Eigen::Vector3d J = root ? Eigen::Vector3d::Zero() : Eigen::Vector3d(h.p[B.parent] + h.R[B.parent] * B.p_PJ);
      const Eigen::Matrix3d R_guess = root ? Eigen::Matrix3d::Identity() : h.R[B.parent];
      if (mk.empty()) {  // placed as in the reference pose relative to its parent
        Hypothesis c = h;
        c.R[b] = R_guess, c.p[b] = J;
        next.push_back(std::move(c));
        continue;
      }
      std::vector<int> chosen(mk.size(), -1);
      // Every assignment of the body's markers to unused points (or missing) whose distances to
      // the joint centre and to one another agree with the model's.
      std::function<void(size_t)> assign = [&](size_t k) {
        if (next.size() >= kMaxHypotheses) return;  // a cloud of look-alikes: enough to choose from
        if (k == mk.size()) {
          int found = 0;
          for (int c : chosen) found += c >= 0;
          if (root && found < 3) return;
          Hypothesis c = h;
          c.p[b] = J, c.R[b] = R_guess;
          const int n = found + (root ? 0 : 1);
          if (n >= 3) {
            Eigen::Matrix3Xd a(3, n), w(3, n);
            int col = 0;
            if (!root) a.col(col) = Eigen::Vector3d::Zero(), w.col(col) = J, ++col;
            for (size_t i = 0; i < mk.size(); ++i)
              if (chosen[i] >= 0) a.col(col) = m.markers[mk[i]].p_BM, w.col(col) = X(chosen[i]), ++col;
            Eigen::Vector3d t;
            RigidFit(a, w, &c.R[b], &t);
            double sse = 0;  // weighted by the tolerances
            col = root ? 0 : 1;
            for (size_t i = 0; i < mk.size(); ++i)
              if (chosen[i] >= 0) {
                const double r = o.tolerance / tol_of(mk[i]);
                sse += r * r * (c.R[b] * a.col(col) + t - w.col(col)).squaredNorm(), ++col;
              }
            if (root) {
              if (c.R[b](2, 2) < std::cos(o.max_tilt)) return;  // upside down
              c.p[b] = t;
            } else {
              c.p[b] = J;  // the fit's origin moves within the artefacts; the chain stays joined
            }
            c.sse += sse, c.cost += sse;
          } else if (n == 2) {  // the joint centre and one marker: the least turn from the guess
            for (size_t i = 0; i < mk.size(); ++i) {
              if (chosen[i] < 0) continue;
              c.R[b] = Eigen::Quaterniond::FromTwoVectors(R_guess * m.markers[mk[i]].p_BM, X(chosen[i]) - J)
                           .toRotationMatrix() * R_guess;
            }
          }
          if (!root) {
            const double turn = turn_cost(b, h.R[B.parent], c.R[b]);
            c.cost += turn, c.worst_turn = std::max(c.worst_turn, turn / miss);
          }
          for (size_t i = 0; i < mk.size(); ++i) {
            if (chosen[i] < 0) {
              c.cost += miss;
              continue;
            }
            c.point_of_marker[mk[i]] = finite[chosen[i]];
            c.used[chosen[i]] = 1;
            ++c.matched;
          }
          next.push_back(std::move(c));
          return;
        }
        chosen[k] = -1;
        assign(k + 1);  // missing
        const Eigen::Vector3d& pk = m.markers[mk[k]].p_BM;
        for (int j = 0; j < np; ++j) {
          if (h.used[j]) continue;
          bool ok = root || std::abs((X(j) - J).norm() - pk.norm()) < tol_of(mk[k]);
          for (size_t i = 0; ok && i < k; ++i)
            ok = chosen[i] != j &&
                 (chosen[i] < 0 || std::abs((X(j) - X(chosen[i])).norm() - (pk - m.markers[mk[i]].p_BM).norm()) <
                                       std::max(tol_of(mk[k]), tol_of(mk[i])));
          if (!ok) continue;
          chosen[k] = j;
          assign(k + 1);
        }
        chosen[k] = -1;
      };
      assign(0);
    }
    if (next.empty()) return out;  // the root's cluster is nowhere
    const size_t keep = std::min<size_t>(next.size(), static_cast<size_t>(o.beam));
    std::partial_sort(next.begin(), next.begin() + keep, next.end(),
                      [](const Hypothesis& a, const Hypothesis& b) { return a.cost < b.cost; });
    next.resize(keep);
    beam.swap(next);
  }
  const Hypothesis& best = beam.front();
  out.point_of_marker = best.point_of_marker;
  out.matched = best.matched;
  out.rms = best.matched ? std::sqrt(best.sse / best.matched) : INFINITY;
  out.z = PoseOf(m, best.R, best.p[0]);
  const Eigen::Matrix3d& R0 = best.R[0];
  out.yaw = std::atan2(R0(1, 0), R0(0, 0));
  out.translation = best.p[0];
  // And no segment turned beyond its prior's scale (a cloud of look-alikes assembles a body whose
  // segments point anywhere).
  out.ok = out.matched >= o.min_matched * nm && out.rms <= o.max_rms && best.worst_turn <= 1;
  return out;
}

}  // namespace myolive::biomech
