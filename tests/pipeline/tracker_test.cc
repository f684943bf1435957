#include "server/pipeline/tracker.h"

#include <gtest/gtest.h>

#include "server/biomech/body_parameters.h"
#include "tests/biomech/test_util.h"
#include "tests/pipeline/tracking_eval.h"

namespace myolive::pipeline {
namespace {

vlab::Take Synth(const std::string& motion, double duration, double occlusion, int ghosts,
                 bool unlabeled, uint64_t seed = 3, double skin = 10e-3) {
  vlab::SynthOptions o;
  o.skin_noise = skin;
  o.motion = motion;
  o.duration = duration;
  o.seed = seed;
  o.occlusion = occlusion;
  o.ghosts = ghosts;
  o.unlabeled = unlabeled;
  return vlab::GenerateTake(testing::DefaultModel(), o);
}

TEST(TrackerEval, Print) {
  const char* skin_env = std::getenv("SKIN");
  const double skin = skin_env ? std::atof(skin_env) : 10e-3;
  for (const char* motion : {"squat", "gait", "jump"}) {
    for (int hard = 0; hard < 2; ++hard) {
      const vlab::Take take = Synth(motion, 20, hard ? 0.1 : 0, hard ? 5 : 0, true, 3, skin);
      const testing::TrackingScore s = testing::Evaluate(take, true);
      printf("%s hard=%d: frames %d tracked %d inits %d reboots %d swaps %d ghosts %d mean %.2f° worst %.2f° (%s)\n",
             motion, hard, s.frames, s.tracked, s.initializations, s.reboots, s.swaps,
             s.ghosts_taken, s.mean_angle_rms_deg, s.worst_angle_rms_deg, s.worst_dof.c_str());
    }
  }
}

}  // namespace
}  // namespace myolive::pipeline
