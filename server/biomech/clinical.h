// Clinical joint angles, moments and powers in Plug-in Gait's conventions (../shared/CLINICAL.md),
// from the model's segment poses and the inverse dynamics' joint wrenches. Depends on the model
// and the per-frame workspaces only.
//
// Anatomical frames: each clinical segment (pelvis, thigh, shank, foot) has a frame A fixed in
// its body B, R_BA, defined from the calibrated model as Plug-in Gait defines its segments, with
// X anterior, Y left (both sides), Z proximal:
//   pelvis  Y along RASI→LASI, X from the PSIS' midpoint (or SACR) towards the ASIS' midpoint (⊥ Y)
//   thigh   Z from the knee centre to the hip centre, Y along the knee marker → knee centre
//           (right; the reverse on the left), made ⊥ Z
//   shank   Z from the ankle centre to the knee centre, Y along the ankle marker → ankle centre
//           (right; reverse on the left) ⊥ Z: the "torsioned" tibia; the knee uses the same frame
//           turned back by the tibial torsion about Z ("untorsioned", torsion 0 by default)
//   foot    X along heel → toe marker (the static's foot axis, Plug-in Gait's "foot flat"
//           definition; without a heel marker ankle centre → toe), Z the body's z made ⊥ X
// A segment whose markers the protocol lacks keeps its body axes (R_BA = I; `defined` false).
//
// Angles (degrees), R_rel = R_WA(proximal)ᵀ R_WA(distal):
//   hip, knee  YXZ Cardan  R_rel = Ry(a) Rx(b) Rz(c);  ankle  YZX  R_rel = Ry(a) Rz(c) Rx(b)
//   pelvis, foot progression: the segment against the progression frame, YXZ
//   signs (CLINICAL.md): flexion +, adduction/varus +, internal rotation +, dorsiflexion +,
//   inversion +, anterior pelvic tilt +, obliquity up +, foot internal +:
//     Hip_X = −a, Knee_X = +a, Ankle_X = −a, Pelvis_X = +a, FootProgress_X = −a;
//     _Y = +b and _Z = +c on the right, −b and −c on the left; Pelvis_Y = −b (right), +b (left).
// Moments (N·m/kg): the internal moment M of the proximal segment on the distal one about the
// joint centre, in the distal segment's anatomical axes by default (MomentFrame), components
//   X sagittal: hip and ankle +M_y (extensor, plantarflexor +), knee −M_y (extensor +)
//   Y frontal: −M_x right, +M_x left (abductor +: positive knee Y = external adduction moment)
//   Z transverse: −M_z right, +M_z left (external rotator +: the sign of Plug-in Gait's own
//   outputs in the shared PiG_Motion3_FF.c3d, r = −0.98 … −0.99 with the opposite one)
// Powers (W/kg, in _Z): M · (ω_distal − ω_proximal), positive = generation.
// The progression frame: the lab's horizontal axis (±x or ±y) nearest the pelvis's anterior
// direction, z up (Plug-in Gait snaps the walking direction to a lab axis likewise).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

// The axes the moments are expressed in: the distal segment's (Plug-in Gait's default), the
// proximal's, the progression frame's, or projected on the joint coordinate system's axes
// (Grood & Suntay: e1 the proximal Y, e3 the distal Z, the floating e2 ∥ e1 × e3, anterior like
// X; M · eᵢ, so that the power is Σ rateᵢ (M · eᵢ), Desroches et al. 2010).
enum class MomentFrame { kDistal, kProximal, kGlobal, kJcs };

struct ClinicalSide {
  int thigh = -1, shank = -1, foot = -1;  // bodies
  double tibial_torsion = 0;               // rad, untorsioned = torsioned · Rz(−torsion)
};

// The constant part: segments and their anatomical frames (from a calibrated model).
struct ClinicalModel {
  int pelvis = -1;
  std::array<ClinicalSide, 2> side;       // 0 right, 1 left
  std::vector<Eigen::Matrix3d> R_BA;      // per body of the model (identity if not clinical)
  std::vector<bool> defined;              // per body: its anatomical frame came from markers
  MomentFrame moment_frame = MomentFrame::kDistal;
};

// Finds pelvis/thigh/shank/foot by the default model's names (pelvis, thigh_r, shank_r, foot_r,
// …) and the anatomical frames from the calibrated marker offsets (Plug-in Gait, default36 and
// Rajagopal marker names). Throws std::invalid_argument when the model lacks those bodies.
ClinicalModel MakeClinicalModel(const Model& model);

// Number and names of the clinical variables: per side (R then L) PelvisAngles, HipAngles,
// KneeAngles, AnkleAngles, FootProgressAngles, HipMoment, KneeMoment, AnkleMoment (_X _Y _Z
// each), then HipPower_Z, KneePower_Z, AnklePower_Z — "RKneeAngles_X", …
constexpr int kClinicalPerSide = 8 * 3 + 3;
constexpr int kClinicalCount = 2 * kClinicalPerSide;
std::vector<std::string> ClinicalNames();
// The unit of each variable ("deg", "N*m/kg", "W/kg"), in the order of ClinicalNames.
std::vector<std::string> ClinicalUnits();
// Each variable for display, in the order of ClinicalNames: its Plug-in Gait id
// ("RKneeAngles_X"), a clinical name ("Right knee flexion"), unit, joint ("Right knee"), kind
// ("angle", "moment", "power") and what is positive ("flexion +").
struct ClinicalVariable {
  std::string id, name, unit, joint, kind, sign;
};
std::vector<ClinicalVariable> ClinicalVariables();

// Offsets of the groups within one side's block.
enum ClinicalGroup { kPelvisAngles = 0, kHipAngles = 3, kKneeAngles = 6, kAnkleAngles = 9,
                     kFootProgressAngles = 12, kHipMoment = 15, kKneeMoment = 18, kAnkleMoment = 21,
                     kHipPower = 24, kKneePower = 25, kAnklePower = 26 };

// Cardan angles (radians) of R = Ry(a) Rx(b) Rz(c) → (a, b, c), and of R = Ry(a) Rz(c) Rx(b) →
// (a, b, c). |b| < 90° (YXZ), |c| < 90° (YZX).
Eigen::Vector3d CardanYXZ(const Eigen::Matrix3d& R);
Eigen::Vector3d CardanYZX(const Eigen::Matrix3d& R);

// The anatomical frame of body b in the world.
inline Eigen::Matrix3d AnatomicalFrame(const ClinicalModel& c, const KinematicsWorkspace& kin, int b) {
  return kin.R_WB[b] * c.R_BA[b];
}

// All kClinicalCount values for one frame. `kin` holds poses (CalcBodyPoses); with `dyn`
// (after the inverse dynamics, and body velocities in kin) the moments and powers too, else they
// are NaN. mass: kg for the normalisation (≤ 0: the model's total mass). Does not allocate.
void CalcClinical(const Model& model, const ClinicalModel& c, const KinematicsWorkspace& kin,
                  const DynamicsWorkspace* dyn, double mass, Eigen::Ref<Eigen::VectorXd> out);

// Axial rotation (degrees, internal + on both sides) of each thigh and shank relative to the
// pelvis: the Z of YXZ Cardan of pelvis → segment, in the bodies' own frames — which the
// calibration aligns in its pose (the anatomical shank frame would carry the tibial torsion).
// [right thigh, right shank, left thigh, left shank]. For plausibility checks.
std::array<double, 4> AxialRotationsToPelvis(const ClinicalModel& c, const KinematicsWorkspace& kin);

}  // namespace myolive::biomech
