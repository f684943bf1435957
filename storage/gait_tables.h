// The gait tables as CSV, written alike by `process` (steps.csv, cycles.csv) and by a trial's
// export (what=steps, what=cycles): per complete stride its temporal-spatial metrics, stance
// peaks and plausibility (biomech/gait_cycles.h defines them), and per plausible stride each of
// its side's clinical variables normalised to 0–100 % of the cycle.
#pragma once

#include <Eigen/Core>
#include <ostream>
#include <string>
#include <vector>

#include "myolive/v1/live.pb.h"

namespace myolive::storage {

// One row per stride (complete ones: Frame.gait_strides with `complete`), in the order given:
// side, strike, foot_off, next_strike, the metrics in GaitStride's units, kinetics_measured
// (1/0), implausible (empty: plausible).
void WriteStepsCsv(std::ostream& out, const std::vector<v1::GaitStride>& strides);

// A stride's normalised cycle: `curves` variables × 101 (percent 0 … 100), the variables of its
// side; `stride` its row in the steps table (from 1).
struct CycleCurves {
  int side = 0;
  int stride = 0;
  Eigen::MatrixXd curves;
};
// Rows of side, stride, percent, then one column per variable (`variables`: their names
// without the side's letter, e.g. "KneeAngles_X").
void WriteCyclesCsv(std::ostream& out, const std::vector<std::string>& variables,
                    const std::vector<CycleCurves>& cycles);

}  // namespace myolive::storage
