// `myolive bench body [--motion jump|gait] [--duration S] [--seed S] [--runs N] [--exact]
// [--all-feet] [--fk full|simplified] [--density per-step|eq22]
// [--integrator euler|heun|trapezoidal] [--phi 1|2|exp] [--start S]
// [--effort-noise accelerations|per-effort] [--sigma-a A] [--sigma-t-scale K]
// [--sigma-marker MM] [--axial-prior S2] [--foot-roll-prior S2] [--no-priors] [--no-contact] [--no-residual]
// [--sigma-contact MM] [--lag N] [--threads 1|2]`: the full-body
// EKF-D on virtual-lab takes against the truth and against the EKF-K with inverse dynamics
// (studies/full_body_study.h). Defaults: full F, Heun, 2nd-order Φ, Table 4's
// σ_s = 20 mm, the efforts' noise shaped by the accelerations (σ_a 100) with Table 4's σ_t in
// the null space, the EKF-K's plausibility priors with the axial one at σ² 0.005 and the feet's
// roll on the shanks at 0.01; `--effort-noise per-effort --fk simplified --no-priors` is the
// paper's Table 4 as written. Plates only, a foot beside them is GroundSupport's (its contact from
// the EKF-K's kinematics, the unmeasured double support's split modelled, the free feet measured
// as the EKF-K's residual unless `--no-residual`; `--sigma-contact`: its points on the ground
// also as zero-velocity pseudo-markers) unless `--no-contact` (the truth tells the air, nothing
// else). `--lag N`: the efforts from the fixed-lag smoother over N frames.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "studies/full_body_study.h"
#include "server/app/cli.h"
#include "server/models/model_loader.h"

namespace myolive::app {

int RunBenchBody(const std::vector<std::string>& argv) {
  const Args a(argv, {"--motion", "--duration", "--seed", "--fk", "--density", "--integrator", "--phi", "--start",
                              "--effort-noise", "--sigma-a", "--sigma-t-scale", "--axial-prior", "--foot-roll-prior", "--runs", "--sigma-marker", "--threads", "--sigma-contact", "--lag"},
               {"--exact", "--all-feet", "--no-priors", "--no-contact", "--no-residual"});
  vlab::SynthOptions so;
  so.motion = a.get("--motion", "jump");
  if (so.motion != "jump" && so.motion != "gait") throw UsageError("--motion is jump or gait");
  so.duration = a.number("--duration", 6, 0.01, 36000);
  so.seed = static_cast<uint64_t>(a.integer("--seed", 1, 0));
  so.noise = !a.has("--exact");
  vlab::FullBodyStudyOptions o;
  o.all_feet = a.has("--all-feet");
  o.ground_contact = !a.has("--no-contact");
  o.residual_rows = !a.has("--no-residual");
  o.smoother_lag = static_cast<int>(a.integer("--lag", 0, 0, 100));
  o.start = a.number("--start", 0, 0);
  o.ekf.linearization = biomech::ParseEkfDLinearization(a.get("--fk", "full"));
  o.ekf.integrator = biomech::ParseEkfDIntegrator(a.get("--integrator", "heun"));
  o.ekf.transition = biomech::ParseEkfDTransition(a.get("--phi", "2"));
  const std::string noise = a.get("--effort-noise", "accelerations");
  if (noise != "per-effort" && noise != "accelerations") throw UsageError("--effort-noise is per-effort or accelerations");
  o.ekf.effort_noise = noise == "accelerations" ? biomech::EkfDEffortNoise::kAccelerations : biomech::EkfDEffortNoise::kPerEffort;
  o.ekf.threads = static_cast<int>(a.integer("--threads", 1, 1, 64));
  if (o.ekf.threads != 1 && o.ekf.threads != 2) throw UsageError("--threads is 1 or 2");
  o.ekf.sigma_a = a.number("--sigma-a", o.ekf.sigma_a, 0);
  o.ekf.sigma_marker = 1e-3 * a.number("--sigma-marker", 1e3 * o.ekf.sigma_marker, 0);
  if (a.has("--no-priors")) o.priors = biomech::FullBodyPriors();
  o.priors.sigma2_axial = a.number("--axial-prior", o.priors.sigma2_axial, 0);
  o.priors.sigma2_foot_roll = a.number("--foot-roll-prior", o.priors.sigma2_foot_roll, 0);
  o.priors.sigma_contact = 1e-3 * a.number("--sigma-contact", 0, 0, 1e4);  // mm; 0: no contact pseudo-markers
  const std::string density = a.get("--density", "per-step");
  if (density != "per-step" && density != "eq22") throw UsageError("--density is per-step or eq22");
  o.ekf.density = density == "eq22" ? biomech::EkfDNoiseDensity::kVarianceTimesStep
                                    : biomech::EkfDNoiseDensity::kVariancePerStep;
  const int runs = static_cast<int>(a.integer("--runs", 1, 1, 100000));
  if (runs < 1 || runs > 1000) throw UsageError("--runs must be in [1, 1000]");
  const biomech::Model reference = models::BuildModel(models::DefaultModelSpec());
  const double sigma_t_scale = a.number("--sigma-t-scale", 1, 0);
  const double from = o.start + 0.5;
  std::printf("%s, %.0f s, %s sensors, %s; EKF-D: %s F, %s, Φ %s, σ_s %g mm, σ_t %s ×%g, efforts' noise %s "
              "(σ_a %g)\n",
              so.motion.c_str(), so.duration, so.noise ? "noisy" : "exact",
              o.all_feet ? "every foot's reaction measured" : "plates only",
              biomech::ToString(o.ekf.linearization).c_str(), biomech::ToString(o.ekf.integrator).c_str(),
              biomech::ToString(o.ekf.transition).c_str(), 1e3 * o.ekf.sigma_marker, density.c_str(), sigma_t_scale,
              noise.c_str(), o.ekf.sigma_a);
  std::printf("sagittal hip/knee/ankle efforts, RMS vs truth from %.1f s (N·m/kg), over the frames the EKF-D tracked\n", from);
  std::vector<double> rms_d, rms_k, ms, fz_rms;
  int kept = 0;
  for (int r = 0; r < runs; ++r) {
    so.seed = static_cast<uint64_t>(a.integer("--seed", 1, 0)) + r;
    const vlab::Take take = vlab::GenerateTake(reference, so);
    o.ekf.sigma_t = sigma_t_scale * biomech::FullBodyEkfDOptions(take.model, so.rate).sigma_t;
    const vlab::FullBodyEstimate k = vlab::RunFullBodyEkfK(take), d = vlab::RunFullBodyEkfD(take, o, &k);
    const double ed = vlab::SagittalEffortRms(take, d, from), ek = vlab::SagittalEffortRms(take, k, from, &d);
    int unmeasured = 0;
    const double fz = vlab::UnmeasuredVerticalForceRms(take, d, from, &unmeasured);
    if (unmeasured) fz_rms.push_back(fz);
    ms.push_back(1e3 * d.cpu_seconds / std::max(1, d.frames));
    kept += d.lost_at < 0;
    if (d.lost_at < 0) rms_d.push_back(ed), rms_k.push_back(ek);
    std::printf("  seed %llu: EKF-D %.3f, EKF-K + ID %.3f; %.2f ms per frame; ", static_cast<unsigned long long>(so.seed),
                ed, ek, ms.back());
    if (unmeasured) std::printf("feet beside the plates: vertical force %.1f %% BW RMS (%d foot-frames); ", fz, unmeasured);
    if (d.lost_at < 0)
      std::printf("kept track\n");
    else
      std::printf("lost track at %.2f s (%s)\n", d.lost_at, d.lost_coordinate.c_str());
  }
  std::sort(ms.begin(), ms.end());
  const SampleStats d = MeanSd(rms_d), k = MeanSd(rms_k);
  if (!fz_rms.empty()) {
    const SampleStats fz = MeanSd(fz_rms);
    std::printf("feet beside the plates: vertical force RMS %.1f ± %.1f %% of body weight (worst %.1f)\n", fz.mean, fz.sd,
                *std::max_element(fz_rms.begin(), fz_rms.end()));
  }
  std::printf("kept track %d/%d; over those: EKF-D %.3f ± %.3f, EKF-K + ID %.3f ± %.3f N·m/kg; EKF-D %.2f ms per frame "
              "(median; %.0f× real time)\n",
              kept, runs, d.mean, d.sd, k.mean, k.sd, ms[ms.size() / 2], 1e3 / so.rate / ms[ms.size() / 2]);
  return kept == runs ? 0 : 1;
}

}  // namespace myolive::app
