#include "server/biomech/ekf_d_process_model.h"

#include <Eigen/QR>
#include <stdexcept>
#include <utility>

namespace myolive::biomech {

namespace {

template <class E>
E ParseChoice(const std::string& s, const char* what, std::initializer_list<std::pair<const char*, E>> choices) {
  std::string names;
  for (const auto& [name, value] : choices) {
    if (s == name) return value;
    names += std::string(names.empty() ? "" : "|") + name;
  }
  throw std::invalid_argument(std::string("unknown ") + what + " '" + s + "' (" + names + ")");
}

}  // namespace

EkfDIntegrator ParseEkfDIntegrator(const std::string& s) {
  return ParseChoice<EkfDIntegrator>(s, "integrator", {{"euler", EkfDIntegrator::kForwardEuler},
                                                        {"heun", EkfDIntegrator::kHeun},
                                                        {"trapezoidal", EkfDIntegrator::kTrapezoidal}});
}
EkfDTransition ParseEkfDTransition(const std::string& s) {
  return ParseChoice<EkfDTransition>(s, "transition matrix", {{"1", EkfDTransition::kFirstOrder},
                                                               {"2", EkfDTransition::kSecondOrder},
                                                               {"exp", EkfDTransition::kExponential}});
}
EkfDProcessNoise ParseEkfDProcessNoise(const std::string& s) {
  return ParseChoice<EkfDProcessNoise>(s, "process noise", {{"1", EkfDProcessNoise::kFirstOrder},
                                                             {"vanloan", EkfDProcessNoise::kVanLoan}});
}
EkfDLinearization ParseEkfDLinearization(const std::string& s) {
  return ParseChoice<EkfDLinearization>(s, "linearization", {{"full", EkfDLinearization::kFull},
                                                              {"simplified", EkfDLinearization::kSimplified}});
}
void DynamicPlant::EffortPseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& dT, Eigen::Ref<Eigen::MatrixXd> Dp,
                                       Eigen::Ref<Eigen::MatrixXd> Z) const {
  // Dᵀ = Q R = [Q₁ Q₂] [R₁; 0]: D⁺ = Q₁ R₁⁻ᵀ, Z = Q₂.
  const int nz = static_cast<int>(dT.rows()), nT = static_cast<int>(dT.cols());
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(dT.transpose());
  const Eigen::MatrixXd Q = qr.householderQ();
  Dp = Q.leftCols(nz);
  qr.matrixQR().topRows(nz).triangularView<Eigen::Upper>().transpose().solveInPlace<Eigen::OnTheRight>(Dp);
  Z = Q.rightCols(nT - nz);
}

std::string ToString(EkfDIntegrator v) {
  return v == EkfDIntegrator::kForwardEuler ? "euler" : v == EkfDIntegrator::kHeun ? "heun" : "trapezoidal";
}
std::string ToString(EkfDTransition v) {
  return v == EkfDTransition::kFirstOrder ? "1" : v == EkfDTransition::kSecondOrder ? "2" : "exp";
}
std::string ToString(EkfDProcessNoise v) { return v == EkfDProcessNoise::kFirstOrder ? "1" : "vanloan"; }
std::string ToString(EkfDLinearization v) { return v == EkfDLinearization::kFull ? "full" : "simplified"; }

}  // namespace myolive::biomech
