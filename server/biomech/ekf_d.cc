// The dynamic EKF-D (the full body); the pendulum's fixed sizes are instantiated in
// pendulum_plant.cc.
#include "server/biomech/ekf_d.h"

#include "server/biomech/ekf_d_impl.h"

namespace myolive::biomech {

template class EkfDT<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace myolive::biomech
