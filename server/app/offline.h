// The files `process` writes of an offline run (server/pipeline/offline.h).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "myolive/v1/summary.pb.h"
#include "server/biomech/force_plates.h"
#include "server/pipeline/offline.h"

namespace myolive::app {

using pipeline::OfflineOutput;
using pipeline::RunOffline;
using pipeline::StoreMuscles;
using pipeline::Timing;
using InputFrame = pipeline::SourceFrame;

// muscles.sto (activations) and reactions.sto (joint reactions, N and body weights) in dir.
void WriteMuscleFiles(const biomech::Model& model, const OfflineOutput& out, const std::string& dir);

// clinical.sto in dir (when the run has clinical variables): Plug-in Gait's names, units in
// the header, moments in the distal segment's anatomical axes.
void WriteClinicalFile(const OfflineOutput& out, const std::string& dir,
                       biomech::MomentFrame frame = biomech::MomentFrame::kDistal);

// events.csv: the gait events (time, side, event, source), in the order found.
void WriteEventsFile(const OfflineOutput& out, const std::string& dir);
// steps.csv: one row per complete stride (biomech::GaitStride); cycles.csv: per stride its side's
// clinical variables at 0, 1, …, 100 % of the cycle (side, stride, percent, then the variables
// without their side's letter: "KneeAngles_X", …).
void WriteGaitFiles(const OfflineOutput& out, const std::string& dir);

std::string ToJson(const google::protobuf::Message& m, bool pretty);

}  // namespace myolive::app
