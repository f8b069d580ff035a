#include "fixlag/pipeline/problem.hpp"

#include "fixlag/pipeline/gnss_cv_problem.hpp"
#include "fixlag/pipeline/gnss_odo_problem.hpp"

namespace fixlag::pipeline {

std::unique_ptr<Problem> makeProblem(const std::string& name, const ProblemOptions& options) {
  if (name == "gnss-cv") return makeGnssCvProblem(options);
  if (name == "gnss-odo") return makeGnssOdoProblem(options);
  return nullptr;
}

}  // namespace fixlag::pipeline
