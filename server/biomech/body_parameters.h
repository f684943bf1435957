// Body-segment parameters scaled to a subject (2023 paper, section 2.3.1).
#pragma once

#include "server/biomech/model.h"

namespace myolive::biomech {

// Scales every body's mass, centre of gravity and inertia from its reference values with the
// scale factors already applied to the model (model->k), the rule being that of a body whose
// material is stretched by diag(kx, ky, kz) in its own axes:
//   mass      m  = m_ref · kx·ky·kz, then all masses multiplied by one factor so that they sum
//             to `subject_mass` (if subject_mass > 0; otherwise uniform density is kept);
//   centre    p_BG = diag(k) p_BG_ref;
//   inertia   from the second-moment matrix S = ½ tr(I) 1 − I (S = ∫ r rᵀ dm about the centre):
//             S = (m / m_ref) K S_ref K with K = diag(k), then I = tr(S) 1 − S. This keeps the
//             inertia consistent with the new mass and lengths (a uniform k gives m k² scaling).
//             A negative principal second moment (Table 3's toes: 34 + 16 < 51, rounding) is
//             set to zero, the nearest physical body, before scaling.
void ScaleBodySegmentParameters(double subject_mass, Model* model);

double TotalMass(const Model& model);

}  // namespace myolive::biomech
