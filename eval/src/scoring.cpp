#include "fixlag/eval/scoring.hpp"

#include "fixlag/common/geodesy.hpp"

namespace fixlag::eval {

TruthError truthError(const Eigen::Vector3d& estimate_ecef, const Eigen::Vector3d& truth_ecef) {
  TruthError e;
  e.enu = ecefToEnu(estimate_ecef, truth_ecef);
  e.horizontal_m = e.enu.head<2>().norm();
  // The norm of the ENU vector. |estimate - truth| in ECEF is the same in
  // exact arithmetic but differs in the last bits, so only one may be used.
  e.spatial_m = e.enu.norm();
  return e;
}

}  // namespace fixlag::eval
