#include "fixlag/gnss/problem.hpp"

#include "fixlag/gnss/gnss_cv_problem.hpp"
#include "fixlag/gnss/gnss_odo_problem.hpp"

namespace fixlag::gnss {

std::unique_ptr<Problem> makeProblem(const std::string& name, const ProblemOptions& options) {
  if (name == "gnss-cv") return makeGnssCvProblem(options);
  if (name == "gnss-odo") return makeGnssOdoProblem(options);
  return nullptr;
}

}  // namespace fixlag::gnss
