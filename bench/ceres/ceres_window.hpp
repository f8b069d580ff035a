// Problem gnss-cv of PROBLEM.md solved by a Ceres sliding window: the
// baseline fixlag is compared with (docs/ceres_baseline.md).
//
// Each epoch: its state (and ISBs) and factors are added to a ceres::Problem,
// the window is re-solved from the previous solution (warm start), and every
// epoch older than t_k − lag is marginalized by a Schur complement into a
// linear prior on the states it connects to. The model is fixlag's gnss-cv
// (gnss/src/gnss_cv_problem.cpp) without its robustness policies:
//  - state x_k = [p(3), v(3), b, d]; one 1-D ISB variable per epoch and
//    non-reference constellation, chained by a random walk; a constellation
//    first seen at a later epoch starts its chain with a prior
//    N(median residual, 1000²), as fixlag does;
//  - epoch 0: priors from fixlag's robust single-epoch fix
//    (gnss::robustSingleEpochFixOptions(), the fix fixlag uses with
//    nlos_aware_initial_fix off); epochs before the first fix are skipped;
//  - whole-ms receiver clock jumps removed from the pseudoranges with
//    fixlag's detector (gnss::checkClockJump on the same residuals), a
//    larger non-ms discontinuity frees that step's clock (q_b = 1e10/Δ);
//  - the kernel on the pseudorange factors only, as a Ceres loss.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag::bench {

struct CeresWindowOptions {
  std::string kernel = "l2";  ///< l2 | huber | cauchy (PROBLEM.md's parameters)
  double lag = 10.0;          ///< s
  int max_iterations = 10;    ///< per epoch
  bool dogleg = true;         ///< false: Levenberg-Marquardt
  /// Ceres' convergence tolerances (its defaults unless changed).
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
};

/// What one epoch gave.
struct CeresEpoch {
  double time = 0;
  bool solved = false;
  std::string failure;                               ///< when !solved
  Eigen::Vector3d filtered = Eigen::Vector3d::Zero();  ///< ECEF, right after the epoch's solve
  double latency_us = 0;  ///< adding the epoch ... newest estimate, marginalization included
  int iterations = 0;     ///< Ceres iterations of the epoch's solve
  int window_epochs = 0;  ///< epochs in the window after marginalization
};

class CeresWindow {
 public:
  /// Fails (invalid argument) for an unknown kernel or a lag <= 0.
  static Result<std::unique_ptr<CeresWindow>> make(const CeresWindowOptions& options);
  ~CeresWindow();
  CeresWindow(const CeresWindow&) = delete;
  CeresWindow& operator=(const CeresWindow&) = delete;

  /// Adds, solves and marginalizes one epoch; times it all.
  CeresEpoch addEpoch(const Epoch& epoch);

 private:
  explicit CeresWindow(const CeresWindowOptions& options);

  /// One epoch's variables; the deque keeps their addresses stable, which
  /// Ceres' parameter blocks need.
  struct State {
    double time = 0;
    double x[8] = {};
    std::vector<double> isb;     ///< per ISB slot known at this epoch
    std::vector<char> has_isb;   ///< the slot's variable exists at this epoch
  };

  void registerConstellations(const Epoch& epoch);
  int slotOf(int system) const;
  bool hasMeasurementOf(const Epoch& epoch, int slot) const;
  double isbGuess(const Epoch& epoch, int slot, const Eigen::Vector3d& p, double b, double correction) const;
  /// The first state (from the single-epoch fix); false with `why` when there is none yet.
  bool addFirst(const Epoch& epoch, std::string& why);
  /// The next state linked to the newest; false with `why` when the epoch is refused.
  bool addNext(const Epoch& epoch, std::string& why);
  /// The epoch's pseudorange factors on `state` with ranges ρ − correction.
  bool addPseudoranges(const Epoch& epoch, State& state, double correction, std::string& why);
  /// Replaces the oldest epoch and every factor on it by a linear prior on
  /// the variables those factors connect it to.
  void marginalizeOldest();
  /// The ISB variable of `slot` at `state`, with the prior of a chain's first one when `with_prior`.
  void addIsb(State& state, std::size_t slot, double value, bool with_prior);
  /// Removes the newest state, its variables and factors (a refused epoch).
  void dropNewest();

  CeresWindowOptions options_;
  std::unique_ptr<ceres::LossFunction> loss_;  ///< shared by the pseudorange factors (not owned by the problem)
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Options solver_options_;
  std::deque<State> window_;
  int reference_ = -1;
  std::vector<int> isb_systems_;
  double clock_correction_ = 0;  ///< m, whole-ms jumps removed so far
};

/// The Ceres loss for a kernel of PROBLEM.md's table (nullptr for l2), or
/// invalid argument for a kernel Ceres has no loss function for.
Result<std::unique_ptr<ceres::LossFunction>> makeCeresLoss(const std::string& kernel);

}  // namespace fixlag::bench
