#include "server/models/osim_import.h"

#include <pugixml.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "server/biomech/kinematics.h"

namespace myolive::models {

namespace {

using Vec3 = Eigen::Vector3d;

struct Context {
  std::string file;
  [[noreturn]] void Fail(const pugi::xml_node& n, const std::string& what) const {
    std::string where;
    for (pugi::xml_node p = n; p && p.type() == pugi::node_element; p = p.parent()) {
      std::string part = p.name();
      if (p.attribute("name")) part += "[" + std::string(p.attribute("name").value()) + "]";
      where = where.empty() ? part : part + "/" + where;
    }
    throw ImportError(file + ": " + where + ": " + what);
  }
};

std::vector<double> Numbers(const Context& cx, const pugi::xml_node& n) {
  std::istringstream in(n.text().get());
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(d))
      cx.Fail(n, "not a finite number: '" + tok + "'");
    v.push_back(d);
  }
  return v;
}

Vec3 Vector(const Context& cx, const pugi::xml_node& parent, const char* child) {
  const pugi::xml_node n = parent.child(child);
  if (!n) cx.Fail(parent, std::string("missing <") + child + ">");
  const std::vector<double> v = Numbers(cx, n);
  if (v.size() != 3) cx.Fail(n, "expected 3 numbers");
  return {v[0], v[1], v[2]};
}

// A function of one coordinate: Constant, LinearFunction or SimmSpline, as knots and values of a
// spline (a constant: one knot; linear: two knots far apart).
struct Function {
  std::vector<double> knots, values;
  double operator()(double q) const { return biomech::MakeCubicSpline(knots, values).Value(q); }
};

Function ReadFunction(const Context& cx, const pugi::xml_node& holder) {
  pugi::xml_node fn;  // the one element that is neither <coordinates> nor <axis>
  for (pugi::xml_node c : holder.children())
    if (c.type() == pugi::node_element && std::string(c.name()) != "coordinates" &&
        std::string(c.name()) != "axis")
      fn = c;
  if (!fn) cx.Fail(holder, "missing its function");
  const std::string kind = fn.name();
  Function out;
  if (kind == "Constant") {
    out.knots = {0.0};
    out.values = {fn.child("value").text().as_double()};
  } else if (kind == "LinearFunction") {
    const std::vector<double> c = Numbers(cx, fn.child("coefficients"));
    if (c.size() != 2) cx.Fail(fn, "expected 2 coefficients");
    out.knots = {-1.0, 1.0};
    out.values = {c[1] - c[0], c[1] + c[0]};
  } else if (kind == "SimmSpline") {
    out.knots = Numbers(cx, fn.child("x"));
    out.values = Numbers(cx, fn.child("y"));
    try {
      (void)biomech::MakeCubicSpline(out.knots, out.values);
    } catch (const std::invalid_argument& e) {
      cx.Fail(fn, e.what());
    }
  } else {
    cx.Fail(fn, "unsupported function type <" + kind + "> (Constant, LinearFunction, SimmSpline)");
  }
  return out;
}

struct OsimJoint {
  std::string name, parent_body, child_body;
  Vec3 child_origin_in_parent = Vec3::Zero();  // at the default pose
};

std::string SocketBody(const Context& cx, const pugi::xml_node& n, const char* socket) {
  const std::string s = n.child(socket).text().get();
  const std::string prefix = "/bodyset/";
  if (s.rfind(prefix, 0) == 0) return s.substr(prefix.size());
  if (s == "/ground") return "ground";
  cx.Fail(n, std::string("<") + socket + "> '" + s +
                 "' is not a body (/bodyset/NAME); OpenSim 4 format expected");
}

// Joints of the model at its default pose: the child's origin in the parent body's frame.
std::map<std::string, OsimJoint> ReadJoints(const Context& cx, const pugi::xml_node& model) {
  std::map<std::string, OsimJoint> joints;
  std::map<std::string, double> defaults;
  for (pugi::xml_node j : model.child("JointSet").child("objects").children()) {
    if (j.type() != pugi::node_element) continue;
    OsimJoint J;
    J.name = j.attribute("name").value();
    std::map<std::string, std::pair<std::string, Vec3>> frames;  // offset frame → body, translation
    for (pugi::xml_node f : j.child("frames").children("PhysicalOffsetFrame")) {
      if (Vector(cx, f, "orientation").norm() != 0)
        cx.Fail(f, "rotated joint frames are not supported by this importer");
      frames[f.attribute("name").value()] = {SocketBody(cx, f, "socket_parent"), Vector(cx, f, "translation")};
    }
    auto frame = [&](const char* socket) {
      const std::string name = j.child(socket).text().get();
      const auto it = frames.find(name);
      if (it == frames.end()) cx.Fail(j, std::string("<") + socket + "> '" + name + "' is not one of its frames");
      return it->second;
    };
    const auto [parent, p_offset] = frame("socket_parent_frame");
    const auto [child, c_offset] = frame("socket_child_frame");
    if (c_offset.norm() != 0) cx.Fail(j, "a child frame offset from the body origin is not supported");
    J.parent_body = parent, J.child_body = child;
    for (pugi::xml_node c : j.child("coordinates").children("Coordinate"))
      defaults[c.attribute("name").value()] = c.child("default_value").text().as_double();
    J.child_origin_in_parent = p_offset;
    for (pugi::xml_node t : j.child("SpatialTransform").children("TransformAxis")) {
      const std::string axis_name = t.attribute("name").value();
      const std::string coordinate = t.child("coordinates").text().get();
      const Function f = ReadFunction(cx, t);
      const double q = coordinate.empty() ? 0.0 : defaults[coordinate];
      const double value = f(q);
      if (axis_name.rfind("translation", 0) == 0) {
        J.child_origin_in_parent += value * Vector(cx, t, "axis");
      } else if (value != 0) {
        cx.Fail(t, "the default pose must have no rotation");
      }
    }
    joints[J.name] = J;
  }
  return joints;
}

// OpenSim axes (x forward, y up, z right) to ours (x forward, y left, z up).
Vec3 ToOurAxes(const Vec3& v) { return {v.x(), -v.z(), v.y()}; }

struct Similarity {
  Vec3 from_os, from_ours;  // OpenSim default-pose position (ground), our position in the body frame
  double s = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 Map(const Vec3& p_ground_os) const { return from_ours + s * R * ToOurAxes(p_ground_os - from_os); }
};

}  // namespace

OsimImportOptions Gait2392Mapping() {
  OsimImportOptions o;
  for (const char* side : {"r", "l"}) {
    const std::string s = std::string("_") + side;
    o.bodies.push_back({"femur" + s, "thigh" + s, "hip" + s, "knee" + s, "hip" + s, "knee" + s, ""});
    o.bodies.push_back({"tibia" + s, "shank" + s, "knee" + s, "ankle" + s, "knee" + s, "ankle" + s, ""});
    o.bodies.push_back({"talus" + s, "foot" + s, "ankle" + s, "mtp" + s, "ankle" + s, "toe" + s, ""});
    o.bodies.push_back({"calcn" + s, "foot" + s, "ankle" + s, "mtp" + s, "ankle" + s, "toe" + s, ""});
    o.bodies.push_back({"toes" + s, "toes" + s, "mtp" + s, "mtp" + s, "toe" + s, "toe" + s, "calcn" + s});
    o.coordinates.push_back({"knee_angle" + s, "knee" + s});
    o.coordinates.push_back({"hip_flexion" + s, "hip" + s});
  }
  o.bodies.insert(o.bodies.begin(), {"pelvis", "pelvis", "hip_l", "hip_r", "hip_l", "hip_r", ""});
  return o;
}

v1::MuscleSet ImportOsimMuscles(const std::string& path, const biomech::Model& model,
                                const OsimImportOptions& options, OsimImportReport* report) {
  Context cx{path};
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_file(path.c_str());
  if (!parsed)
    throw ImportError(path + ": not readable XML at byte " + std::to_string(parsed.offset) + ": " +
                      parsed.description());
  const pugi::xml_node root = doc.child("OpenSimDocument").child("Model");
  if (!root) throw ImportError(path + ": no <OpenSimDocument><Model>: not an OpenSim model file");
  const std::map<std::string, OsimJoint> joints = ReadJoints(cx, root);

  // Default-pose positions of the OpenSim bodies' origins in ground.
  std::map<std::string, Vec3> origin{{"ground", Vec3::Zero()}};
  for (size_t pass = 0; pass < joints.size(); ++pass)
    for (const auto& [name, J] : joints)
      if (origin.count(J.parent_body)) origin[J.child_body] = origin[J.parent_body] + J.child_origin_in_parent;
  auto os_joint_centre = [&](const std::string& joint) {
    const auto it = joints.find(joint);
    if (it == joints.end()) throw ImportError(path + ": the mapping names joint '" + joint + "', which the file lacks");
    return origin.at(it->second.child_body);
  };
  // Ours, in the reference pose (z = 0: every body's axes are the world's).
  biomech::KinematicsWorkspace kin(model);
  biomech::CalcBodyPoses(model, Eigen::VectorXd::Zero(model.num_dofs), &kin);
  auto our_joint_centre = [&](const std::string& joint) {
    for (int b = 0; b < model.num_bodies(); ++b)
      if (model.bodies[b].joint_name == joint) return kin.p_WB[b];
    throw ImportError("the mapping names joint '" + joint + "', which model " + model.name + " lacks");
  };

  std::map<std::string, Similarity> maps;  // by OpenSim body
  std::map<std::string, std::string> our_body;
  for (const BodyMapping& m : options.bodies) {
    const int b = model.FindBody(m.body).value;
    if (b < 0) throw ImportError("the mapping names body '" + m.body + "', which model " + model.name + " lacks");
    Similarity S;
    S.from_os = os_joint_centre(m.osim_from);
    S.from_ours = our_joint_centre(m.our_from) - kin.p_WB[b];
    if (!m.like_body.empty()) {
      const Similarity& like = maps.at(m.like_body);
      S.s = like.s, S.R = like.R;
    } else {
      const Vec3 os = ToOurAxes(os_joint_centre(m.osim_to) - S.from_os);
      const Vec3 ours = our_joint_centre(m.our_to) - our_joint_centre(m.our_from);
      if (os.norm() < 1e-6 || ours.norm() < 1e-6)
        throw ImportError("body " + m.body + ": its two mapping joints coincide");
      S.s = ours.norm() / os.norm();
      S.R = Eigen::Quaterniond::FromTwoVectors(os, ours).toRotationMatrix();
    }
    maps[m.osim_body] = S;
    our_body[m.osim_body] = m.body;
  }
  std::map<std::string, std::string> our_joint(options.coordinates.begin(), options.coordinates.end());

  v1::MuscleSet set;
  set.set_source(std::filesystem::path(path).filename().string());
  const std::string credits = root.child("credits").text().get();
  set.set_attribution("Muscle paths and maximum isometric forces from OpenSim's " +
                      std::string(root.attribute("name").value()) + " model (CC BY 3.0). " + credits);
  set.set_mapping(
      "Each OpenSim body's points are mapped by the similarity taking its proximal and distal "
      "joint centres (default pose) onto ours in the reference pose: axes x→x, z→−y, y→z, uniform "
      "scale by the ratio of segment lengths, the smallest rotation aligning the segments. "
      "Pelvis: the hip centres; talus and calcaneus: ankle and MTP; toes: the foot's map at the MTP.");
  OsimImportReport rep;
  for (pugi::xml_node f : root.child("ForceSet").child("objects").children()) {
    const pugi::xml_node geometry = f.child("GeometryPath");
    if (!geometry || !f.child("max_isometric_force")) continue;  // not a muscle
    ++rep.muscles_read;
    v1::Muscle mu;
    mu.set_name(f.attribute("name").value());
    mu.set_max_isometric_force(f.child("max_isometric_force").text().as_double());
    if (!(mu.max_isometric_force() > 0)) cx.Fail(f, "max_isometric_force must be positive");
    bool mapped = true;
    for (pugi::xml_node p : geometry.child("PathPointSet").child("objects").children()) {
      if (p.type() != pugi::node_element) continue;
      const std::string kind = p.name();
      const std::string os_body = SocketBody(cx, p, "socket_parent_frame");
      const auto it = maps.find(os_body);
      if (it == maps.end()) {
        mapped = false;
        break;
      }
      const Similarity& S = it->second;
      const Vec3 base = origin.at(os_body);
      v1::PathPoint* pp = mu.add_path();
      pp->set_body(our_body.at(os_body));
      auto joint_of = [&](const char* socket) {
        const std::string c = p.child(socket).text().get();
        const std::string coordinate = c.substr(c.rfind('/') + 1);
        const auto j = our_joint.find(coordinate);
        if (j == our_joint.end()) cx.Fail(p, "coordinate '" + coordinate + "' has no joint in the mapping");
        return j->second;
      };
      if (kind == "PathPoint" || kind == "ConditionalPathPoint") {
        const Vec3 q = S.Map(base + Vector(cx, p, "location"));
        for (int c = 0; c < 3; ++c) pp->add_location(q[c]);
        if (kind == "ConditionalPathPoint") {
          pp->set_joint(joint_of("socket_coordinate"));
          const std::vector<double> r = Numbers(cx, p.child("range"));
          if (r.size() != 2) cx.Fail(p, "expected a range of 2 numbers");
          pp->add_range(r[0]), pp->add_range(r[1]);
        }
      } else if (kind == "MovingPathPoint") {
        const std::string j = joint_of("socket_x_coordinate");
        if (joint_of("socket_y_coordinate") != j || joint_of("socket_z_coordinate") != j)
          cx.Fail(p, "x, y and z must follow the same coordinate");
        if (!S.R.isIdentity(1e-9))
          cx.Fail(p, "a moving point on a body whose map rotates is not supported");
        pp->set_joint(j);
        // With R = I each of our coordinates is one OpenSim coordinate, permuted, scaled, shifted.
        const Function fx = ReadFunction(cx, p.child("x_location"));
        const Function fy = ReadFunction(cx, p.child("y_location"));
        const Function fz = ReadFunction(cx, p.child("z_location"));
        const Vec3 off = S.from_ours - S.s * ToOurAxes(S.from_os - base);
        auto put = [&](v1::Spline* sp, const Function& fn, double sign, double shift) {
          for (size_t i = 0; i < fn.knots.size(); ++i) {
            sp->add_knots(fn.knots[i]);
            sp->add_values(shift + sign * S.s * fn.values[i]);
          }
        };
        put(pp->mutable_x(), fx, 1.0, off.x());
        put(pp->mutable_y(), fz, -1.0, off.y());
        put(pp->mutable_z(), fy, 1.0, off.z());
      } else {
        cx.Fail(p, "unsupported path point type <" + kind + ">");
      }
    }
    if (!mapped) {
      rep.skipped.push_back(mu.name());
      continue;
    }
    *set.add_muscles() = std::move(mu);
    ++rep.muscles_imported;
  }
  if (report) *report = rep;
  return set;
}

}  // namespace myolive::models
