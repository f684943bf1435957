// `myolive bench pendulum [--json] [--runs N] [--seed S] [--density per-step|eq22]
// [--skin zero-phase|causal] [--speeds] [--lag N]`:
// the 2025 paper's Table 3 (every EKF-D implementation option on the double pendulum, 100
// noise realisations each, the same realisations for every row) or, with --speeds, Fig. 5
// (EKF-K and EKF-D at several movement speeds; the EKF-D also from the fixed-lag smoother over
// `--lag` frames, default 2, and shifted and smoothed with the full F, the pipeline's). See
// studies/pendulum_study.h.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "studies/pendulum_study.h"
#include "server/app/cli.h"

namespace myolive::app {

namespace {

using biomech::EkfDIntegrator;
using biomech::EkfDLinearization;
using biomech::EkfDProcessNoise;
using biomech::EkfDTransition;

struct Row {
  EkfDIntegrator integrator;
  EkfDTransition phi;
  EkfDProcessNoise q;
  EkfDLinearization fk;
  double paper_mean, paper_sd, paper_rt;  // Table 3 (two RT cells are lost in our copy: NaN)
};

// Table 3 in the paper's order.
std::vector<Row> Table3() {
  const auto S = EkfDLinearization::kSimplified, F = EkfDLinearization::kFull;
  const auto P1 = EkfDTransition::kFirstOrder, P2 = EkfDTransition::kSecondOrder, PE = EkfDTransition::kExponential;
  const auto Q1 = EkfDProcessNoise::kFirstOrder, QV = EkfDProcessNoise::kVanLoan;
  const double lost = NAN;
  std::vector<Row> rows;
  const double v[3][8][3] = {
      {{2.62, .38, 199.9}, {2.57, .36, 157.9}, {2.39, .45, 194.8}, {2.29, .36, 153.9},
       {2.39, .45, 135.4}, {2.30, .38, 106.8}, {2.29, .50, 63.1}, {2.17, .38, 53.4}},
      {{2.36, .37, lost}, {2.38, .36, 145.4}, {2.09, .39, 177.6}, {2.12, .37, 143.4},
       {2.09, .39, 129.4}, {2.10, .37, 106.2}, {1.96, .40, 63.1}, {1.97, .37, 52.9}},
      {{2.36, .37, lost}, {2.38, .36, 102.2}, {2.09, .38, 118.6}, {2.12, .37, 101.7},
       {2.09, .38, 93.1}, {2.09, .37, 80.9}, {1.96, .40, 52.8}, {1.97, .37, 45.4}}};
  const EkfDIntegrator ints[3] = {EkfDIntegrator::kForwardEuler, EkfDIntegrator::kHeun, EkfDIntegrator::kTrapezoidal};
  const EkfDTransition phis[4] = {P1, P2, PE, PE};
  const EkfDProcessNoise qs[4] = {Q1, Q1, Q1, QV};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 8; ++j)
      rows.push_back({ints[i], phis[j / 2], qs[j / 2], j % 2 ? F : S, v[i][j][0], v[i][j][1], v[i][j][2]});
  return rows;
}

std::string Num(double v, int decimals) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}


}  // namespace

SampleStats MeanSd(const std::vector<double>& x) {
  SampleStats s;
  double sum = 0, sq = 0;
  for (double v : x)
    if (std::isfinite(v)) sum += v, sq += v * v, ++s.n;
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  s.sd = s.n > 1 ? std::sqrt(std::max(0.0, (sq - s.n * s.mean * s.mean) / (s.n - 1))) : 0;
  return s;
}

int RunBenchPendulum(const std::vector<std::string>& argv) {
  const Args a(argv, {"--runs", "--seed", "--density", "--skin", "--lag"}, {"--json", "--speeds"});
  const int lag = static_cast<int>(a.integer("--lag", 2, 1, 100));
  const int runs = static_cast<int>(a.integer("--runs", 100, 1, 1000000));
  if (runs < 1 || runs > 10000) throw UsageError("--runs must be in [1, 10000]");
  const uint64_t seed = static_cast<uint64_t>(a.integer("--seed", 1, 0));
  const std::string density = a.get("--density", "per-step");
  if (density != "per-step" && density != "eq22") throw UsageError("--density is per-step or eq22");
  const double rate = 100, duration = 4;
  vlab::PendulumNoise noise;
  const std::string skin = a.get("--skin", "zero-phase");
  if (skin != "zero-phase" && skin != "causal") throw UsageError("--skin is zero-phase or causal");
  noise.skin_zero_phase = skin == "zero-phase";
  biomech::EkfDOptions base = vlab::PaperEkfDOptions(rate);
  base.density = density == "eq22" ? biomech::EkfDNoiseDensity::kVarianceTimesStep
                                   : biomech::EkfDNoiseDensity::kVariancePerStep;
  auto sensors_for = [&](const vlab::PendulumParams& p) {
    std::vector<vlab::PendulumSensors> s;
    for (int r = 0; r < runs; ++r) s.push_back(vlab::MakePendulumSensors(p, rate, duration, true, noise, seed + r));
    return s;
  };
  std::ostringstream json;
  json << "[";
  if (a.has("--speeds")) {
    // Fig. 5: the recommended EKF-D (raw, and shifted by the paper's 14 ms) against the EKF-K.
    if (!a.has("--json"))
      std::cout << "omega/pi  EKF-K (% wt)     EKF-D raw        EKF-D −14 ms     EKF-D delay (noise-free)   smoothed ("
                << lag << " frames)   its delay   | full F (as live): −14 ms   smoothed        its delay\n";
    // The same with the full F (the pipeline's EKF-D stage linearizes so).
    biomech::EkfDOptions full = base;
    full.linearization = biomech::EkfDLinearization::kFull;
    for (double k : {0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0}) {
      vlab::PendulumParams p;
      p.omega = k * M_PI;
      const auto data = sensors_for(p);
      std::vector<double> ekfk, raw, shifted, smoothed, full_shifted, full_smoothed;
      for (const auto& s : data) {
        const vlab::PendulumEstimate ek = vlab::RunPendulumEkfK(s, 300, 0.01);
        ekfk.push_back(vlab::LostTrack(s, ek) ? NAN : vlab::TorqueRmsPercent(s, ek, 0));
        const vlab::PendulumEstimate e = vlab::RunPendulumEkfD(s, base);
        const bool lost = vlab::LostTrack(s, e);
        raw.push_back(lost ? NAN : vlab::TorqueRmsPercent(s, e, 0));
        shifted.push_back(lost ? NAN : vlab::TorqueRmsPercent(s, e, 0.014));
        const vlab::PendulumEstimate es = vlab::RunPendulumEkfD(s, base, lag);
        smoothed.push_back(vlab::LostTrack(s, es) ? NAN : vlab::TorqueRmsPercent(s, es, 0));
        const vlab::PendulumEstimate ff = vlab::RunPendulumEkfD(s, full), ffs = vlab::RunPendulumEkfD(s, full, lag);
        full_shifted.push_back(vlab::LostTrack(s, ff) ? NAN : vlab::TorqueRmsPercent(s, ff, 0.014));
        full_smoothed.push_back(vlab::LostTrack(s, ffs) ? NAN : vlab::TorqueRmsPercent(s, ffs, 0));
      }
      const auto exact = vlab::MakePendulumSensors(p, rate, duration, false, noise, 0);
      const vlab::PendulumEstimate ef = vlab::RunPendulumEkfD(exact, base);
      const double delay = vlab::LostTrack(exact, ef) ? NAN : vlab::TorqueDelay(exact, ef);
      const vlab::PendulumEstimate efs = vlab::RunPendulumEkfD(exact, base, lag);
      const double delay_s = vlab::LostTrack(exact, efs) ? NAN : vlab::TorqueDelay(exact, efs);
      const vlab::PendulumEstimate effs = vlab::RunPendulumEkfD(exact, full, lag);
      const double delay_fs = vlab::LostTrack(exact, effs) ? NAN : vlab::TorqueDelay(exact, effs);
      const SampleStats K = MeanSd(ekfk), D = MeanSd(raw), Ds = MeanSd(shifted), S = MeanSd(smoothed);
      const SampleStats Fd = MeanSd(full_shifted), Fs = MeanSd(full_smoothed);
      if (a.has("--json")) {
        json << (k == 0.5 ? "" : ",") << "{\"omega_over_pi\":" << k << ",\"ekf_k_mean\":" << Num(K.mean, 4)
             << ",\"ekf_k_sd\":" << Num(K.sd, 4) << ",\"ekf_d_mean\":" << Num(D.mean, 4)
             << ",\"ekf_d_sd\":" << Num(D.sd, 4) << ",\"ekf_d_shifted_mean\":" << Num(Ds.mean, 4)
             << ",\"ekf_d_shifted_sd\":" << Num(Ds.sd, 4) << ",\"delay_ms\":" << Num(1e3 * delay, 2)
             << ",\"smoothed_lag_frames\":" << lag << ",\"ekf_d_smoothed_mean\":" << Num(S.mean, 4)
             << ",\"ekf_d_smoothed_sd\":" << Num(S.sd, 4) << ",\"smoothed_delay_ms\":" << Num(1e3 * delay_s, 2)
             << ",\"full_f_shifted_mean\":" << Num(Fd.mean, 4) << ",\"full_f_shifted_sd\":" << Num(Fd.sd, 4)
             << ",\"full_f_smoothed_mean\":" << Num(Fs.mean, 4) << ",\"full_f_smoothed_sd\":" << Num(Fs.sd, 4)
             << ",\"full_f_smoothed_delay_ms\":" << Num(1e3 * delay_fs, 2)
             << ",\"diverged\":" << runs - D.n << "}";
      } else {
        std::printf("%5.2f     %.2f ± %.2f      %.2f ± %.2f      %.2f ± %.2f      %.1f ms                    %.2f ± %.2f"
                    "          %.1f ms      |                   %.2f ± %.2f     %.2f ± %.2f     %.1f ms%s\n", k, K.mean,
                    K.sd, D.mean, D.sd, Ds.mean, Ds.sd, 1e3 * delay, S.mean, S.sd, 1e3 * delay_s, Fd.mean, Fd.sd, Fs.mean,
                    Fs.sd, 1e3 * delay_fs,
                    D.n < runs ? (" (" + std::to_string(runs - D.n) + " diverged)").c_str() : "");
      }
    }
    if (a.has("--json")) std::cout << json.str() << "]\n";
    return 0;
  }
  const auto data = sensors_for(vlab::PendulumParams());
  const auto exact = vlab::MakePendulumSensors(vlab::PendulumParams(), rate, duration, false, noise, 0);
  if (!a.has("--json"))
    std::cout << "Table 3: tau1 RMS error (% of weight) over " << runs << " realisations, sigma_t read as "
              << (density == "eq22" ? "Eq. 22 literally (S = s^2 dt)" : "the per-step SD (S = s^2/dt)") << "\n"
              << "integrator   Phi  Q        F_k         RMS (ours)     paper          RT ratio (paper)  "
                 "diverged  noise-free RMS  delay\n";
  bool first = true;
  for (const Row& row : Table3()) {
    biomech::EkfDOptions o = base;
    o.integrator = row.integrator, o.transition = row.phi, o.process_noise = row.q, o.linearization = row.fk;
    std::vector<double> rms;
    double cpu = 0;
    for (const auto& s : data) {
      const vlab::PendulumEstimate e = vlab::RunPendulumEkfD(s, o);
      rms.push_back(vlab::LostTrack(s, e) ? NAN : vlab::TorqueRmsPercent(s, e, 0));
      cpu += e.cpu_seconds;
    }
    const vlab::PendulumEstimate ef = vlab::RunPendulumEkfD(exact, o);
    const bool lost = vlab::LostTrack(exact, ef);
    const double nf = lost ? NAN : vlab::TorqueRmsPercent(exact, ef, 0), delay = lost ? NAN : vlab::TorqueDelay(exact, ef);
    const SampleStats st = MeanSd(rms);
    const double rt = runs * duration / cpu;
    if (a.has("--json")) {
      json << (first ? "" : ",") << "{\"integrator\":\"" << biomech::ToString(row.integrator) << "\",\"phi\":\""
           << biomech::ToString(row.phi) << "\",\"q\":\"" << biomech::ToString(row.q) << "\",\"fk\":\""
           << biomech::ToString(row.fk) << "\",\"rms_mean\":" << Num(st.mean, 4) << ",\"rms_sd\":" << Num(st.sd, 4)
           << ",\"rt_ratio\":" << Num(rt, 1) << ",\"rms_noise_free\":" << Num(nf, 4)
           << ",\"delay_ms\":" << Num(1e3 * delay, 2) << ",\"diverged\":" << runs - st.n
           << ",\"paper_rms_mean\":" << Num(row.paper_mean, 2) << ",\"paper_rms_sd\":" << Num(row.paper_sd, 2)
           << ",\"paper_rt_ratio\":" << Num(row.paper_rt, 1) << "}";
    } else {
      std::printf("%-12s %-4s %-8s %-11s %.2f ± %.2f    %.2f ± %.2f    %8.0f (%5.1f)  %4d      %.2f           %.1f ms\n",
                  biomech::ToString(row.integrator).c_str(), biomech::ToString(row.phi).c_str(),
                  biomech::ToString(row.q).c_str(),
                  biomech::ToString(row.fk).c_str(), st.mean, st.sd, row.paper_mean, row.paper_sd, rt,
                  row.paper_rt, runs - st.n, nf, 1e3 * delay);
      std::fflush(stdout);
    }
    first = false;
  }
  if (a.has("--json")) std::cout << json.str() << "]\n";
  return 0;
}

}  // namespace myolive::app
