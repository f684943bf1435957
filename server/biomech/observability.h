// Which coordinates a marker protocol can observe.
#pragma once

#include <vector>

#include "server/biomech/model.h"

namespace myolive::biomech {

// Indices of the coordinates in the null space of ∂m/∂z at a fixed generic pose (small
// deterministic angles, away from the Euler singularity and from the symmetric reference pose,
// where rank can drop by accident). A coordinate is unobserved when its row of the null-space
// projector has norm above `tol`.
std::vector<int> FindUnobservedDofs(const Model& model, double tol = 1e-6);

// A deterministic generic pose for analyses and tests: pelvis at 0.9 m height, all angles
// within ±0.3 rad.
Eigen::VectorXd GenericPose(const Model& model);

}  // namespace myolive::biomech
