// How a body's rotational coordinates chain from its parent (shared by the inverse dynamics, the
// equations of motion and their derivatives). See notation.h for the coordinates' layout.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "server/biomech/model.h"

namespace myolive::biomech::joint_chain {

// Rotational coordinates of a body in the order of its rotation chain from the parent
// (or world) frame outwards: Rz(γ)Ry(β)Rx(α) applies γ first, so [γ, β, α].
inline int ChainDofs(const Body& B, int out[3]) {
  switch (B.joint) {
    case JointType::kFree:
      out[0] = B.first_dof + 5, out[1] = B.first_dof + 4, out[2] = B.first_dof + 3;
      return 3;
    case JointType::kSpherical:
      out[0] = B.first_dof + 2, out[1] = B.first_dof + 1, out[2] = B.first_dof;
      return 3;
    case JointType::kUniversal:
      out[0] = B.first_dof, out[1] = B.first_dof + 1;
      return 2;
    case JointType::kRevolute:
      out[0] = B.first_dof;
      return 1;
  }
  return 0;
}

inline bool FollowsParent(const Body& B) { return !HasAbsoluteOrientation(B.joint) && B.parent >= 0; }

// Reference-pose directions of a universal joint's axes in the parent frame: u0 = a0,
// u1 = a1 (both frames coincide at q = 0).
inline void UniversalBasis(const Body& B, const Eigen::Matrix3d& R_WP, const Eigen::Matrix3Xd& e_W,
                    Eigen::Matrix3d* U) {
  U->col(0) = R_WP * B.axis[0];
  U->col(1) = R_WP * B.axis[1];
  U->col(2) = e_W.col(B.first_dof).cross(e_W.col(B.first_dof + 1));
}

}  // namespace myolive::biomech::joint_chain
