#include "server/biomech/muscles.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

namespace myolive::biomech {

MuscleWorkspace::MuscleWorkspace(const Model& model)
    : p_W(Eigen::Matrix3Xd::Zero(3, model.muscle_points.size())),
      dp_W(Eigen::Matrix3Xd::Zero(3, model.muscle_points.size())),
      active(model.muscle_points.size(), 1),
      length(Eigen::VectorXd::Zero(model.num_muscles())),
      J(Eigen::MatrixXd::Zero(model.num_muscles(), model.num_dofs)),
      theta(model.num_bodies(), 0.0),
      dtheta(model.num_bodies(), Eigen::Vector3d::Zero()),
      depth(model.num_bodies(), 0) {
  for (int b = 0; b < model.num_bodies(); ++b)
    depth[b] = model.bodies[b].parent < 0 ? 0 : depth[model.bodies[b].parent] + 1;
}

double MuscleFlexionAngle(const Model& model, const KinematicsWorkspace& kin, int body,
                          Eigen::Vector3d* grad) {
  const int parent = model.bodies[body].parent;
  assert(parent >= 0);
  const Eigen::Matrix3d R = kin.R_WB[parent].transpose() * kin.R_WB[body];
  const double a = R(0, 2), b = R(2, 2), n = a * a + b * b;
  if (grad) *grad = Eigen::Vector3d(a * R(1, 2) / n, -1.0, b * R(1, 2) / n);
  return -std::atan2(a, b);
}

void CalcMusclePaths(const Model& model, const KinematicsWorkspace& kin, MuscleWorkspace* ws) {
  for (int b = 0; b < model.num_bodies(); ++b)
    if (model.bodies[b].joint == JointType::kSpherical && model.bodies[b].parent >= 0)
      ws->theta[b] = MuscleFlexionAngle(model, kin, b, &ws->dtheta[b]);
  const int np = static_cast<int>(model.muscle_points.size());
  for (int k = 0; k < np; ++k) {
    const MusclePoint& P = model.muscle_points[k];
    const Eigen::Matrix3d& R = kin.R_WB[P.body];
    const double theta = P.joint_body >= 0 ? ws->theta[P.joint_body] : 0.0;
    if (P.moving) {
      Eigen::Vector3d p, dp;
      for (int c = 0; c < 3; ++c) {
        p[c] = P.scale[c] * P.spline[c].Value(theta);
        dp[c] = P.scale[c] * P.spline[c].Derivative(theta);
      }
      ws->p_W.col(k) = kin.p_WB[P.body] + R * p;
      ws->dp_W.col(k) = R * dp;
    } else {
      ws->p_W.col(k) = kin.p_WB[P.body] + R * P.p_B;
    }
    ws->active[k] = !P.conditional || (theta >= P.range_min && theta <= P.range_max);
  }
  for (int m = 0; m < model.num_muscles(); ++m) {
    const Muscle& mu = model.muscles[m];
    double L = 0;
    int prev = -1;
    for (int k = mu.first_point; k < mu.first_point + mu.num_points; ++k) {
      if (!ws->active[k]) continue;
      if (prev >= 0) L += (ws->p_W.col(k) - ws->p_W.col(prev)).norm();
      prev = k;
    }
    ws->length[m] = L;
  }
}

namespace {

// Adds to row m of J the moment about the proximal joint of `body` of the unit pull `pull`
// applied at p (world), in that joint's ẏ components.
void AddJointMoment(const Model& model, const KinematicsWorkspace& kin, int body,
                    const Eigen::Vector3d& p, const Eigen::Vector3d& pull, int m,
                    Eigen::MatrixXd* J) {
  const Body& B = model.bodies[body];
  const Eigen::Vector3d moment = (p - kin.p_WB[body]).cross(pull);
  switch (B.joint) {
    case JointType::kSpherical:
      J->row(m).segment<3>(B.first_dof) += (kin.R_WB[B.parent].transpose() * moment).transpose();
      break;
    case JointType::kRevolute:
      (*J)(m, B.first_dof) += kin.e_W.col(B.first_dof).dot(moment);
      break;
    default:
      assert(false && "muscles cross only spherical and revolute joints (checked at load)");
  }
}

}  // namespace

void CalcMomentArms(const Model& model, const KinematicsWorkspace& kin, MuscleWorkspace* ws) {
  ws->J.setZero();
  for (int m = 0; m < model.num_muscles(); ++m) {
    const Muscle& mu = model.muscles[m];
    int a = -1;
    for (int b = mu.first_point; b < mu.first_point + mu.num_points; ++b) {
      if (!ws->active[b]) continue;
      if (a < 0) {
        a = b;
        continue;
      }
      const Eigen::Vector3d pa = ws->p_W.col(a), pb = ws->p_W.col(b);
      const Eigen::Vector3d u = (pb - pa).normalized();
      // The joints between the two bodies: b is pulled by −u, a by +u.
      int A = model.muscle_points[a].body, B = model.muscle_points[b].body;
      while (A != B) {
        if (ws->depth[A] >= ws->depth[B]) {
          AddJointMoment(model, kin, A, pa, u, m, &ws->J);
          A = model.bodies[A].parent;
        } else {
          AddJointMoment(model, kin, B, pb, -u, m, &ws->J);
          B = model.bodies[B].parent;
        }
      }
      // Moving points: −L̇ gains −u·(∂p_b/∂θ) θ̇ at b and +u·(∂p_a/∂θ) θ̇ at a.
      for (const auto& [k, sign] : {std::pair{a, 1.0}, std::pair{b, -1.0}}) {
        const MusclePoint& P = model.muscle_points[k];
        if (!P.moving) continue;
        const Body& Jb = model.bodies[P.joint_body];
        ws->J.row(m).segment<3>(Jb.first_dof) +=
            (sign * u.dot(ws->dp_W.col(k)) * ws->dtheta[P.joint_body]).transpose();
      }
      a = b;
    }
  }
}

}  // namespace myolive::biomech
