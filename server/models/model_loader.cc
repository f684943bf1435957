#include "server/models/model_loader.h"

#include "server/biomech/body_parameters.h"
#include "server/biomech/inverse_dynamics.h"

#include <google/protobuf/util/json_util.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace myolive::models {

extern const char kDefaultModelJson[];    // generated from fullbody18.json
extern const char kDefaultMusclesJson[];  // generated from gait2392_muscles.json

namespace {

using biomech::BodyIndex;
using biomech::JointType;
using google::protobuf::RepeatedField;

// Largest magnitude accepted for a length (m) or mass (kg): catches unit mix-ups (mm) and junk.
constexpr double kMaxLength = 100.0;
constexpr double kMaxMass = 1e4;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw ModelError(where + ": " + what);
}

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void CheckFinite(const std::string& where, double v, double max_abs) {
  if (!std::isfinite(v)) Fail(where, "must be a finite number, got " + Num(v));
  if (std::abs(v) > max_abs)
    Fail(where, "magnitude " + Num(v) + " exceeds " + Num(max_abs) + " (wrong units?)");
}

Eigen::Vector3d Vec3(const std::string& where, const RepeatedField<double>& f,
                     double max_abs = kMaxLength) {
  if (f.size() != 3) Fail(where, "expected 3 values, got " + std::to_string(f.size()));
  for (int i = 0; i < 3; ++i) CheckFinite(where + "[" + std::to_string(i) + "]", f[i], max_abs);
  return {f[0], f[1], f[2]};
}

JointType ToJointType(const std::string& where, v1::Joint::Type t) {
  switch (t) {
    case v1::Joint::FREE: return JointType::kFree;
    case v1::Joint::SPHERICAL: return JointType::kSpherical;
    case v1::Joint::UNIVERSAL: return JointType::kUniversal;
    case v1::Joint::REVOLUTE: return JointType::kRevolute;
    default: Fail(where, "joint type must be FREE, SPHERICAL, UNIVERSAL or REVOLUTE");
  }
}

int NumAxes(JointType t) {
  return t == JointType::kUniversal ? 2 : t == JointType::kRevolute ? 1 : 0;
}

std::string DefaultCoordinateName(const std::string& body, JointType t, int i) {
  static const char* kFree[] = {"tx", "ty", "tz", "alpha", "beta", "gamma"};
  static const char* kSph[] = {"alpha", "beta", "gamma"};
  if (t == JointType::kFree) return body + "_" + kFree[i];
  if (t == JointType::kSpherical) return body + "_" + kSph[i];
  return body + "_q" + std::to_string(i);
}

void CheckName(const std::string& where, const std::string& name) {
  if (name.empty()) Fail(where, "name must not be empty");
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      Fail(where, "name " + Quoted(name) + " may hold only letters, digits, '_', '-', '.'");
}

biomech::Shape ToShape(const std::string& where, const v1::Shape& s) {
  biomech::Shape out;
  switch (s.kind()) {
    case v1::Shape::CAPSULE:
      out.kind = biomech::Shape::Kind::kCapsule;
      out.from = Vec3(where + ".from", s.from());
      out.to = Vec3(where + ".to", s.to());
      CheckFinite(where + ".radius", s.radius(), kMaxLength);
      if (s.radius() <= 0) Fail(where + ".radius", "must be positive");
      out.radius = s.radius();
      break;
    case v1::Shape::ELLIPSOID:
      out.kind = biomech::Shape::Kind::kEllipsoid;
      out.from = Vec3(where + ".from", s.from());
      out.radii = Vec3(where + ".radii", s.radii());
      if ((out.radii.array() <= 0).any()) Fail(where + ".radii", "must be positive");
      break;
    default: break;  // no shape: drawn as a joint sphere only
  }
  return out;
}

struct BodyBuild {
  biomech::Body body;
  std::vector<std::string> coordinate_names;
  std::string parent_name;
};

// Validates the bodies and returns them ordered parents first (file order where it allows).
std::vector<BodyBuild> BuildBodies(const v1::ModelSpec& spec) {
  const int n = spec.bodies_size();
  if (n == 0) Fail("bodies", "the model has no bodies");
  const int nk = static_cast<int>(spec.scale_factor_count());
  std::map<std::string, int> index;
  std::vector<BodyBuild> in(n);
  for (int i = 0; i < n; ++i) {
    const v1::Body& b = spec.bodies(i);
    std::string where = "bodies[" + std::to_string(i) + "]";
    CheckName(where + ".name", b.name());
    where += " " + Quoted(b.name());
    if (!index.emplace(b.name(), i).second) Fail(where, "duplicate body name");
    BodyBuild& out = in[i];
    biomech::Body& B = out.body;
    B.name = b.name();
    B.label = b.label().empty() ? b.name() : b.label();
    out.parent_name = b.parent();
    if (!b.has_joint()) Fail(where, "joint is missing");
    B.joint = ToJointType(where + ".joint.type", b.joint().type());
    B.joint_name = b.joint().name().empty() ? b.name() + "_joint" : b.joint().name();
    const bool root = b.parent().empty();
    if (B.joint == JointType::kFree && !root)
      Fail(where + ".joint.type", "FREE is allowed only for the root body (no parent)");
    if (!(root && B.joint == JointType::kFree))
      B.p_PJ_ref = Vec3(where + ".joint.location", b.joint().location());
    else if (b.joint().location_size() != 0)
      B.p_PJ_ref = Vec3(where + ".joint.location", b.joint().location());
    const int na = NumAxes(B.joint);
    if (b.joint().axes_size() != na)
      Fail(where + ".joint.axes", "a " + v1::Joint::Type_Name(b.joint().type()) + " joint needs " +
                                      std::to_string(na) + " axes, got " +
                                      std::to_string(b.joint().axes_size()));
    for (int a = 0; a < na; ++a) {
      const std::string w = where + ".joint.axes[" + std::to_string(a) + "].xyz";
      const Eigen::Vector3d v = Vec3(w, b.joint().axes(a).xyz());
      if (v.norm() < 1e-9) Fail(w, "axis must not be zero");
      B.axis[a] = v.normalized();
    }
    if (na == 2 && std::abs(B.axis[0].dot(B.axis[1])) > 1.0 - 1e-9)
      Fail(where + ".joint.axes", "the two axes of a universal joint must not be parallel");
    B.num_dofs = biomech::NumCoordinates(B.joint);
    const auto& names = b.joint().coordinate_names();
    if (!names.empty() && names.size() != B.num_dofs)
      Fail(where + ".joint.coordinate_names",
           "expected " + std::to_string(B.num_dofs) + " names, got " + std::to_string(names.size()));
    for (int c = 0; c < B.num_dofs; ++c) {
      out.coordinate_names.push_back(names.empty() ? DefaultCoordinateName(b.name(), B.joint, c)
                                                   : names[c]);
      CheckName(where + ".joint.coordinate_names[" + std::to_string(c) + "]",
                out.coordinate_names.back());
    }
    CheckFinite(where + ".mass", b.mass(), kMaxMass);
    if (b.mass() <= 0) Fail(where + ".mass", "must be positive, got " + Num(b.mass()));
    B.mass_ref = B.mass = b.mass();
    B.p_BG_ref = B.p_BG = Vec3(where + ".com", b.com());
    const auto& I = b.inertia();
    if (I.size() != 3 && I.size() != 6)
      Fail(where + ".inertia", "expected 3 or 6 values (Ixx Iyy Izz [Ixy Ixz Iyz]), got " +
                                   std::to_string(I.size()));
    for (int c = 0; c < I.size(); ++c)
      CheckFinite(where + ".inertia[" + std::to_string(c) + "]", I[c], kMaxMass);
    Eigen::Matrix3d T = Eigen::Vector3d(I[0], I[1], I[2]).asDiagonal();
    if (I.size() == 6) {
      T(0, 1) = T(1, 0) = I[3];
      T(0, 2) = T(2, 0) = I[4];
      T(1, 2) = T(2, 1) = I[5];
    }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(T).eigenvalues();
    if (ev.minCoeff() <= 0) Fail(where + ".inertia", "must be positive definite");
    // 5 % slack for rounding in published tables: Table 3's toes have 34 + 16 < 51 (×1e-6).
    if (ev[0] + ev[1] < ev[2] * (1 - 0.05))
      Fail(where + ".inertia", "principal moments violate the triangle inequality");
    B.I_BG_ref = B.I_BG = T;
    if (nk == 0) {
      if (b.scale_size() != 0) Fail(where + ".scale", "the model declares no scale factors");
    } else {
      if (b.scale_size() != 3)
        Fail(where + ".scale", "expected 3 scale axes (x, y, z), got " +
                                   std::to_string(b.scale_size()));
      for (int a = 0; a < 3; ++a) {
        const std::string w = where + ".scale[" + std::to_string(a) + "].factors";
        const auto& f = b.scale(a).factors();
        if (f.empty() || f.size() > 4)
          Fail(w, "expected 1 to 4 scale-factor indices, got " + std::to_string(f.size()));
        B.scale[a].count = f.size();
        for (int c = 0; c < f.size(); ++c) {
          if (f[c] < 1 || static_cast<int>(f[c]) > nk)
            Fail(w, "index " + std::to_string(f[c]) + " is outside 1.." + std::to_string(nk));
          B.scale[a].factor[c] = static_cast<int>(f[c]) - 1;
        }
      }
    }
    B.shape = ToShape(where + ".shape", b.shape());
  }
  // Resolve parents; exactly one root; no cycles.
  std::vector<int> parent(n, -1);
  int roots = 0;
  for (int i = 0; i < n; ++i) {
    if (in[i].parent_name.empty()) {
      ++roots;
      continue;
    }
    auto it = index.find(in[i].parent_name);
    if (it == index.end())
      Fail("bodies[" + std::to_string(i) + "] " + Quoted(in[i].body.name) + ".parent",
           "unknown parent " + Quoted(in[i].parent_name));
    parent[i] = it->second;
  }
  for (int i = 0; i < n; ++i) {
    std::vector<int> seen;
    for (int a = i; a >= 0; a = parent[a]) {
      if (std::find(seen.begin(), seen.end(), a) != seen.end()) {
        std::string chain;
        for (int s : seen) chain += in[s].body.name + " → ";
        Fail("bodies", "cycle in the parent chain: " + chain + in[a].body.name);
      }
      seen.push_back(a);
    }
  }
  if (roots != 1)
    Fail("bodies", "expected exactly one root body (without parent), got " + std::to_string(roots));
  // Depth-first order from the root, children in file order.
  std::vector<BodyBuild> out;
  std::vector<int> new_index(n, -1);
  std::vector<int> stack;
  for (int i = 0; i < n; ++i)
    if (parent[i] < 0) stack.push_back(i);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    new_index[i] = static_cast<int>(out.size());
    out.push_back(in[i]);
    out.back().body.parent = BodyIndex(parent[i] < 0 ? -1 : new_index[parent[i]]);
    for (int c = n - 1; c >= 0; --c)
      if (parent[c] == i) stack.push_back(c);
  }
  return out;
}

std::vector<biomech::Marker> BuildMarkers(const biomech::Model& model,
                                          const v1::MarkerProtocol& p, const std::string& where0) {
  std::vector<biomech::Marker> out;
  std::set<std::string> names;
  for (int i = 0; i < p.markers_size(); ++i) {
    const v1::Marker& m = p.markers(i);
    std::string where = where0 + ".markers[" + std::to_string(i) + "]";
    CheckName(where + ".name", m.name());
    where += " " + Quoted(m.name());
    if (!names.insert(m.name()).second) Fail(where, "duplicate marker name");
    biomech::Marker M;
    M.name = m.name();
    M.landmark = m.landmark();
    M.body = model.FindBody(m.body());
    if (M.body < 0) Fail(where + ".body", "unknown body " + Quoted(m.body()));
    M.p_BM_ref = M.p_BM = Vec3(where + ".location", m.location());
    CheckFinite(where + ".sigma", m.sigma(), kMaxLength);
    if (m.sigma() < 0) Fail(where + ".sigma", "must not be negative");
    M.sigma = m.sigma();
    M.placement_free = m.placement_free();
    out.push_back(std::move(M));
  }
  return out;
}

std::vector<double> Values(const RepeatedField<double>& f, const std::string& where, double max_abs) {
  std::vector<double> v(f.begin(), f.end());
  for (size_t i = 0; i < v.size(); ++i) CheckFinite(where + "[" + std::to_string(i) + "]", v[i], max_abs);
  return v;
}

biomech::CubicSpline BuildSpline(const v1::Spline& s, const std::string& where) {
  if (s.knots_size() == 0) Fail(where, "a moving point needs splines for x, y and z");
  if (s.knots_size() != s.values_size())
    Fail(where, std::to_string(s.knots_size()) + " knots but " + std::to_string(s.values_size()) +
                    " values");
  try {
    return biomech::MakeCubicSpline(Values(s.knots(), where + ".knots", 100.0),
                                    Values(s.values(), where + ".values", kMaxLength));
  } catch (const std::invalid_argument& e) {
    Fail(where, e.what());
  }
}

// Muscles, their path points and the actuated efforts; every muscle may cross only spherical
// and revolute joints (muscles.h).
void BuildMuscles(const v1::ModelSpec& spec, biomech::Model* model) {
  std::set<std::string> names;
  for (int i = 0; i < spec.muscles_size(); ++i) {
    const v1::Muscle& mu = spec.muscles(i);
    std::string where = "muscles[" + std::to_string(i) + "]";
    CheckName(where + ".name", mu.name());
    where += " " + Quoted(mu.name());
    if (!names.insert(mu.name()).second) Fail(where, "duplicate muscle name");
    CheckFinite(where + ".max_isometric_force", mu.max_isometric_force(), 1e6);
    if (mu.max_isometric_force() <= 0) Fail(where + ".max_isometric_force", "must be positive");
    if (mu.path_size() < 2) Fail(where + ".path", "needs at least 2 points");
    biomech::Muscle M{mu.name(), mu.max_isometric_force(),
                      static_cast<int>(model->muscle_points.size()), mu.path_size()};
    int fixed = 0, prev_body = -1;
    for (int p = 0; p < mu.path_size(); ++p) {
      const v1::PathPoint& pp = mu.path(p);
      const std::string w = where + ".path[" + std::to_string(p) + "]";
      biomech::MusclePoint P;
      P.body = model->FindBody(pp.body());
      if (P.body < 0) Fail(w + ".body", "unknown body " + Quoted(pp.body()));
      const bool moving = pp.has_x() || pp.has_y() || pp.has_z();
      P.conditional = pp.range_size() != 0;
      if (moving || P.conditional) {
        P.joint_body = BodyIndex();
        for (int b = 0; b < model->num_bodies(); ++b)
          if (model->bodies[b].joint_name == pp.joint()) P.joint_body = BodyIndex(b);
        if (P.joint_body < 0) Fail(w + ".joint", "unknown joint " + Quoted(pp.joint()));
        if (model->bodies[P.joint_body].joint != JointType::kSpherical)
          Fail(w + ".joint", "the flexion angle is defined for spherical joints only");
      } else if (!pp.joint().empty()) {
        Fail(w + ".joint", "only conditional (range) and moving (x, y, z) points name a joint");
      }
      if (P.conditional) {
        if (pp.range_size() != 2) Fail(w + ".range", "expected [min, max] in rad");
        P.range_min = pp.range(0), P.range_max = pp.range(1);
        CheckFinite(w + ".range[0]", P.range_min, 100), CheckFinite(w + ".range[1]", P.range_max, 100);
        if (P.range_min > P.range_max) Fail(w + ".range", "min exceeds max");
      }
      if (moving) {
        if (P.conditional) Fail(w, "a point is either conditional or moving, not both");
        if (pp.location_size() != 0) Fail(w + ".location", "a moving point has splines instead");
        P.moving = true;
        P.spline = {BuildSpline(pp.x(), w + ".x"), BuildSpline(pp.y(), w + ".y"),
                    BuildSpline(pp.z(), w + ".z")};
      } else {
        P.p_B_ref = P.p_B = Vec3(w + ".location", pp.location());
      }
      if (!P.conditional) ++fixed;
      // The joints between consecutive points must be spherical or revolute.
      if (prev_body >= 0) {
        int a = prev_body, b = P.body;
        auto depth = [&](int x) { int d = 0; for (; model->bodies[x].parent >= 0; x = model->bodies[x].parent) ++d; return d; };
        while (a != b) {
          int& c = depth(a) >= depth(b) ? a : b;
          const JointType t = model->bodies[c].joint;
          if (t != JointType::kSpherical && t != JointType::kRevolute)
            Fail(w, "the path crosses joint " + Quoted(model->bodies[c].joint_name) +
                        ", which is neither spherical nor revolute");
          c = model->bodies[c].parent;
        }
      }
      prev_body = P.body;
      model->muscle_points.push_back(std::move(P));
    }
    if (fixed < 2) Fail(where + ".path", "needs at least 2 points that are always active");
    model->muscles.push_back(std::move(M));
  }
  const std::vector<std::string> efforts = biomech::EffortNames(*model);
  std::set<int> seen;
  for (int i = 0; i < spec.actuated_efforts_size(); ++i) {
    const std::string w = "actuated_efforts[" + std::to_string(i) + "]";
    const auto it = std::find(efforts.begin(), efforts.end(), spec.actuated_efforts(i));
    if (it == efforts.end()) Fail(w, "no effort named " + Quoted(spec.actuated_efforts(i)));
    const int k = static_cast<int>(it - efforts.begin());
    if (model->bodies[model->dof_body[k]].parent < 0) Fail(w, "the root's residual is not actuated");
    if (!seen.insert(k).second) Fail(w, "duplicate");
    model->actuated_efforts.push_back(k);
  }
  if (!model->muscles.empty() && model->actuated_efforts.empty())
    Fail("actuated_efforts", "a model with muscles must name the efforts they supply");
}

// Builds everything but the markers.
biomech::Model BuildSkeleton(const v1::ModelSpec& spec) {
  biomech::Model model;
  model.name = spec.name();
  model.version = spec.version();
  model.num_scale_factors = static_cast<int>(spec.scale_factor_count());
  if (model.num_scale_factors > 1000) Fail("scale_factor_count", "at most 1000");
  std::set<std::string> dof_names;
  for (BodyBuild& bb : BuildBodies(spec)) {
    bb.body.first_dof = model.num_dofs;
    model.num_dofs += bb.body.num_dofs;
    for (const std::string& c : bb.coordinate_names) {
      if (!dof_names.insert(c).second)
        Fail("bodies " + Quoted(bb.body.name) + ".joint.coordinate_names",
             "duplicate coordinate name " + Quoted(c));
      model.dof_names.push_back(c);
      model.dof_body.push_back(BodyIndex(model.num_bodies()));
    }
    model.bodies.push_back(std::move(bb.body));
  }
  if (spec.gravity_size() != 0) model.gravity = Vec3("gravity", spec.gravity(), 1e3);
  for (int i = 0; i < spec.force_plates_size(); ++i) {
    const v1::ForcePlate& f = spec.force_plates(i);
    const std::string where = "force_plates[" + std::to_string(i) + "]";
    biomech::ForcePlate P;
    P.name = f.name().empty() ? "plate" + std::to_string(i + 1) : f.name();
    if (f.corners_size() != 12)
      Fail(where + ".corners", "expected 12 values (4 corners × xyz), got " +
                                   std::to_string(f.corners_size()));
    for (int c = 0; c < 4; ++c) {
      RepeatedField<double> v(f.corners().begin() + 3 * c, f.corners().begin() + 3 * c + 3);
      P.corners[c] = Vec3(where + ".corners[corner " + std::to_string(c + 1) + "]", v);
    }
    const Eigen::Vector3d ex = (P.corners[0] - P.corners[1]) + (P.corners[3] - P.corners[2]);
    const Eigen::Vector3d ey = (P.corners[0] - P.corners[3]) + (P.corners[1] - P.corners[2]);
    if (ex.cross(ey).norm() < 1e-6) Fail(where + ".corners", "the corners enclose no area");
    P.origin = Vec3(where + ".origin", f.origin());
    model.force_plates.push_back(P);
  }
  for (int i = 0; i < spec.feet_size(); ++i) {
    const int b = model.FindBody(spec.feet(i)).value;
    if (b < 0) Fail("feet[" + std::to_string(i) + "]", "unknown body " + Quoted(spec.feet(i)));
    model.feet.push_back(BodyIndex(b));
  }
  BuildMuscles(spec, &model);
  model.k = Eigen::VectorXd::Ones(model.num_scale_factors);
  return model;
}

const v1::MarkerProtocol* FindProtocol(const v1::ModelSpec& spec, std::string_view name) {
  for (const auto& p : spec.protocols())
    if (p.name() == name) return &p;
  return nullptr;
}

std::string ProtocolNames(const v1::ModelSpec& spec) {
  std::string s;
  for (const auto& p : spec.protocols()) s += (s.empty() ? "" : ", ") + p.name();
  return s.empty() ? "none" : s;
}

template <class Msg>
Msg ParseJson(std::string_view json, std::string_view source, const char* what) {
  Msg msg;
  google::protobuf::util::JsonParseOptions opt;
  opt.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &msg, opt);
  if (!status.ok())
    throw ModelError(std::string(source) + ": not a valid " + what + ": " +
                     std::string(status.message()));
  return msg;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ModelError(path + ": cannot open file");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

v1::ModelSpec ParseModelSpecJson(std::string_view json, std::string_view source) {
  return ParseJson<v1::ModelSpec>(json, source, "model file (myolive.v1.ModelSpec JSON)");
}

v1::MarkerProtocol ParseProtocolJson(std::string_view json, std::string_view source) {
  return ParseJson<v1::MarkerProtocol>(json, source,
                                       "marker protocol (myolive.v1.MarkerProtocol JSON)");
}

v1::ModelSpec LoadModelSpecFile(const std::string& path) {
  return ParseModelSpecJson(ReadFile(path), path);
}

const v1::ModelSpec& DefaultModelSpec() {
  static const v1::ModelSpec spec = [] {
    v1::ModelSpec s = ParseModelSpecJson(kDefaultModelJson, "<default model>");
    const v1::MuscleSet muscles = ParseMuscleSetJson(kDefaultMusclesJson, "<default muscles>");
    for (const auto& m : muscles.muscles()) *s.add_muscles() = m;
    return s;
  }();
  return spec;
}

v1::MuscleSet ParseMuscleSetJson(std::string_view json, std::string_view source) {
  return ParseJson<v1::MuscleSet>(json, source, "muscle set (myolive.v1.MuscleSet JSON)");
}

void ValidateModelSpec(const v1::ModelSpec& spec) {
  const biomech::Model model = BuildSkeleton(spec);
  std::set<std::string> names;
  for (int i = 0; i < spec.protocols_size(); ++i) {
    const std::string where = "protocols[" + std::to_string(i) + "]";
    CheckName(where + ".name", spec.protocols(i).name());
    if (!names.insert(spec.protocols(i).name()).second)
      Fail(where, "duplicate protocol name " + Quoted(spec.protocols(i).name()));
    BuildMarkers(model, spec.protocols(i), where + " " + Quoted(spec.protocols(i).name()));
  }
  if (!spec.default_protocol().empty() && !FindProtocol(spec, spec.default_protocol()))
    Fail("default_protocol", "no protocol named " + Quoted(spec.default_protocol()) +
                                 " (have: " + ProtocolNames(spec) + ")");
}

namespace {
biomech::Model BuildValidated(const v1::ModelSpec& spec, const v1::MarkerProtocol& protocol) {
  biomech::Model model = BuildSkeleton(spec);
  model.protocol = protocol.name();
  model.markers = BuildMarkers(model, protocol, "protocol " + Quoted(protocol.name()));
  biomech::ApplyScaleFactors(model.k, &model);
  biomech::ScaleBodySegmentParameters(0, &model);  // reference values, made physical
  return model;
}
}  // namespace

biomech::Model BuildModel(const v1::ModelSpec& spec, const v1::MarkerProtocol& protocol) {
  ValidateModelSpec(spec);
  return BuildValidated(spec, protocol);
}

biomech::Model BuildModel(const v1::ModelSpec& spec, std::string_view protocol) {
  ValidateModelSpec(spec);
  const std::string name(protocol.empty() ? spec.default_protocol() : protocol);
  if (name.empty()) return BuildValidated(spec, v1::MarkerProtocol());
  const v1::MarkerProtocol* p = FindProtocol(spec, name);
  if (!p)
    throw ModelError("protocol " + Quoted(name) + " is not in model " + Quoted(spec.name()) +
                     " (have: " + ProtocolNames(spec) + ")");
  return BuildValidated(spec, *p);
}

biomech::Model BuildModelWithProtocolArg(const v1::ModelSpec& spec, const std::string& arg) {
  if (!arg.empty() && std::filesystem::is_regular_file(arg))
    return BuildModel(spec, ParseProtocolJson(ReadFile(arg), arg));
  return BuildModel(spec, std::string_view(arg));
}

}  // namespace myolive::models
