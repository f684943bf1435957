// `myolive bench body [--motion jump|gait] [--duration S] [--seed S] [--exact] [--all-feet]
// [--fk full|simplified] [--density per-step|eq22] [--integrator euler|heun|trapezoidal]
// [--phi 1|2|exp] [--start S] [--effort-noise accelerations|per-effort] [--sigma-a A]
// [--sigma-t-scale K] [--no-priors]`: the full-body EKF-D on a virtual-lab take against the
// truth and against the EKF-K with inverse dynamics (drivers/virtual_lab/full_body_study.h).
// Defaults: full F, Heun, 2nd-order Φ, the efforts' noise shaped by the accelerations (σ_a 100)
// with Table 4's σ_t in the null space, the EKF-K's plausibility priors; `--effort-noise
// per-effort --fk simplified --no-priors` is the paper's Table 4 as written.
#include <cstdio>

#include "drivers/virtual_lab/full_body_study.h"
#include "server/app/cli.h"
#include "server/models/model_loader.h"

namespace myolive::app {

int RunBenchBody(const std::vector<std::string>& argv) {
  const Args a(argv, {"--motion", "--duration", "--seed", "--fk", "--density", "--integrator", "--phi", "--start",
                              "--effort-noise", "--sigma-a", "--sigma-t-scale"},
               {"--exact", "--all-feet", "--no-priors"});
  vlab::SynthOptions so;
  so.motion = a.get("--motion", "jump");
  if (so.motion != "jump" && so.motion != "gait") throw UsageError("--motion is jump or gait");
  so.duration = a.has("--duration") ? std::stod(a.get("--duration")) : 6;
  so.seed = a.has("--seed") ? std::stoull(a.get("--seed")) : 1;
  so.noise = !a.has("--exact");
  vlab::FullBodyStudyOptions o;
  o.all_feet = a.has("--all-feet");
  o.start = a.has("--start") ? std::stod(a.get("--start")) : 0;
  o.ekf.linearization = biomech::ParseEkfDLinearization(a.get("--fk", "full"));
  o.ekf.integrator = biomech::ParseEkfDIntegrator(a.get("--integrator", "heun"));
  o.ekf.transition = biomech::ParseEkfDTransition(a.get("--phi", "2"));
  const std::string noise = a.get("--effort-noise", "accelerations");
  if (noise != "per-effort" && noise != "accelerations") throw UsageError("--effort-noise is per-effort or accelerations");
  o.ekf.effort_noise = noise == "accelerations" ? biomech::EkfDEffortNoise::kAccelerations : biomech::EkfDEffortNoise::kPerEffort;
  if (a.has("--sigma-a")) o.ekf.sigma_a = std::stod(a.get("--sigma-a"));
  if (!a.has("--no-priors")) o.priors.sigma2 = 10, o.priors.sigma2_relative = 0.25, o.priors.sigma2_axial = 0.15;  // the EKF-K's
  const std::string density = a.get("--density", "per-step");
  if (density != "per-step" && density != "eq22") throw UsageError("--density is per-step or eq22");
  o.ekf.density = density == "eq22" ? biomech::EkfDNoiseDensity::kVarianceTimesStep
                                    : biomech::EkfDNoiseDensity::kVariancePerStep;
  const vlab::Take take = vlab::GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  if (a.has("--sigma-t-scale"))
    o.ekf.sigma_t = std::stod(a.get("--sigma-t-scale")) * vlab::Table4EkfDOptions(take.model, so.rate).sigma_t;
  const vlab::FullBodyEstimate d = vlab::RunFullBodyEkfD(take, o), k = vlab::RunFullBodyEkfK(take);
  const double from = o.start + 0.5;
  std::printf("%s, %.0f s, %s sensors, %s: EKF-D (%s F, %s, Φ %s, σ_t %s, %s) %s; %.3f ms per frame (%.0f× real time)\n",
              so.motion.c_str(), so.duration, so.noise ? "noisy" : "exact",
              o.all_feet ? "every foot's reaction measured" : "plates only",
              biomech::ToString(o.ekf.linearization).c_str(), biomech::ToString(o.ekf.integrator).c_str(),
              biomech::ToString(o.ekf.transition).c_str(), density.c_str(),
              noise == "accelerations" ? ("σ_a " + std::to_string(o.ekf.sigma_a)).c_str() : "per effort",
              d.lost_at < 0 ? "kept track" : ("lost track at " + std::to_string(d.lost_at) + " s, " + d.lost_coordinate).c_str(),
              1e3 * d.cpu_seconds / std::max(1, d.frames), d.frames / take.markers.rate / d.cpu_seconds);
  std::printf("sagittal hip/knee/ankle efforts, RMS vs truth from %.1f s (N·m/kg): EKF-D %.3f, EKF-K + ID %.3f\n",
              from, vlab::SagittalEffortRms(take, d, from), vlab::SagittalEffortRms(take, k, from));
  return d.lost_at < 0 ? 0 : 1;
}

}  // namespace myolive::app
