#include "server/biomech/model.h"

namespace myolive::biomech {

namespace {
template <class I, class V>
I FindByName(const V& items, const std::string& name) {
  for (int i = 0; i < static_cast<int>(items.size()); ++i)
    if (items[i].name == name) return I(i);
  return I();
}
}  // namespace

BodyIndex Model::FindBody(const std::string& n) const { return FindByName<BodyIndex>(bodies, n); }
MarkerIndex Model::FindMarker(const std::string& n) const {
  return FindByName<MarkerIndex>(markers, n);
}
DofIndex Model::FindDof(const std::string& n) const {
  for (int i = 0; i < num_dofs; ++i)
    if (dof_names[i] == n) return DofIndex(i);
  return DofIndex();
}

double ScaleValue(const ScaleAxis& a, const Eigen::VectorXd& k) {
  if (a.count == 0) return 1.0;
  double s = 0;
  for (int i = 0; i < a.count; ++i) s += k[a.factor[i]];
  return s / a.count;
}

Eigen::Vector3d BodyScale(const Body& b, const Eigen::VectorXd& k) {
  return {ScaleValue(b.scale[0], k), ScaleValue(b.scale[1], k), ScaleValue(b.scale[2], k)};
}

void ApplyScaleFactors(const Eigen::VectorXd& k, Model* model) {
  model->k = k;
  for (Body& b : model->bodies) {
    const Eigen::Vector3d s_P =
        b.parent < 0 ? Eigen::Vector3d::Ones() : BodyScale(model->bodies[b.parent], k);
    b.p_PJ = s_P.cwiseProduct(b.p_PJ_ref);
  }
  for (Marker& m : model->markers)
    m.p_BM = BodyScale(model->bodies[m.body], k).cwiseProduct(m.p_BM_ref);
}

}  // namespace myolive::biomech
