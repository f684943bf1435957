// Importer of muscle paths from OpenSim 4 model files (.osim XML), e.g. Gait2392.
//
// Reads the bodies, joints (their frames' offsets and the translation functions of their
// coordinates at the default pose) and every muscle's GeometryPath (PathPoint,
// ConditionalPathPoint, MovingPathPoint) with its max_isometric_force, then maps each point from
// the OpenSim body frame into ours (README "Muscles"): the OpenSim axes (x forward, y up, z
// right) become ours (x forward, y left, z up), and each body gets the similarity — uniform
// scale, rotation, translation — that takes its OpenSim proximal and distal joint centres onto
// ours in the reference pose.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "myolive/v1/model.pb.h"
#include "server/biomech/model.h"

namespace myolive::models {

class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Which OpenSim body is which of ours, and which joint centres define the mapping.
struct BodyMapping {
  std::string osim_body, body;
  // The OpenSim joints whose centres fix the similarity: `from` → our joint `our_from`, `to` →
  // our joint `our_to` (joint names; "" for the model's root joint is not allowed). For a body
  // with one joint (the pelvis here: the hips) use two joints with the same parent.
  std::string osim_from, osim_to, our_from, our_to;
  // Set when the body reuses another body's scale and rotation (toes: the foot's).
  std::string like_body;
};

struct OsimImportOptions {
  std::vector<BodyMapping> bodies;                        // default: Gait2392 on fullbody18
  std::vector<std::pair<std::string, std::string>> coordinates;  // OpenSim coordinate → our joint
};
OsimImportOptions Gait2392Mapping();

struct OsimImportReport {
  int muscles_read = 0, muscles_imported = 0;
  std::vector<std::string> skipped;  // muscles with points on unmapped bodies
};

// Reads `path` and maps its muscles onto `model` (unscaled reference model). Muscles with points
// on bodies the options do not map are skipped (listed in the report). Throws ImportError naming
// the file, element and problem.
v1::MuscleSet ImportOsimMuscles(const std::string& path, const biomech::Model& model,
                                const OsimImportOptions& options, OsimImportReport* report = nullptr);

}  // namespace myolive::models
