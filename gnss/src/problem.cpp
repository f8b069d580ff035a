#include "fixlag/gnss/problem.hpp"

#include "fixlag/gnss/gnss_cv_problem.hpp"
#include "fixlag/gnss/gnss_imu_problem.hpp"
#include "fixlag/gnss/gnss_odo_problem.hpp"

namespace fixlag::gnss {

Status ProblemOptions::validate() const {
  if (Status s = lock_in.validate(); !s.ok()) return s.withContext("lock_in");
  if (Status s = skew_adaptation.validate(); !s.ok()) return s.withContext("skew_adaptation");
  if (Status s = start_window.validate(); !s.ok()) return s.withContext("start_window");
  if (Status s = auto_adaptation.validate(); !s.ok()) return s.withContext("auto_adaptation");
  if (Status s = imu.validate(); !s.ok()) return s.withContext("imu");
  if (Status s = wet_delay.validate(); !s.ok()) return s.withContext("wet_delay");
  return Status::success();
}

Result<std::unique_ptr<Problem>> makeProblem(const std::string& name, const ProblemOptions& options) {
  if (name == "gnss-cv") return makeGnssCvProblem(options);
  if (name == "gnss-odo") return makeGnssOdoProblem(options);
  if (name == "gnss-imu") return makeGnssImuProblem(options);
  return Status::notFound("unknown problem '" + name + "'; use gnss-cv, gnss-odo or gnss-imu");
}

}  // namespace fixlag::gnss
