// Marker labeling (2023 paper §2.2.4).
// - Pose-based initial labeling: with the subject near the reference pose, the protocol's
//   template (markers in the reference pose) is aligned to the cloud by a yaw search and a
//   similarity ICP (scale, rotation, translation), then points are assigned to markers by a
//   globally optimal assignment; ghosts and missing markers go to dummies.
// - On-the-fly labeling: markers predicted by the filter, each gated by its innovation
//   covariance S_i = H_i P_zz H_iᵀ + R_i (Mahalanobis distance) within a search radius, and a
//   globally consistent assignment: two markers never take the same point (components of the
//   gating graph with conflicts are solved by the Hungarian method). Beyond the paper, each
//   marker's last posterior residual r_i = y_i − h_i(ẑ⁺) is kept: the skin artefact is slow
//   (≈1 Hz), so the predicted point m̂_i + r_i is far closer than m̂_i alone, and its gate is
//   tight (what the prediction added to P, plus the artefact's drift) while the marker keeps
//   being seen, widening with every frame it is lost. Close markers (a hand's
//   two metacarpal heads, 4.5 cm apart with 1 cm of artefact each) stay apart this way.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "server/biomech/assignment.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

// Points: 3 × n columns, finite (the caller drops NaN and caps the count at kMaxPoints).
constexpr int kMaxPoints = 512;

struct OnlineLabelingOptions {
  double gate_chi2 = 21.1;   // χ²(3) at 0.9999
  double max_radius = 0.05;  // m, never accept a point farther than this
  double sigma_m2 = 1e-4;    // R_i = σ² I for a marker with no recent innovation
  double sigma_track2 = 4e-6;  // R_i right after the marker was seen (2 mm)…
  double sigma_drift2 = 1e-6;  // …growing by this per frame it is not seen, up to sigma_m2
  double max_residual = 0.04;  // m: a larger residual is not artefact; forget it (no memory)
};

struct LabelingStats {
  int assigned = 0, lost = 0, unassigned_points = 0, conflicts = 0;
};

class OnlineLabeler {
 public:
  OnlineLabeler(const Model& model, const OnlineLabelingOptions& o);
  // kin: predicted markers and H at the predicted state; P_zz: position block of the filter's
  // predicted covariance; dP_zz: what the last prediction added to it (P_zz minus the previous
  // posterior): the uncertainty of a marker's innovation relative to its last one. Writes y
  // (3·n_m; NaN where lost) and, per point, its marker or −1. Allocates nothing.
  LabelingStats Label(const Model& model, const KinematicsWorkspace& kin,
                      const Eigen::Ref<const Eigen::MatrixXd>& P_zz,
                      const Eigen::Ref<const Eigen::MatrixXd>& dP_zz,
                      const Eigen::Ref<const Eigen::Matrix3Xd>& points, Eigen::VectorXd* y,
                      int* marker_of_point);
  // After the correction: residuals y − m of the markers seen (m: h at the corrected state);
  // markers not seen age by one frame. `reset` forgets every residual first.
  void Remember(const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& m,
                bool reset = false);

 private:
  struct Edge {
    int marker, point;
    double d2;
  };
  OnlineLabelingOptions opt_;
  int nm_;
  std::vector<std::vector<int>> dofs_;  // coordinates each marker depends on
  std::vector<Eigen::Matrix3d> Sinv_;
  std::vector<double> log_det_;
  Eigen::Matrix3Xd offset_;   // last posterior residual of each marker
  std::vector<int> age_;      // frames since it was last seen (large: never)
  std::vector<Edge> edges_;
  std::vector<int> parent_, comp_rows_, comp_cols_, row_of_, col_of_, count_m_, count_p_, sol_;
  Eigen::MatrixXd cost_;
  Eigen::MatrixXd Hs_, HP_, Pjj_;  // scratch: H_i and P over the marker's coordinates
  Assignment hungarian_;
  int Find(int a);
};

struct InitialLabelingOptions {
  double gate = 0.12;        // m: a template marker farther than this from any point is missing
  double max_rms = 0.05;     // m: alignment residual of the matched markers
  double min_matched = 0.8;  // fraction of the protocol's markers that must be found
  int yaw_steps = 12;        // yaw hypotheses over 360°
};

struct InitialLabeling {
  bool ok = false;
  std::vector<int> point_of_marker;  // −1: missing
  double rms = 0, scale = 1, yaw = 0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  int matched = 0;
  Eigen::VectorXd z;  // LabelFromAnyPose: the pose its segments' fits give (empty otherwise)
};

// `model`: the model whose reference pose is the template (the reference model for a first
// labeling, the scaled and adjusted one for a reboot).
InitialLabeling LabelFromReferencePose(const Model& model,
                                       const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                       const InitialLabelingOptions& options = {});

struct AnyPoseLabelingOptions {
  double tolerance = 0.04;   // m: a distance within a segment's rigid cluster may be off by this
  double wand_tolerance = 0.08;  // m: the same for a wand marker (Marker::placement_free)
  double max_rms = 0.025;    // m: the segments' rigid fits, over the matched markers
  double min_matched = 0.8;  // fraction of the protocol's markers that must be found
  int beam = 32;             // hypotheses kept from segment to segment
  double max_tilt = 1.05;    // rad: the root's vertical axis from the lab's (nobody stands on their head)
  double max_twist = 1.2;    // rad: a segment's turn about its long axis from its parent costs a
                             // missing marker at this angle (quadratic)
  double max_turn = 3.0;     // rad: the same for any turn from its parent
};

// Labels from any pose, for a calibrated subject (its markers' places on its segments known):
// each segment's markers with its joint centre are a rigid cluster, their distances
// pose-invariant. The root's markers are matched to the points by their pairwise distances
// (at least 3), then segment by segment down the tree each one's markers by their distances to
// its joint centre (placed by its parent's fit) and to one another, or left missing; each
// hypothesis fits the segment's pose (its joint centre and markers; with one marker, the
// turn from its parent's orientation that brings it there) and the best `beam` go on. The best
// complete hypothesis is accepted by the fits' residual and the share of markers found; z is
// the pose its segments give (for the pose fit to start from). A protocol with twin markers
// (TwinMarkers: two on a segment mirroring each other across the bone, e.g. the epicondyles, the
// malleoli) is not labeled so: their cluster fits turned about the bone as well, and measured on the virtual
// lab's full-body set the search then swapped legs and sides (ok = false, no labels).
InitialLabeling LabelFromAnyPose(const Model& calibrated, const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                 const AnyPoseLabelingOptions& options = {});

// The first two markers of a segment (not the root) that mirror each other across its long axis
// within `tolerance` ("A and B"), or "" if none.
std::string TwinMarkers(const Model& model, double tolerance);

// Similarity transform (s, R, t) minimising Σ |s R a_i + t − b_i|² (Umeyama; rotation about z
// only when `yaw_only`), with s clamped to [s_min, s_max] before t is computed.
void FitSimilarity(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, bool yaw_only,
                   double s_min, double s_max, double* s, Eigen::Matrix3d* R, Eigen::Vector3d* t);

// The template: the protocol's markers in the reference pose (every angle zero) with the root at
// the origin; LabelFromReferencePose places and scales it on the cloud.
Eigen::Matrix3Xd ReferencePoseMarkers(const Model& model);

}  // namespace myolive::biomech
