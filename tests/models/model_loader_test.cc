#include "server/models/model_loader.h"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace myolive::models {
namespace {

v1::Body* Find(v1::ModelSpec* s, const std::string& name) {
  for (auto& b : *s->mutable_bodies())
    if (b.name() == name) return &b;
  return nullptr;
}

// Applies `defect` to a copy of the default model and expects a ModelError containing `expect`.
void ExpectError(const std::function<void(v1::ModelSpec*)>& defect, const std::string& expect) {
  v1::ModelSpec spec = DefaultModelSpec();
  defect(&spec);
  try {
    BuildModel(spec);
    ADD_FAILURE() << "no error; expected: " << expect;
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(expect), std::string::npos)
        << "got: " << e.what() << "\nexpected to contain: " << expect;
  }
}

TEST(ModelLoader, DefaultModelIsValid) {
  EXPECT_NO_THROW(ValidateModelSpec(DefaultModelSpec()));
  for (const auto& p : DefaultModelSpec().protocols())
    EXPECT_NO_THROW(BuildModel(DefaultModelSpec(), p.name())) << p.name();
}

TEST(ModelLoader, ShapesKeepTheirDimensions) {
  const biomech::Model m = BuildModel(DefaultModelSpec());
  const biomech::Shape& thigh = m.bodies[m.FindBody("thigh_r").value].shape;
  EXPECT_EQ(thigh.kind, biomech::Shape::Kind::kCapsule);
  EXPECT_DOUBLE_EQ(thigh.radius, 0.07);
  EXPECT_DOUBLE_EQ(thigh.to.z(), -0.3875);
  const biomech::Shape& pelvis = m.bodies[m.FindBody("pelvis").value].shape;
  EXPECT_EQ(pelvis.kind, biomech::Shape::Kind::kEllipsoid);
  EXPECT_DOUBLE_EQ(pelvis.radii.y(), 0.15);
}

TEST(ModelLoader, UnknownParent) {
  ExpectError([](auto* s) { Find(s, "head")->set_parent("nek"); },
              "bodies[3] \"head\".parent: unknown parent \"nek\"");
}

TEST(ModelLoader, Cycle) {
  ExpectError(
      [](auto* s) {
        Find(s, "trunk")->set_parent("head");  // trunk → head → neck → trunk
      },
      "cycle in the parent chain");
}

TEST(ModelLoader, TwoRoots) {
  ExpectError([](auto* s) { Find(s, "arm_r")->clear_parent(); }, "exactly one root");
}

TEST(ModelLoader, WrongCountOfScaleAxes) {
  ExpectError([](auto* s) { Find(s, "shank_r")->mutable_scale()->RemoveLast(); },
              "\"shank_r\".scale: expected 3 scale axes (x, y, z), got 2");
}

TEST(ModelLoader, ScaleIndexOutOfRange) {
  ExpectError([](auto* s) { Find(s, "foot_l")->mutable_scale(2)->set_factors(1, 18); },
              "\"foot_l\".scale[2].factors: index 18 is outside 1..17");
}

TEST(ModelLoader, EmptyScaleAxis) {
  ExpectError([](auto* s) { Find(s, "head")->mutable_scale(0)->clear_factors(); },
              "expected 1 to 4 scale-factor indices, got 0");
}

TEST(ModelLoader, NaNInLocation) {
  ExpectError([](auto* s) { Find(s, "shank_l")->mutable_joint()->set_location(2, NAN); },
              "\"shank_l\".joint.location[2]: must be a finite number, got nan");
}

TEST(ModelLoader, HugeValue) {
  ExpectError([](auto* s) { Find(s, "shank_l")->mutable_joint()->set_location(2, -387.5); },
              "exceeds 100 (wrong units?)");
}

TEST(ModelLoader, WrongVectorLength) {
  ExpectError([](auto* s) { Find(s, "neck")->mutable_joint()->mutable_location()->RemoveLast(); },
              "\"neck\".joint.location: expected 3 values, got 2");
}

TEST(ModelLoader, WrongAxisCount) {
  ExpectError([](auto* s) { Find(s, "toes_r")->mutable_joint()->add_axes()->add_xyz(1); },
              "a REVOLUTE joint needs 1 axes, got 2");
}

TEST(ModelLoader, ZeroAxis) {
  ExpectError(
      [](auto* s) {
        auto* a = Find(s, "toes_r")->mutable_joint()->mutable_axes(0);
        for (int i = 0; i < 3; ++i) a->set_xyz(i, 0);
      },
      "axis must not be zero");
}

TEST(ModelLoader, FreeJointBelowTheRoot) {
  ExpectError([](auto* s) { Find(s, "head")->mutable_joint()->set_type(v1::Joint::FREE); },
              "FREE is allowed only for the root body");
}

TEST(ModelLoader, MissingJointType) {
  ExpectError([](auto* s) { Find(s, "head")->mutable_joint()->clear_type(); },
              "joint type must be FREE, SPHERICAL, UNIVERSAL or REVOLUTE");
}

TEST(ModelLoader, NonPositiveMass) {
  ExpectError([](auto* s) { Find(s, "trunk")->set_mass(-1); },
              "\"trunk\".mass: must be positive, got -1");
}

TEST(ModelLoader, InertiaNotPositiveDefinite) {
  ExpectError([](auto* s) { Find(s, "trunk")->set_inertia(1, 0); }, "must be positive definite");
}

TEST(ModelLoader, InertiaTriangleInequality) {
  ExpectError([](auto* s) { Find(s, "trunk")->set_inertia(2, 1.0); }, "triangle inequality");
}

TEST(ModelLoader, DuplicateBodyName) {
  ExpectError([](auto* s) { Find(s, "hand_l")->set_name("hand_r"); }, "duplicate body name");
}

TEST(ModelLoader, MarkerOnUnknownBody) {
  ExpectError([](auto* s) { s->mutable_protocols(0)->mutable_markers(5)->set_body("elbow"); },
              "markers[5] \"CLAV\".body: unknown body \"elbow\"");
}

TEST(ModelLoader, DuplicateMarkerName) {
  ExpectError(
      [](auto* s) { s->mutable_protocols(0)->mutable_markers(1)->set_name("RASI"); },
      "duplicate marker name");
}

TEST(ModelLoader, UnknownDefaultProtocol) {
  ExpectError([](auto* s) { s->set_default_protocol("nope"); }, "no protocol named \"nope\"");
}

TEST(ModelLoader, ForcePlateCorners) {
  ExpectError([](auto* s) { s->mutable_force_plates(0)->mutable_corners()->RemoveLast(); },
              "force_plates[0].corners: expected 12 values (4 corners × xyz), got 11");
}

TEST(ModelLoader, UnknownProtocolName) {
  try {
    BuildModel(DefaultModelSpec(), "vicon");
    ADD_FAILURE();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("have: default36, plug_in_gait_full_body"),
              std::string::npos)
        << e.what();
  }
}

TEST(ModelLoader, JsonErrorsNameTheProblem) {
  auto error = [](const std::string& json) {
    try {
      ParseModelSpecJson(json, "test.json");
    } catch (const ModelError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("{\"bodies\": [{\"nmae\": \"x\"}]}").find("nmae"), std::string::npos);
  EXPECT_NE(error("{\"bodies\": [{\"mass\": \"heavy\"}]}").find("test.json"), std::string::npos);
  EXPECT_NE(error("{\"bodies\": [").find("not a valid model file"), std::string::npos);
  EXPECT_NE(error("").find("test.json"), std::string::npos);
}

TEST(ModelLoader, JsonRoundTripOfTheDefault) {
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(DefaultModelSpec(), &json).ok());
  const v1::ModelSpec again = ParseModelSpecJson(json, "roundtrip");
  EXPECT_EQ(again.SerializeAsString(), DefaultModelSpec().SerializeAsString());
}

TEST(ModelLoader, MissingFile) {
  EXPECT_THROW(LoadModelSpecFile("/nonexistent/model.json"), ModelError);
}

}  // namespace
}  // namespace myolive::models
