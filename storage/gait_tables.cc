#include "storage/gait_tables.h"

#include <cstdio>

namespace myolive::storage {

namespace {
const char* SideName(int side) { return side == 0 ? "Right" : "Left"; }
}  // namespace

void WriteStepsCsv(std::ostream& out, const std::vector<v1::GaitStride>& strides) {
  out << "side,strike,foot_off,next_strike,stride_time,step_time,cadence,stance_pct,swing_pct,"
         "double_support_pct,stride_length,step_length,step_width,speed,kinetics_measured,kam_first,kam_second,"
         "knee_extensor_moment,ankle_plantarflexor_moment,ankle_power,loading_rate,hip_extension,"
         "knee_flexion_swing,implausible,not_attributable\n";
  char line[512];
  for (const v1::GaitStride& g : strides) {
    std::snprintf(line, sizeof line,
                  "%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.2f,%.2f,%.2f,%.2f,%.4f,%.4f,%.4f,%.4f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,"
                  "%.3f,%.2f,%.2f,%s,%d\n",
                  SideName(g.side()), g.strike(), g.foot_off(), g.next_strike(), g.stride_time(), g.step_time(),
                  g.cadence(), g.stance_pct(), g.swing_pct(), g.double_support_pct(), g.stride_length(),
                  g.step_length(), g.step_width(), g.speed(), g.kinetics_measured() ? 1 : 0, g.kam_first(),
                  g.kam_second(), g.knee_extensor_moment(), g.ankle_plantarflexor_moment(), g.ankle_power(),
                  g.loading_rate(), g.hip_extension(), g.knee_flexion_swing(), g.implausible().c_str(),
                  g.not_attributable() ? 1 : 0);
    out << line;
  }
}

void WriteCyclesCsv(std::ostream& out, const std::vector<std::string>& variables,
                    const std::vector<CycleCurves>& cycles) {
  out << "side,stride,percent";
  for (const std::string& v : variables) out << "," << v;
  out << "\n";
  char value[32];
  for (const CycleCurves& c : cycles)
    for (int k = 0; k < c.curves.cols(); ++k) {
      out << SideName(c.side) << "," << c.stride << "," << k;
      for (int r = 0; r < c.curves.rows(); ++r) {
        std::snprintf(value, sizeof value, ",%.4f", c.curves(r, k));
        out << value;
      }
      out << "\n";
    }
}

}  // namespace myolive::storage
