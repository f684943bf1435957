#include "drivers/virtual_lab/motions.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/kinematics.h"

namespace myolive::vlab {

using biomech::Body;
using biomech::Model;
using Eigen::Vector3d;
using Eigen::VectorXd;

double SmoothStep(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  return u * u * u * (10 + u * (-15 + 6 * u));
}

void PoseDerivatives(const Motion& m, double t, VectorXd* z, VectorXd* zd, VectorXd* zdd) {
  constexpr double h = kStencilStep;
  m.Pose(t, z);
  if (t - kStencilHalfWidth < 0) {
    zd->setZero(z->size());
    zdd->setZero(z->size());
    return;
  }
  VectorXd p[3], q[3];
  for (int i = 0; i < 3; ++i) m.Pose(t + (i + 1) * h, &p[i]), m.Pose(t - (i + 1) * h, &q[i]);
  *zd = (45 * (p[0] - q[0]) - 9 * (p[1] - q[1]) + (p[2] - q[2])) / (60 * h);
  *zdd = (270 * (p[0] + q[0]) - 27 * (p[1] + q[1]) + 2 * (p[2] + q[2]) - 490 * *z) / (180 * h * h);
}

MotionKind ParseMotion(const std::string& name) {
  if (name == "squat") return MotionKind::kSquat;
  if (name == "gait") return MotionKind::kGait;
  if (name == "jump") return MotionKind::kJump;
  if (name == "treadmill") return MotionKind::kTreadmill;
  throw std::invalid_argument("unknown motion '" + name + "' (squat, gait, treadmill, jump, pendulum)");
}

namespace {

// Quintic Hermite segment through (t0, p0, v0, a0) and (t1, p1, v1, a1).
struct Quintic {
  double t0, t1, c[6];
  Quintic(double ta, double p0, double v0, double a0, double tb, double p1, double v1, double a1)
      : t0(ta), t1(tb) {
    const double T = tb - ta;
    const double P = p1 - (p0 + v0 * T + 0.5 * a0 * T * T);
    const double V = v1 - (v0 + a0 * T), A = a1 - a0;
    c[0] = p0, c[1] = v0, c[2] = 0.5 * a0;
    c[3] = (10 * P - 4 * V * T + 0.5 * A * T * T) / (T * T * T);
    c[4] = (-15 * P + 7 * V * T - A * T * T) / (T * T * T * T);
    c[5] = (6 * P - 3 * V * T + 0.5 * A * T * T) / (T * T * T * T * T);
  }
  double operator()(double t) const {
    const double s = t - t0;
    return c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
  }
};

struct Knot {
  double t, p, v, a;
};

// C2 piecewise quintic through knots; constant before the first and after the last.
class Spline {
 public:
  Spline() = default;
  explicit Spline(const std::vector<Knot>& k) : knots_(k) {
    for (size_t i = 0; i + 1 < k.size(); ++i)
      seg_.emplace_back(k[i].t, k[i].p, k[i].v, k[i].a, k[i + 1].t, k[i + 1].p, k[i + 1].v,
                        k[i + 1].a);
  }
  double operator()(double t) const {
    if (t <= knots_.front().t) return knots_.front().p;
    for (const Quintic& q : seg_)
      if (t <= q.t1) return q(t);
    return knots_.back().p;
  }

 private:
  std::vector<Knot> knots_;
  std::vector<Quintic> seg_;
};

// Geometry of the scaled model that the motions need.
struct Geometry {
  int pelvis, trunk, neck, head, toes[2], thigh[2], shank[2], foot[2], arm[2], forearm[2], hand[2];
  Vector3d hip[2];  // in the pelvis frame
  double L1[2], L2[2], sole[2];
  double stand_height;  // pelvis origin above the floor in the reference pose
};

Geometry Measure(const Model& m) {
  Geometry g;
  auto find = [&](const char* n) {
    const int i = m.FindBody(n).value;
    if (i < 0) throw std::invalid_argument(std::string("the virtual lab needs body '") + n + "'");
    return i;
  };
  g.pelvis = find("pelvis"), g.trunk = find("trunk"), g.neck = find("neck"), g.head = find("head");
  const char* sfx[2] = {"_r", "_l"};
  for (int s = 0; s < 2; ++s) {
    const std::string x = sfx[s];
    g.thigh[s] = find(("thigh" + x).c_str()), g.shank[s] = find(("shank" + x).c_str());
    g.foot[s] = find(("foot" + x).c_str()), g.toes[s] = find(("toes" + x).c_str());
    g.arm[s] = find(("arm" + x).c_str()), g.forearm[s] = find(("forearm" + x).c_str());
    g.hand[s] = find(("hand" + x).c_str());
    g.hip[s] = m.bodies[g.thigh[s]].p_PJ;
    g.L1[s] = m.bodies[g.shank[s]].p_PJ.norm();
    g.L2[s] = m.bodies[g.foot[s]].p_PJ.norm();
    g.sole[s] = kSoleDepth * biomech::BodyScale(m.bodies[g.foot[s]], m.k).z();
  }
  g.stand_height = g.sole[0] + g.L2[0] + g.L1[0] - g.hip[0].z();
  return g;
}

// Absolute angles (α, β) with γ = 0 whose −z axis points along unit u: Rx then Ry of −z gives
// (−cos α sin β, sin α, −cos α cos β).
void DirectionAngles(const Vector3d& u, double* alpha, double* beta) {
  *alpha = std::asin(std::clamp(u.y(), -1.0, 1.0));
  *beta = std::atan2(-u.x(), -u.z());
}

void SetAngles(const Model& m, int body, double a, double b, double c, VectorXd* z) {
  const Body& B = m.bodies[body];
  const int o = B.first_dof + (B.joint == biomech::JointType::kFree ? 3 : 0);
  (*z)[o] = a, (*z)[o + 1] = b, (*z)[o + 2] = c;
}

// Everything a motion prescribes at one instant.
struct Posture {
  Vector3d pelvis_pos{0, 0, 0};
  Vector3d pelvis_ang{0, 0, 0};
  Vector3d ankle[2];           // world
  double foot_pitch[2] = {0, 0};
  double toe_flexion[2] = {0, 0};
  Vector3d trunk{0, 0, 0}, head{0, 0, 0};
  double neck[2] = {0, 0};
  double arm_pitch[2] = {0, 0}, elbow[2] = {0, 0};
};

class MotionBase : public Motion {
 public:
  explicit MotionBase(const Model& m) : m_(m), g_(Measure(m)) {}

  void Pose(double t, VectorXd* z) const final {
    if (t >= kBlendEnd) {
      Place(t, z);
      return;
    }
    // Before the motion starts: the reference pose standing where its first posture stands
    // (the ankles' midpoint), then blended into it.
    const Posture first = PostureAt(kBlendEnd);
    VectorXd ref(m_.num_dofs);
    Reference(&ref);
    ref.segment<2>(m_.bodies[g_.pelvis].first_dof) =
        0.5 * (first.ankle[0] + first.ankle[1] - g_.hip[0] - g_.hip[1]).head<2>();
    if (t <= kHoldEnd) {
      *z = ref;
      return;
    }
    Build(PostureAt(t), z);
    const double s = SmoothStep((t - kHoldEnd) / (kBlendEnd - kHoldEnd));
    *z = (1 - s) * ref + s * *z;
  }

 protected:
  virtual Posture PostureAt(double t) const = 0;
  // The pose once the motion has begun: its posture's, unless the motion also moves it rigidly.
  virtual void Place(double t, VectorXd* z) const { Build(PostureAt(t), z); }

  // The whole body turned by θ about the vertical through `pivot`, then moved by `shift`: the
  // pelvis's position, and the yaw (Rz, the last Euler angle) of every absolute orientation.
  void Turn(double theta, const Eigen::Vector2d& pivot, const Eigen::Vector2d& shift, VectorXd* z) const {
    const int o = m_.bodies[g_.pelvis].first_dof;
    z->segment<2>(o) = Eigen::Rotation2Dd(theta) * (z->segment<2>(o) - pivot) + pivot + shift;
    for (const Body& b : m_.bodies)
      if (biomech::HasAbsoluteOrientation(b.joint))
        (*z)[b.first_dof + (b.joint == biomech::JointType::kFree ? 5 : 2)] += theta;
  }

  // Reference pose: standing, every angle zero, soles on the floor.
  void Reference(VectorXd* z) const {
    z->setZero(m_.num_dofs);
    (*z)[m_.bodies[g_.pelvis].first_dof + 2] = g_.stand_height;
  }

  // Standing footprint (ankle position) of side s with the pelvis at x.
  Vector3d Footprint(int s, double x) const { return {x, g_.hip[s].y(), g_.sole[s]}; }

  // Pelvis height with the hip–ankle distance at `reach` × leg length, ankle below the hip.
  // (The shorter leg decides: the two legs' scale factors differ.)
  double HeightForReach(double reach) const {
    double z = INFINITY;
    for (int s = 0; s < 2; ++s)
      z = std::min(z, g_.sole[s] + reach * (g_.L1[s] + g_.L2[s]) - g_.hip[s].z());
    return z;
  }

  void Build(const Posture& p, VectorXd* z) const {
    z->setZero(m_.num_dofs);
    const Body& P = m_.bodies[g_.pelvis];
    z->segment<3>(P.first_dof) = p.pelvis_pos;
    z->segment<3>(P.first_dof + 3) = p.pelvis_ang;
    const Eigen::Matrix3d R_WP = biomech::EulerZYX(p.pelvis_ang[0], p.pelvis_ang[1], p.pelvis_ang[2]);
    for (int s = 0; s < 2; ++s) {
      const Vector3d hip = p.pelvis_pos + R_WP * g_.hip[s];
      const Vector3d d = p.ankle[s] - hip;
      const double L1 = g_.L1[s], L2 = g_.L2[s], D = d.norm();
      if (D > 0.998 * (L1 + L2) || D < std::abs(L1 - L2) + 1e-3)
        throw std::logic_error("virtual lab: leg " + std::to_string(s) + " out of reach (" +
                               std::to_string(D / (L1 + L2)) + " of its length; hip-ankle " +
                               std::to_string(d.x()) + " " + std::to_string(d.y()) + " " +
                               std::to_string(d.z()) + ")");
      const Vector3d e = d / D;
      const double a = (L1 * L1 - L2 * L2 + D * D) / (2 * D);
      const double h = std::sqrt(std::max(0.0, L1 * L1 - a * a));
      Vector3d n = Vector3d::UnitX() - e.x() * e;  // knees bend forward
      n.normalize();
      const Vector3d knee = hip + a * e + h * n;
      double al, be;
      DirectionAngles((knee - hip) / L1, &al, &be);
      SetAngles(m_, g_.thigh[s], al, be, 0, z);
      DirectionAngles((p.ankle[s] - knee) / L2, &al, &be);
      SetAngles(m_, g_.shank[s], al, be, 0, z);
      SetAngles(m_, g_.foot[s], 0, p.foot_pitch[s], 0, z);
      (*z)[m_.bodies[g_.toes[s]].first_dof] = p.toe_flexion[s];
      SetAngles(m_, g_.arm[s], 0, p.arm_pitch[s], 0, z);
      SetAngles(m_, g_.forearm[s], 0, p.arm_pitch[s] - p.elbow[s], 0, z);
      SetAngles(m_, g_.hand[s], 0, p.arm_pitch[s] - p.elbow[s], 0, z);
    }
    SetAngles(m_, g_.trunk, p.trunk[0], p.trunk[1], p.trunk[2], z);
    (*z)[m_.bodies[g_.neck].first_dof] = p.neck[0];
    (*z)[m_.bodies[g_.neck].first_dof + 1] = p.neck[1];
    SetAngles(m_, g_.head, p.head[0], p.head[1], p.head[2], z);
  }

  const Model& m_;
  Geometry g_;
};

// Squats: 3 s each (down 1.5 s, up 1.5 s) to 0.3 m, trunk leaning, arms reaching forward.
class Squat : public MotionBase {
 public:
  using MotionBase::MotionBase;
  Contact ContactAt(double) const override { return {{true, true}, {0.5, 0.5}}; }

 protected:
  Posture PostureAt(double t) const override {
    const double f = 0.5 * (1 - std::cos(2 * M_PI * (t - kBlendEnd) / 3.0));  // 0 … 1 … 0
    Posture p;
    p.pelvis_pos = {-0.12 * f, 0, HeightForReach(0.97) - 0.30 * f};
    p.pelvis_ang = {0, 0.25 * f, 0};
    for (int s = 0; s < 2; ++s) {
      p.ankle[s] = Footprint(s, 0);
      p.arm_pitch[s] = -0.05 - 0.95 * f;
      p.elbow[s] = 0.1 + 0.2 * f;
    }
    p.trunk = {0, 0.05 + 0.35 * f, 0};
    p.neck[0] = -0.3 * f;
    return p;
  }
};

// Vertical countermovement jumps, one every 3 s: crouch, push, the feet peel off the plates over
// 0.12 s, flight with the posture frozen (a rigid body falling freely: zero ground reaction),
// touchdown over 0.12 s with the landing impact, recovery.
class Jump : public MotionBase {
 public:
  explicit Jump(const Model& m) : MotionBase(m) {
    z_s_ = HeightForReach(0.91);
    const double z2 = z_s_;  // take-off: legs at 91 % reach, rising at v
    const double g = 9.81, v = 1.4;
    t2_ = 0.80, t3_ = 0.92;  // take-off window: the feet peel off the plates
    const double z3 = z2 + v * (t3_ - t2_) - 0.5 * g * (t3_ - t2_) * (t3_ - t2_) * 0.3;
    const double v3 = v - g * (t3_ - t2_) * 0.5;
    flight_ = 2 * v3 / g;
    t4_ = t3_ + flight_;  // touchdown window begins at the same height, falling
    t5_ = t4_ + 0.12;
    z2_ = z2;
    pelvis_ = Spline({{0, z_s_, 0, 0},
                      {0.45, z_s_ - 0.20, 0, 0},
                      {t2_, z2, v, 0},
                      {t3_, z3, v3, -g},
                      {t4_, z3, -v3, -g},
                      {t5_, z3 - 0.11, -0.5, 12},
                      {t5_ + 0.25, z_s_ - 0.13, 0, 0},
                      {t5_ + 0.85, z_s_, 0, 0}});
    arm_ = Spline({{0, -0.05, 0, 0}, {0.45, 0.6, 0, 0}, {t3_, -1.1, 0, 0}, {t4_, -1.1, 0, 0},
                   {t5_ + 0.6, -0.05, 0, 0}});
    trunk_ = Spline({{0, 0.05, 0, 0}, {0.45, 0.45, 0, 0}, {t3_, 0.1, 0, 0}, {t4_, 0.1, 0, 0},
                     {t5_ + 0.25, 0.3, 0, 0}, {t5_ + 0.85, 0.05, 0, 0}});
  }
  Contact ContactAt(double t) const override {
    const double u = Local(t);
    // Flight, away from the knots by more than the derivative stencil (PoseDerivatives).
    const double margin = kStencilHalfWidth + 0.5 * kStencilStep;
    if (t > kBlendEnd && u > t3_ + margin && u < t4_ - margin) return {{false, false}, {0, 0}};
    return {{true, true}, {0.5, 0.5}};
  }

 protected:
  static constexpr double kPeriod = 3.0;
  double Local(double t) const { return std::fmod(std::max(0.0, t - kBlendEnd), kPeriod); }

  Posture PostureAt(double t) const override {
    const double u = Local(t);
    const double z = pelvis_(u);
    // Ankle height: 0 on the ground, following the pelvis rigidly in flight, C2 in between.
    double h = 0;
    if (u > t2_ && u < t5_) {
      const double rigid = z - z2_;
      h = u < t3_   ? SmoothStep((u - t2_) / (t3_ - t2_)) * rigid
          : u < t4_ ? rigid
                    : (1 - SmoothStep((u - t4_) / (t5_ - t4_))) * rigid;
    }
    Posture p;
    p.pelvis_pos = {0, 0, z};
    const double lean = trunk_(u);
    p.pelvis_ang = {0, 0.5 * lean, 0};
    p.trunk = {0, lean, 0};
    p.neck[0] = -0.5 * lean;
    for (int s = 0; s < 2; ++s) {
      p.ankle[s] = Footprint(s, 0) + Vector3d(0, 0, h);
      p.arm_pitch[s] = arm_(u);
      p.elbow[s] = 0.2;
    }
    return p;
  }

 private:
  Spline pelvis_, arm_, trunk_;
  double z_s_, z2_, t2_, t3_, t4_, t5_, flight_;
};

// Walking across the plates and back: a pause standing, a pass of kPassSteps steps (right foot
// first; step 3 lands on plate 1 and step 4 on plate 2), a turn on the spot (both feet on the
// ground, kTurn), then the pause and the same pass turned by π about the plates' centre (step 3
// on plate 2, step 4 on plate 1) and the turn back. Each stance rolls the foot: heel strike
// with the toes up — the heel landing at kStrikeSpeed × the walking speed and sliding to rest
// over kHeelSlide (a heel strike the kinematics can see, as a person's) — rotating about the
// heel to flat; flat; the heel rising about the metatarsophalangeal joint (the toes on the
// floor), in its last kToeRoll the toes rolling onto their tips, until toe-off (the forefoot
// leaving at the foot's pitch rate: visible, as a person's). Swing feet on C2 arcs between
// those poses. The centre of mass moves, in x and y, as an inverted pendulum over a
// heel-to-toe centre of pressure on the support foot, corrected for the limbs' momentum so
// that the whole body's centre of pressure follows it. The pelvis as high as the legs allow
// (hip–ankle at most kReach of the leg's length), smoothed (so mostly lower: the stance knee
// 16–44° flexed, the pelvis lowest in double support). Load sharing in double support: a
// smoothstep from the trailing foot to the leading one over the double-support time.
//
// The treadmill (treadmill = true): the same walking, forward only and without end, on the two
// plates side by side as split belts (right foot on plate 1, y < 0; left on plate 2). Solved in
// the belts' frame over three cycles of kCycleSteps steps from standing; the middle cycle then
// repeats (its ends are 6.6 s from the solution's boundaries, where their influence has decayed
// to roundoff) translated by a cycle's length. In the lab everything moves back with the belts
// by their displacement: the centre of mass's progress averaged over a stride (so the belt speed
// is the walking speed, constant once walking, and the subject stays over the plates). Each
// cycle has two cross-steps: the right foot's 5th step lands on the left belt and the left
// foot's 10th on the right one (kCrossStep laterally), each sharing that belt with the other
// foot in double support; the swing foot's path is then a quintic in y too.
class Gait : public MotionBase {
 public:
  explicit Gait(const Model& m, bool treadmill = false)
      : MotionBase(m), kin_(m), treadmill_(treadmill), steps_(treadmill ? 3 * kCycleSteps : kPassSteps) {
    step_ = 0.40 * (g_.L1[0] + g_.L2[0]) / 0.749;  // 0.40 m for the reference leg
    x0_ = treadmill ? 0 : kPlateFootprint - (kFirstPlateStep - 0.5) * step_;
    foot_scale_ = biomech::BodyScale(m.bodies[g_.foot[0]], m.k).x();
    for (int s = 0; s < 2; ++s) {
      const FootContact c = FootContactPoints(m, g_.foot[s]);
      mtp_[s] = c.ball, heel_[s] = c.heel;
    }
    // The centre of mass at constant height, the pelvis height that the legs then allow, the
    // centre of mass again with that height's vertical motion; then with the pendulum's centre
    // of pressure shifted by what the whole body's dynamics add (the limbs' momentum), so that
    // the motion's actual centre of pressure follows the reference.
    SolveCenterOfMass();
    SolveHeight();
    for (int round = 0; round < kCopRounds; ++round) {
      SolveCenterOfMass();
      SolveHeight();
      if (round + 1 < kCopRounds) ShiftCenterOfPressure();
    }
    if (treadmill_) {  // the belts centre the walking subject's centre of mass on the plates
      double sum = 0;
      int n = 0;
      for (double tau = Cycle(); tau < 2 * Cycle(); tau += kGrid, ++n)
        sum += Smoothed(com_x_, tau) - BeltTravel(tau);
      belt_offset_ = sum / n - kTreadmillCenter;
    }
    solving_ = false;
    if (!treadmill_) {  // the turn's standing poses: the pass's end, and its start moved there
      Build(PostureAtTau(Pass()), &end_z_);
      Build(PostureAtTau(-kPause), &start_z_);
      const int o = m_.bodies[g_.pelvis].first_dof;
      travel_ = FootprintAfter(0, steps_) - x0_;
      start_z_[o] += travel_;
      end_pelvis_ = end_z_.segment<2>(o);
    }
  }

  Eigen::Vector3d GroundVelocity(double t) const override {
    if (!treadmill_ || t < kBlendEnd) return Eigen::Vector3d::Zero();
    constexpr double h = 1e-4;
    return Eigen::Vector3d(-(BeltDisplacement(t + h) - BeltDisplacement(t - h)) / (2 * h), 0, 0);
  }

  Contact ContactAt(double t) const override {
    const Phase ph = PhaseAt(t);
    Contact c;
    for (int s = 0; s < 2; ++s) c.on_ground[s] = ph.swing[s] < 0;
    c.weight = {ph.w_right, 1 - ph.w_right};
    const double turn = treadmill_ ? 0 : WhereAt(t).turn;
    c.turning = turn > 0 && turn < 1;
    return c;
  }

 protected:
  static constexpr int kPassSteps = 8;
  static constexpr int kCycleSteps = 12;            // treadmill: steps per repeating cycle (even)
  static constexpr double kCrossStep = 0.13;        // m, a cross-step's lateral displacement
  static constexpr double kTreadmillCenter = -0.05; // m, the walking centre of mass's mean x there
  static constexpr int kFirstPlateStep = 3;
  static constexpr double kPlateFootprint = -0.26;  // ankle x of step 3 (on plate 1)
  static constexpr double kT = 0.55;                // s per step
  static constexpr double kDS = 0.2;                // double support, fraction of a step
  static constexpr double kPause = 1.0;             // s standing before a pass
  static constexpr double kTurn = 4.0;              // s turning on the spot after it
  double Pass() const { return pass_; }
  double Cycle() const { return kCycleSteps * kT; }
  static constexpr double kReach = 0.99;         // hip–ankle distance / leg length, at most
  static constexpr double kStrikePitch = -0.5;   // rad, toes up at heel strike
  static constexpr double kStrikeSpeed = 0.4;    // the heel's forward speed as it lands / walking speed
  static constexpr double kLoading = 0.12;       // s from heel strike to foot flat
  static constexpr double kToeOffPitch = 0.8;    // rad, heel up at toe-off
  static constexpr double kToeOffRate = 8.0;     // rad/s, still rising at toe-off
  static constexpr double kHeelRise = 0.25;       // s from heel rise to toe-off
  static constexpr double kToeRoll = 0.06;        // s from the toes' roll onto their tips to toe-off
  // The heel rise (a quintic from flat at rest) must not first dip below flat: its cubic
  // coefficient 10·pitch − 4·rate·time stays ≥ 0.
  static_assert(4 * kToeOffRate * kHeelRise <= 10 * kToeOffPitch, "heel rise dips below flat");
  static constexpr double kClearance = 0.033;    // m, extra swing ankle lift (peak at 3/8 of swing)
  static constexpr int kCopRounds = 3;            // pendulum re-solutions; corrections between them
  static constexpr double kHeightSmoothing = 0.4;   // s, kernel radius of the pelvis height

  struct Phase {
    double tau = 0;                       // time in the (forward-running) pass
    std::array<double, 2> swing{-1, -1};  // swing progress 0…1, −1 in stance
    std::array<double, 2> pitch{};        // stance: foot pitch of the roll (< 0 heel, > 0 toe)
    std::array<double, 2> toe{};          // stance: the toes' pitch, rolling onto their tips
    std::array<double, 2> lift{}, strike{};  // swing: its times
    std::array<double, 2> landed{-1e9, -1e9};  // stance: its strike's time
    std::array<double, 2> from{}, to{};   // swing footprints, x
    std::array<double, 2> from_y{}, to_y{};  // and y
    double w_right = 0.5;
  };

  // Footprint x of foot s after j swings: step k lands at x0 + (k − ½)·L, the last step
  // brings the trailing foot beside the other.
  double FootprintAfter(int s, int j) const {
    if (j == 0) return x0_;
    const int k = s == 0 ? 2 * j - 1 : 2 * j;
    return x0_ + (std::min(k, steps_ - 1) - 0.5) * step_;
  }
  // Its y: beside the hip, but for the treadmill's cross-steps.
  double FootprintY(int s, int j) const {
    const int k = s == 0 ? 2 * j - 1 : 2 * j;
    const int in_cycle = k % kCycleSteps;
    const double cross = !treadmill_ || k <= 0 || k >= steps_ - 1 ? 0
                         : s == 0 && in_cycle == 5            ? kCrossStep
                         : s == 1 && in_cycle == 10           ? -kCrossStep
                                                              : 0;
    return g_.hip[s].y() + cross;
  }

  // The time in the pass (the treadmill: in its solution, with `cycles` repeats of the middle
  // cycle before it).
  double TauOf(double t, int* cycles = nullptr) const {
    if (cycles) *cycles = 0;
    if (treadmill_) {
      const double tau = std::max(0.0, t - kBlendEnd) - kPause;
      if (solving_ || tau < 2 * Cycle()) return tau;
      const int c = static_cast<int>(std::floor((tau - Cycle()) / Cycle()));
      if (cycles) *cycles = c;
      return tau - c * Cycle();
    }
    return WhereAt(t).tau;
  }

  // Overground: the half-cycle (0 out along +x, 1 back), the time in its pass (the pause before
  // it from −kPause; its end held while turning), and the turn's progress after it (0…1).
  struct Where {
    int half;
    double tau, turn;
  };
  Where WhereAt(double t) const {
    const double half = kPause + Pass() + kTurn;
    const double tc = std::fmod(std::max(0.0, t - kBlendEnd), 2 * half);
    const int h = tc < half ? 0 : 1;
    const double local = tc - h * half - kPause;
    return {h, std::min(local, Pass()), std::max(0.0, local - Pass()) / kTurn};
  }

  // Overground: the pass out, then turning on the spot (both feet on the ground) while the
  // standing posture at the pass's end blends into the start's moved there; then the same pass
  // turned by π about the plates' centre (the lab's origin: its footprints on the plates as
  // going out), and the turn back the other way.
  void Place(double t, VectorXd* z) const override {
    if (treadmill_) return MotionBase::Place(t, z);
    const Where w = WhereAt(t);
    if (w.turn > 0 && !solving_) {  // (solving: only the pass, its end stencils barely in the turn)
      // Standing at the end E; the start S moved by the pass's travel Δ; turned by π about the
      // pelvis while moving by Δ − 2e (e the pelvis at E): E turned fully is the pass back's start.
      const double b = SmoothStep(w.turn);
      *z = (1 - b) * end_z_ + b * start_z_;
      const Eigen::Vector2d shift = Eigen::Vector2d(travel_, 0) - 2 * end_pelvis_;
      Turn((w.half == 0 ? 1 : -1) * M_PI * b, end_pelvis_, b * shift, z);
    } else {
      Build(PostureAtTau(w.tau), z);
    }
    if (w.half == 1) Turn(M_PI, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), z);
  }

  // The treadmill's belts' displacement (m, lab x, backwards positive) by time t.
  double BeltDisplacement(double t) const {
    int c = 0;
    const double tau = TauOf(t, &c);
    return BeltTravel(tau) + c * kCycleSteps * step_ + belt_offset_;
  }
  // Within the solution: the centre of mass's progress averaged over a stride.
  double BeltTravel(double tau) const { return Smoothed(com_x_, tau, 2 * kT) - com_x_.front(); }

  Phase PhaseAt(double t) const { return PhaseAtTau(TauOf(t)); }

  Phase PhaseAtTau(double tau) const {
    Phase ph;
    ph.tau = tau;
    for (int s = 0; s < 2; ++s) {
      int done = 0;
      for (int k = s + 1; k <= steps_; k += 2) {
        const double strike = k * kT, lift = strike - (1 - kDS) * kT;
        if (tau >= strike) {
          ++done;
          ph.landed[s] = strike;
          if (tau < strike + kLoading) ph.pitch[s] = kStrikePitch * (1 - SmoothStep((tau - strike) / kLoading));
        } else if (tau > lift) {
          ph.swing[s] = (tau - lift) / (strike - lift);
          ph.lift[s] = lift, ph.strike[s] = strike;
        } else if (tau > lift - kHeelRise) {
          ph.pitch[s] = HeelRise(lift)(tau);
          if (tau > lift - kToeRoll) ph.toe[s] = ToeRoll(lift)(tau);
        }
      }
      ph.from[s] = FootprintAfter(s, done);
      ph.to[s] = FootprintAfter(s, done + 1);
      ph.from_y[s] = FootprintY(s, done);
      ph.to_y[s] = FootprintY(s, done + 1);
    }
    // Right foot's share of the load: ramps in sequence, each starting where the last ended.
    double w = 0.5;
    auto ramp = [&](double t0, double dur, double from, double to) {
      if (tau >= t0) w = from + (to - from) * SmoothStep((tau - t0) / dur);
    };
    // (As the centre-of-pressure reference moves: CopReference.)
    ramp(0, kDS * kT, 0.5, 0.0);  // unload the right foot before its first swing
    for (int k = 1; k < steps_; ++k) ramp(k * kT, kDS * kT, k % 2 ? 0.0 : 1.0, k % 2 ? 1.0 : 0.0);
    ramp(steps_ * kT, 3 * kDS * kT, (steps_ - 1) % 2 ? 1.0 : 0.0, 0.5);  // the feet side by side
    ph.w_right = w;
    return ph;
  }

  // The heel lands moving forwards at StrikeSpeed() and slides to rest over kHeelSlide, its
  // speed falling as v(1 − s)² (s the fraction of kHeelSlide): how far it is behind the
  // footprint `since` s after the strike (C2: the swing ends in the slide's initial state).
  double StrikeSpeed() const { return kStrikeSpeed * step_ / kT; }
  double HeelSlide(double since) const {
    if (since >= kHeelSlide) return 0;
    const double r = 1 - std::max(0.0, since) / kHeelSlide;
    return StrikeSpeed() * kHeelSlide / 3 * r * r * r;
  }

  // The toes' pitch in the last kToeRoll before toe-off, rolling about their tips from flat at
  // rest to the foot's own rate at toe-off (kToeOffRate; the toes' joint then stops extending),
  // monotonic: γ = ω T (s⁴ − 0.6 s⁵), s the fraction of kToeRoll.
  static constexpr double kToeOffToes = 0.4 * kToeOffRate * kToeRoll;  // rad, the toes' at toe-off
  static Quintic ToeRoll(double lift) { return Quintic(lift - kToeRoll, 0, 0, 0, lift, kToeOffToes, kToeOffRate, 0); }
  // How far foot s's toes' roll by γ (rate, acceleration) moves the toes' joint: it turns about
  // the toe tips, kToeLength ahead of it on the floor; with its velocity and acceleration added
  // to *v and *a.
  Vector3d ToeLift(int s, double gamma, double rate, double accel, Vector3d* v = nullptr,
                   Vector3d* a = nullptr) const {
    const double d = kToeLength * biomech::BodyScale(m_.bodies[g_.foot[s]], m_.k).x();
    const double c = std::cos(gamma), sn = std::sin(gamma);
    if (v) *v += rate * d * Vector3d(sn, 0, c);
    if (a) *a += accel * d * Vector3d(sn, 0, c) + rate * rate * d * Vector3d(c, 0, -sn);
    return d * Vector3d(1 - c, 0, sn);
  }

  // Foot pitch rising from flat at rest to kToeOffPitch at kToeOffRate by toe-off.
  static Quintic HeelRise(double lift) {
    return Quintic(lift - kHeelRise, 0, 0, 0, lift, kToeOffPitch, kToeOffRate, 0);
  }

  // Ankle of foot s pitched by β on the footprint at x: rolling about the heel (β < 0) or about
  // the metatarsophalangeal joint (β > 0), that point staying where it is with the foot flat.
  // With the pitch rate and acceleration, also the ankle's velocity and acceleration.
  Vector3d RolledAnkle(int s, double x, double y, double beta, double rate = 0, double accel = 0,
                       Vector3d* v = nullptr, Vector3d* a = nullptr) const {
    const Vector3d& p = beta < 0 ? heel_[s] : mtp_[s];
    const double c = std::cos(beta), sn = std::sin(beta);
    const Vector3d Rp(p.x() * c + p.z() * sn, p.y(), -p.x() * sn + p.z() * c);
    const Vector3d dRp(-p.x() * sn + p.z() * c, 0, -p.x() * c - p.z() * sn);  // ∂(R p)/∂β
    if (v) *v = -dRp * rate;
    if (a) *a = Vector3d(Rp.x(), 0, Rp.z()) * rate * rate - dRp * accel;
    return Vector3d(x, y, g_.sole[s]) + p - Rp;
  }

  // 0 standing, 1 walking: the gait's oscillations fade in and out.
  double Activity(double tau) const {
    return SmoothStep((tau + 0.2) / 0.5) * (1 - SmoothStep((tau - walk_end_) / 0.6));
  }

  // The posture but the pelvis position's x and z.
  Posture Shape(const Phase& ph) const {
    const double active = Activity(ph.tau);
    const double phase = M_PI * ph.tau / kT;  // right strikes at odd multiples of π
    Posture p;
    p.pelvis_ang = {0.04 * active * std::sin(phase), 0.05 * active,
                    0.08 * active * std::cos(phase)};
    for (int s = 0; s < 2; ++s) {
      if (ph.swing[s] < 0) {
        const double x = ph.from[s] - HeelSlide(ph.tau - ph.landed[s]);
        p.ankle[s] = RolledAnkle(s, x, ph.from_y[s], ph.pitch[s]) + ToeLift(s, ph.toe[s], 0, 0);
        p.foot_pitch[s] = ph.pitch[s];
        p.toe_flexion[s] = ph.toe[s] - std::max(0.0, ph.pitch[s]);  // the toes on the floor
      } else {
        // From the toe-off state (position, velocity, acceleration of the rolls) to the heel
        // strike's (landing: the slide's start), each coordinate a quintic; the toes flatten
        // back onto the foot.
        const double t0 = ph.lift[s], t1 = ph.strike[s], u = ph.swing[s];
        Vector3d v0, a0;
        Vector3d p0 = RolledAnkle(s, ph.from[s], ph.from_y[s], kToeOffPitch, kToeOffRate, 0, &v0, &a0);
        p0 += ToeLift(s, kToeOffToes, kToeOffRate, 0, &v0, &a0);  // (after: it adds to v0 and a0)
        const Vector3d p1 = RolledAnkle(s, ph.to[s] - HeelSlide(0), ph.to_y[s], kStrikePitch);
        const double v1[3] = {StrikeSpeed(), 0, 0}, a1[3] = {-2 * StrikeSpeed() / kHeelSlide, 0, 0};
        for (int k : {0, 2})
          p.ankle[s][k] = Quintic(t0, p0[k], v0[k], a0[k], t1, p1[k], v1[k], a1[k])(ph.tau);
        // y: at rest at both ends (the roll is in the sagittal plane); a cross-step's moves.
        p.ankle[s].y() = p0.y() == p1.y() ? p0.y() : Quintic(t0, p0.y(), 0, 0, t1, p1.y(), 0, 0)(ph.tau);
        const double w = u * (1 - u) * (1 - u);  // u³(1 − u)⁵ / its peak: a C2 lift, early
        p.ankle[s].z() += kClearance * u * w * w * (1 - u) / 0.0050291419;
        p.foot_pitch[s] = Quintic(t0, kToeOffPitch, kToeOffRate, 0, t1, kStrikePitch, 0, 0)(ph.tau);
        p.toe_flexion[s] = Quintic(t0, kToeOffToes - kToeOffPitch, 0, 0, t1, 0, 0, 0)(ph.tau);
      }
      const double sgn = s == 0 ? 1 : -1;  // each arm swings with the opposite leg
      p.arm_pitch[s] = -0.05 + 0.3 * active * sgn * std::cos(phase);
      p.elbow[s] = 0.15 + 0.15 * active;
    }
    p.trunk = {0.02 * active * std::sin(phase), 0.06 * active, -0.05 * active * std::cos(phase)};
    p.neck[0] = -0.06 * active;
    return p;
  }

  // Pelvis x and y such that the whole-body centre of mass is on its target: a fixed point
  // (the centre of mass moves by ~0.8 of the pelvis, the rest through the legs' IK), converged
  // to roundoff so that the poses can be differentiated numerically. With `highest`, the
  // pelvis height follows from the legs' reach on the way (HighestPelvis).
  void PlacePelvis(double tau, Posture* p, bool highest = false) const {
    const Eigen::Vector2d target(Smoothed(com_x_, tau), Smoothed(com_y_, tau));
    Eigen::Vector2d xy = target;
    VectorXd z;
    for (int it = 0; it < 200; ++it) {
      p->pelvis_pos.head<2>() = xy;
      if (highest) p->pelvis_pos.z() = HighestPelvis(*p);
      Build(*p, &z);
      biomech::CalcBodyPoses(m_, z, &kin_);
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      double mass = 0;
      for (int b = 0; b < m_.num_bodies(); ++b) {
        c += m_.bodies[b].mass * (kin_.p_WB[b] + kin_.R_WB[b] * m_.bodies[b].p_BG).head<2>();
        mass += m_.bodies[b].mass;
      }
      const Eigen::Vector2d step = target - c / mass;
      xy += step;
      if (step.cwiseAbs().maxCoeff() < 1e-15) break;
    }
    p->pelvis_pos.head<2>() = xy;
  }

  Posture PostureAt(double t) const override {
    int cycles = 0;
    Posture p = PostureAtTau(TauOf(t, &cycles));
    if (treadmill_ && !solving_) {  // from the belts' frame to the lab's
      const double shift = cycles * kCycleSteps * step_ - BeltDisplacement(t);
      p.pelvis_pos.x() += shift;
      for (Vector3d& a : p.ankle) a.x() += shift;
    }
    return p;
  }
  Posture PostureAtTau(double tau) const {
    Posture p = Shape(PhaseAtTau(tau));
    p.pelvis_pos.z() = Smoothed(height_, tau, kHeightSmoothing);
    PlacePelvis(tau, &p);
    return p;
  }

  // Highest pelvis (origin z) that keeps both legs within kReach; pelvis x, y and angles from p.
  double HighestPelvis(const Posture& p) const {
    const Eigen::Matrix3d R_WP = biomech::EulerZYX(p.pelvis_ang[0], p.pelvis_ang[1], p.pelvis_ang[2]);
    double z = INFINITY;
    for (int s = 0; s < 2; ++s) {
      const Vector3d hip = R_WP * g_.hip[s];
      const Eigen::Vector2d d = (p.pelvis_pos + hip - p.ankle[s]).head<2>();
      const double reach = kReach * (g_.L1[s] + g_.L2[s]);
      z = std::min(z, p.ankle[s].z() + std::sqrt(std::max(0.0, reach * reach - d.squaredNorm())) - hip.z());
    }
    return z;
  }

  // The pelvis height: below the highest that keeps every leg within its reach (HighestPelvis,
  // the pelvis placed with the centre of mass on target) and smooth. On the grid, the raw
  // limit h; then g lowered where its smoothed curve rises above h, until it stays below
  // (within 0.1 mm); PostureAt uses the smoothed g.
  void SolveHeight() {
    const size_t n = com_x_.size();
    std::vector<double> h(n);
    for (size_t i = 0; i < n; ++i) {
      const double tau = t_min_ + static_cast<double>(i) * kGrid;
      const Phase ph = PhaseAt(kBlendEnd + kPause + tau);
      Posture p = Shape(ph);
      PlacePelvis(tau, &p, true);
      h[i] = p.pelvis_pos.z();
    }
    height_ = h;
    for (int it = 0; it < 500; ++it) {
      double worst = 0;
      std::vector<double> g = height_;
      for (size_t i = 0; i < n; ++i) {
        const double over = Smoothed(g, t_min_ + static_cast<double>(i) * kGrid, kHeightSmoothing) - h[i];
        if (over > 0) height_[i] -= 1.5 * over;
        worst = std::max(worst, over);
      }
      if (worst < 1e-4) break;
    }
  }

  // Centre-of-pressure reference (x, y): heel to toe of the support foot in single support,
  // a smoothstep from one foot to the next in double support, between the mid-feet standing.
  Eigen::Vector2d CopReference(double tau) const {
    const double heel = -0.02 * foot_scale_, toe = 0.16 * foot_scale_, mid = 0.05 * foot_scale_;
    auto between = [&](double x) -> Eigen::Vector2d { return Eigen::Vector2d(x, 0.5 * (g_.hip[0].y() + g_.hip[1].y())); };
    struct Support {
      int side;
      double x, y;  // footprint
    };
    auto support = [&](int i) {   // the support foot of single support i (1-based)
      const int s = i % 2 ? 1 : 0;  // step i swings the right foot when i is odd
      const int j = s == 0 ? i / 2 : (i - 1) / 2;
      return Support{s, FootprintAfter(s, j), FootprintY(s, j)};
    };
    auto on = [&](const Support& f, double x) { return Eigen::Vector2d(x, f.y); };
    const double ds = kDS * kT;
    const Eigen::Vector2d end = between(FootprintAfter(0, steps_) + mid);
    if (tau < 0) return between(x0_ + mid);
    if (tau < ds) {
      const Support f = support(1);
      const double u = SmoothStep(tau / ds);
      return (1 - u) * between(x0_ + mid) + u * on(f, f.x + heel);
    }
    // Single support i from a = (i − 1 + kDS)·kT to b = i·kT, then double support to the next a.
    const int i = std::clamp(static_cast<int>(std::floor((tau - ds) / kT)) + 1, 1, steps_);
    const double a = (i - 1) * kT + ds, b = i * kT;
    const Support f = support(i);
    if (tau < b) return on(f, f.x + heel + (toe - heel) * std::max(0.0, tau - a) / (b - a));
    if (i == steps_) {
      const double u = SmoothStep((tau - b) / (3 * ds));
      return (1 - u) * on(f, f.x + toe) + u * end;
    }
    const Support next = support(i + 1);
    const double u = SmoothStep((tau - b) / ds);
    return (1 - u) * on(f, f.x + toe) + u * on(next, next.x + heel);
  }

  // The centre of mass as an inverted pendulum over the centre of pressure p, in x and y:
  // ẍ = (g + z̈) / z (x − p) with z the centre of mass' height (the pelvis' less 8 cm; constant
  // until the pelvis height is known), p the reference less cop_shift_, solved as a
  // boundary-value problem over the pass (standing at both ends), on a 5 ms grid.
  void SolveCenterOfMass() {
    t_min_ = -kPause;
    const double t_max = Pass();
    const int n = static_cast<int>(std::round((t_max - t_min_) / kGrid)) + 1;
    cop_shift_.resize(n, Eigen::Vector2d::Zero());
    std::vector<Eigen::Vector2d> p(n), x(n), d(n);
    std::vector<double> c(n);
    for (int i = 0; i < n; ++i) p[i] = CopReference(t_min_ + i * kGrid) - cop_shift_[i];
    // (x[i−1] − (2 + w² dt²) x[i] + x[i+1]) = −w² dt² p[i], x[0] = p[0], x[n−1] = p[n−1].
    std::vector<double> height(n, HeightForReach(kReach));
    if (!height_.empty())
      for (int i = 0; i < n; ++i) height[i] = Smoothed(height_, t_min_ + i * kGrid, kHeightSmoothing);
    x[0] = p[0], x[n - 1] = p[n - 1];
    c[0] = 0, d[0] = x[0];
    for (int i = 1; i < n - 1; ++i) {  // Thomas algorithm
      const double zdd = (height[i - 1] - 2 * height[i] + height[i + 1]) / (kGrid * kGrid);
      const double k2 = (9.81 + zdd) / (height[i] - 0.08) * kGrid * kGrid;
      const double diag = -(2 + k2) - c[i - 1];
      c[i] = 1 / diag;
      d[i] = (-k2 * p[i] - d[i - 1]) / diag;
    }
    for (int i = n - 2; i >= 1; --i) x[i] = d[i] - c[i] * x[i + 1];
    // Settle onto the standing positions over the pauses so that passes join in C2.
    com_x_.resize(n), com_y_.resize(n);
    for (int i = 0; i < n; ++i) {
      const double t = t_min_ + i * kGrid;
      const double w = SmoothStep((t - t_min_) / kPause) * (1 - SmoothStep((t - t_max + 0.7) / 0.7));
      const Eigen::Vector2d xi = (1 - w) * (t < 0.5 * (t_min_ + t_max) ? p[0] : p[n - 1]) + w * x[i];
      com_x_[i] = xi.x(), com_y_[i] = xi.y();
    }
  }

  // The motion's actual centre of pressure (the ground's wrench that the whole body's dynamics
  // need) against the reference, every 20 ms of the grid, interpolated between: added to
  // cop_shift_. (From 17 cm off the reference at worst to 3 cm after one such round.)
  void ShiftCenterOfPressure() {
    biomech::KinematicsWorkspace kin(m_);
    biomech::DynamicsWorkspace dyn(m_);
    VectorXd z, zd, zdd;
    const int n = static_cast<int>(com_x_.size()), stride = 4;
    std::vector<Eigen::Vector2d> error(n);
    for (int i = 0; i < n; i += stride) {
      const double tau = t_min_ + i * kGrid;
      PoseDerivatives(*this, kBlendEnd + kPause + tau, &z, &zd, &zdd);
      biomech::CalcBodyPoses(m_, z, &kin);
      biomech::CalcBodyVelocities(m_, zd, &kin);
      for (auto& w : dyn.external) w = biomech::BodyWrench();
      biomech::SolveInverseDynamics(m_, kin, zd, zdd, &dyn);
      const Vector3d O = kin.p_WB[0];
      const Vector3d cop = biomech::CalcCenterOfPressure(dyn.T.head<3>(), dyn.T.segment<3>(3), O,
                                                         Eigen::Matrix3d::Identity(), -O.z()).point;
      error[i] = cop.head<2>() - CopReference(tau);
    }
    for (int i = 0; i < n; ++i) {
      const int a = i / stride * stride, b = std::min(a + stride, (n - 1) / stride * stride);
      const double u = b > a ? static_cast<double>(i - a) / (b - a) : 0;
      cop_shift_[i] += (1 - u) * error[a] + u * error[b];
    }
  }

  // Kernel average of a grid with w = (1 − r²)⁶ over ±radius: C5 everywhere (the kernel
  // vanishes smoothly at its edges), so numerical derivatives of the poses stay exact.
  double Smoothed(const std::vector<double>& grid, double tau, double radius = 0.04) const {
    const int n = static_cast<int>(grid.size());
    const double s = (tau - t_min_) / kGrid, R = radius / kGrid;
    const int lo = std::max(0, static_cast<int>(std::ceil(s - R))),
              hi = std::min(n - 1, static_cast<int>(std::floor(s + R)));
    double sw = 0, sx = 0;
    for (int i = lo; i <= hi; ++i) {
      const double r2 = (i - s) * (i - s) / (R * R);
      if (r2 >= 1) continue;
      const double w = std::pow(1 - r2, 6);
      sw += w, sx += w * grid[i];
    }
    return sw > 0 ? sx / sw : grid[std::clamp(static_cast<int>(s), 0, n - 1)];
  }

 private:
  static constexpr double kGrid = 0.005;
  mutable biomech::KinematicsWorkspace kin_;  // Pose() is not thread-safe
  const bool treadmill_;
  const int steps_;
  // Of the steps' count, stored (not fused into later arithmetic: the overground gait's
  // roundings as when the count was a compile-time constant): the pass's length, walking's end.
  const double pass_ = (steps_ + 2) * kT, walk_end_ = (steps_ + kDS) * kT;
  bool solving_ = true;    // in the constructor: the belts' frame, no repeats
  double belt_offset_ = 0;  // m: centres the treadmill's subject
  double step_, x0_, foot_scale_, t_min_ = 0;
  double travel_ = 0;                   // m, the pass's: the standing pelvis's x from start to end
  VectorXd end_z_, start_z_;            // overground: the pass's end, its start moved by travel_
  Eigen::Vector2d end_pelvis_{0, 0};    // the pelvis standing at the pass's end
  Vector3d mtp_[2], heel_[2];  // foot frame
  std::vector<double> com_x_, com_y_, height_;
  std::vector<Eigen::Vector2d> cop_shift_;
};

}  // namespace

std::unique_ptr<Motion> MakeMotion(MotionKind kind, const Model& model) {
  switch (kind) {
    case MotionKind::kSquat: return std::make_unique<Squat>(model);
    case MotionKind::kGait: return std::make_unique<Gait>(model);
    case MotionKind::kTreadmill: return std::make_unique<Gait>(model, true);
    case MotionKind::kJump: return std::make_unique<Jump>(model);
  }
  return nullptr;
}

}  // namespace myolive::vlab
