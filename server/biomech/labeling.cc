#include "server/biomech/labeling.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace myolive::biomech {

OnlineLabeler::OnlineLabeler(const Model& model, const OnlineLabelingOptions& o)
    : opt_(o), nm_(model.num_markers()), dofs_(nm_), Sinv_(nm_), log_det_(nm_),
      offset_(Eigen::Matrix3Xd::Zero(3, nm_)), age_(nm_, 1 << 20),
      parent_(nm_ + kMaxPoints), count_m_(nm_), count_p_(kMaxPoints), sol_(nm_),
      cost_(nm_, kMaxPoints + nm_), Hs_(3, model.num_dofs), HP_(3, model.num_dofs),
      Pjj_(model.num_dofs, model.num_dofs),
      hungarian_(nm_, kMaxPoints + nm_) {
  edges_.reserve(static_cast<size_t>(nm_) * 32);
  comp_rows_.reserve(nm_), comp_cols_.reserve(kMaxPoints);
  row_of_.assign(nm_, -1), col_of_.assign(kMaxPoints, -1);
  for (int i = 0; i < nm_; ++i) {
    for (int j = 0; j < model.num_dofs; ++j) {
      int a = model.markers[i].body;
      while (a >= 0 && a != model.dof_body[j]) a = model.bodies[a].parent;
      if (a >= 0) dofs_[i].push_back(j);
    }
  }
}

void OnlineLabeler::Remember(const Eigen::Ref<const Eigen::VectorXd>& y,
                             const Eigen::Ref<const Eigen::VectorXd>& m, bool reset) {
  constexpr int kNever = 1 << 20;
  for (int i = 0; i < nm_; ++i) {
    const Eigen::Vector3d r = y.segment<3>(3 * i) - m.segment<3>(3 * i);
    if (r.allFinite() && r.norm() <= opt_.max_residual) {
      offset_.col(i) = r;
      age_[i] = 0;
    } else if (reset || r.allFinite()) {
      offset_.col(i).setZero();
      age_[i] = kNever;
    } else if (age_[i] < kNever) {
      ++age_[i];
    }
  }
}

int OnlineLabeler::Find(int a) {
  while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
  return a;
}

LabelingStats OnlineLabeler::Label(const Model& model, const KinematicsWorkspace& kin,
                                   const Eigen::Ref<const Eigen::MatrixXd>& P_pred,
                                   const Eigen::Ref<const Eigen::MatrixXd>& dP,
                                   const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                   Eigen::VectorXd* y, int* marker_of_point) {
  const int np = std::min<int>(static_cast<int>(points.cols()), kMaxPoints);
  LabelingStats st;
  y->setConstant(NAN);
  for (int j = 0; j < np; ++j) marker_of_point[j] = -1;
  // Gating: S_i over the coordinates marker i depends on.
  edges_.clear();
  const double r2max = opt_.max_radius * opt_.max_radius;
  for (int i = 0; i < nm_; ++i) {
    const auto& d = dofs_[i];
    const int k = static_cast<int>(d.size());
    for (int c = 0; c < k; ++c) Hs_.col(c) = kin.H.block<3, 1>(3 * i, d[c]);
    const double base = model.markers[i].sigma > 0
                            ? model.markers[i].sigma * model.markers[i].sigma
                            : opt_.sigma_m2;
    // With a recent residual: predicted at m̂ + residual, whose uncertainty is only what the
    // prediction added (dP) plus the artefact's drift since it was seen. When that tight gate
    // finds nothing, the marker is searched again around m̂ with the full prediction
    // covariance (a fast movement, or a residual that changed).
    const double recent = opt_.sigma_track2 + age_[i] * opt_.sigma_drift2;
    const size_t first_edge = edges_.size();
    for (int pass = recent < base ? 0 : 1; pass < (recent < base ? 1 : 2) && edges_.size() == first_edge; ++pass) {
      const bool memory = pass == 0;
      const Eigen::Ref<const Eigen::MatrixXd>& P = memory ? dP : P_pred;
      auto Pjj = Pjj_.topLeftCorner(k, k);
      for (int b = 0; b < k; ++b)
        for (int a = 0; a < k; ++a) Pjj(a, b) = P(d[a], d[b]);
      auto HP = HP_.leftCols(k);
      HP.noalias() = Hs_.leftCols(k) * Pjj;
      Eigen::Matrix3d S;
      S.noalias() = HP * Hs_.leftCols(k).transpose();
      S.diagonal().array() += memory ? recent : base;
      Sinv_[i] = S.inverse();
      log_det_[i] = std::log(S.determinant());
      const Eigen::Vector3d m = kin.m.segment<3>(3 * i) +
                                (memory ? Eigen::Vector3d(offset_.col(i)) : Eigen::Vector3d::Zero());
      for (int j = 0; j < np; ++j) {
        const Eigen::Vector3d e = points.col(j) - m;
        if (e.squaredNorm() > r2max) continue;
        const double d2 = e.dot(Sinv_[i] * e);
        // Cost: the negative log-likelihood d² + ln|S_i|, so that a marker with a wide gate
        // does not take a point that a marker with a tight one explains better.
        if (d2 <= opt_.gate_chi2 && edges_.size() < edges_.capacity())
          edges_.push_back({i, j, d2 + log_det_[i]});
      }
    }
  }
  // Components of the gating graph (markers 0…nm−1, points nm…).
  for (int a = 0; a < nm_ + np; ++a) parent_[a] = a;
  std::fill(count_m_.begin(), count_m_.end(), 0);
  std::fill(count_p_.begin(), count_p_.begin() + np, 0);
  for (const Edge& e : edges_) {
    ++count_m_[e.marker], ++count_p_[e.point];
    parent_[Find(e.marker)] = Find(nm_ + e.point);
  }
  // Unambiguous edges directly; components with conflicts by the Hungarian method.
  auto accept = [&](int i, int j) {
    y->segment<3>(3 * i) = points.col(j);
    marker_of_point[j] = i;
    ++st.assigned;
  };
  for (const Edge& e : edges_)
    if (count_m_[e.marker] == 1 && count_p_[e.point] == 1) accept(e.marker, e.point);
  for (int root_marker = 0; root_marker < nm_; ++root_marker) {
    if (count_m_[root_marker] == 0) continue;
    const int root = Find(root_marker);
    // Gather the component once, from its first marker.
    bool first = true, conflict = false;
    for (int i = 0; i < root_marker; ++i)
      if (count_m_[i] > 0 && Find(i) == root) first = false;
    if (!first) continue;
    comp_rows_.clear(), comp_cols_.clear();
    for (const Edge& e : edges_) {
      if (Find(e.marker) != root) continue;
      conflict |= count_m_[e.marker] > 1 || count_p_[e.point] > 1;
      if (row_of_[e.marker] < 0) row_of_[e.marker] = static_cast<int>(comp_rows_.size()), comp_rows_.push_back(e.marker);
      if (col_of_[e.point] < 0) col_of_[e.point] = static_cast<int>(comp_cols_.size()), comp_cols_.push_back(e.point);
    }
    if (conflict) {
      ++st.conflicts;
      const int r = static_cast<int>(comp_rows_.size()), c = static_cast<int>(comp_cols_.size());
      // Columns: the component's points, then one "lost" dummy per marker at the gate's cost.
      auto C = cost_.topLeftCorner(r, c + r);
      C.setConstant(1e9);
      for (int a = 0; a < r; ++a) C(a, c + a) = opt_.gate_chi2 + log_det_[comp_rows_[a]];
      for (const Edge& e : edges_)
        if (Find(e.marker) == root) C(row_of_[e.marker], col_of_[e.point]) = e.d2;
      hungarian_.Solve(C, sol_.data());
      for (int a = 0; a < r; ++a)
        if (sol_[a] < c) accept(comp_rows_[a], comp_cols_[sol_[a]]);
    }
    for (int i : comp_rows_) row_of_[i] = -1;
    for (int j : comp_cols_) col_of_[j] = -1;
  }
  st.lost = nm_ - st.assigned;
  st.unassigned_points = np - st.assigned;
  return st;
}

Eigen::Matrix3Xd ReferencePoseMarkers(const Model& model) {
  KinematicsWorkspace kin(model);
  CalcBodyPoses(model, Eigen::VectorXd::Zero(model.num_dofs), &kin);
  CalcMarkerPositions(model, &kin);
  return Eigen::Map<const Eigen::Matrix3Xd>(kin.m.data(), 3, model.num_markers());
}

void FitSimilarity(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, bool yaw_only,
                   double s_min, double s_max, double* s, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  const Eigen::Vector3d ca = a.rowwise().mean(), cb = b.rowwise().mean();
  const Eigen::Matrix3Xd A = a.colwise() - ca, B = b.colwise() - cb;
  if (yaw_only) {
    double sxx = 0, sxy = 0;
    for (int i = 0; i < A.cols(); ++i) {
      sxx += A(0, i) * B(0, i) + A(1, i) * B(1, i);
      sxy += A(0, i) * B(1, i) - A(1, i) * B(0, i);
    }
    const double th = std::atan2(sxy, sxx);
    *R = Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(B * A.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
    *R = svd.matrixU() * D * svd.matrixV().transpose();
  }
  const double var = A.squaredNorm();
  *s = std::clamp(var > 0 ? ((*R) * A).cwiseProduct(B).sum() / var : 1.0, s_min, s_max);
  *t = cb - *s * (*R) * ca;
}

InitialLabeling LabelFromReferencePose(const Model& model,
                                       const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                       const InitialLabelingOptions& o) {
  InitialLabeling out;
  const int nm = model.num_markers(), np = std::min<int>(points.cols(), kMaxPoints);
  out.point_of_marker.assign(nm, -1);
  if (nm == 0 || np < 3) return out;
  const Eigen::Matrix3Xd T = ReferencePoseMarkers(model);
  // Robust placement: medians of the cloud against the template's.
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  std::vector<double> px(np), py(np), pz(np), tz(nm);
  for (int j = 0; j < np; ++j) px[j] = points(0, j), py[j] = points(1, j), pz[j] = points(2, j);
  for (int i = 0; i < nm; ++i) tz[i] = T(2, i);
  const Eigen::Vector3d cloud_c(median(px), median(py), median(pz));
  const double t_floor = T.row(2).minCoeff();
  double s0 = (cloud_c.z() - 0) / std::max(1e-3, median(tz) - t_floor + 0.02);
  s0 = std::clamp(s0, 0.6, 1.6);
  const Eigen::Vector3d t_c(T.row(0).mean(), T.row(1).mean(), median(tz));
  // Nearest point of each template marker; cost capped at the gate.
  const double gate2 = o.gate * o.gate;
  auto score = [&](double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                   std::vector<int>* nn) {
    double total = 0;
    for (int i = 0; i < nm; ++i) {
      const Eigen::Vector3d q = s * R * T.col(i) + t;
      double best = gate2;
      int arg = -1;
      for (int j = 0; j < np; ++j) {
        const double d = (points.col(j) - q).squaredNorm();
        if (d < best) best = d, arg = j;
      }
      total += best;
      if (nn) (*nn)[i] = arg;
    }
    return total;
  };
  double best_score = std::numeric_limits<double>::infinity(), best_s = s0;
  Eigen::Matrix3d best_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d best_t = Eigen::Vector3d::Zero();
  std::vector<int> nn(nm);
  for (int h = 0; h < o.yaw_steps; ++h) {
    double s = s0;
    Eigen::Matrix3d R =
        Eigen::AngleAxisd(2 * M_PI * h / o.yaw_steps, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Vector3d t = cloud_c - s * R * t_c;
    // Similarity ICP on nearest neighbours (yaw only first, then full rotation).
    for (int it = 0; it < 8; ++it) {
      score(s, R, t, &nn);
      int k = 0;
      for (int i = 0; i < nm; ++i) k += nn[i] >= 0;
      if (k < 4) break;
      Eigen::Matrix3Xd a(3, k), b(3, k);
      for (int i = 0, c = 0; i < nm; ++i)
        if (nn[i] >= 0) a.col(c) = T.col(i), b.col(c) = points.col(nn[i]), ++c;
      FitSimilarity(a, b, it < 4, 0.6, 1.6, &s, &R, &t);
    }
    const double sc = score(s, R, t, nullptr);
    if (sc < best_score) best_score = sc, best_s = s, best_R = R, best_t = t;
  }
  // Globally optimal assignment at the best alignment: markers × (points + one dummy each).
  Eigen::MatrixXd C = Eigen::MatrixXd::Constant(nm, np + nm, 1e9);
  for (int i = 0; i < nm; ++i) {
    const Eigen::Vector3d q = best_s * best_R * T.col(i) + best_t;
    for (int j = 0; j < np; ++j) C(i, j) = std::min(1e9, (points.col(j) - q).squaredNorm());
    C(i, np + i) = gate2;
  }
  for (int i = 0; i < nm; ++i)
    for (int j = 0; j < np; ++j)
      if (C(i, j) > gate2) C(i, j) = 1e9;
  Assignment hungarian(nm, np + nm);
  std::vector<int> sol(nm);
  hungarian.Solve(C, sol.data());
  double ss = 0;
  for (int i = 0; i < nm; ++i)
    if (sol[i] < np) {
      out.point_of_marker[i] = sol[i];
      ss += C(i, sol[i]);
      ++out.matched;
    }
  out.scale = best_s;
  out.yaw = std::atan2(best_R(1, 0), best_R(0, 0));
  out.translation = best_t;
  out.rms = out.matched ? std::sqrt(ss / out.matched) : INFINITY;
  out.ok = out.matched >= o.min_matched * nm && out.rms <= o.max_rms;
  return out;
}

}  // namespace myolive::biomech
