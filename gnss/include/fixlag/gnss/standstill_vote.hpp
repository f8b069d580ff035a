// Standstill vote: one receiver position from every epoch of a standstill
// together. While the vehicle stands, its position is one unknown for all
// the standstill's pseudoranges (the receiver clock stays free per epoch,
// one ISB per extra constellation for the whole standstill), and an NLOS
// delay is a positive bias that every epoch repeats. The vote minimizes a
// one-sided cost over that batch: early residuals (a range shorter than the
// geometry allows) quadratic, late ones by a redescending Geman-McClure
// kernel, so NLOS delays of a few sigma and more stop pulling. The cost has
// several basins in a street canyon, so the position is searched on a grid
// around a guess (then refined), not by a local iteration from it.
// The vote is accepted only when the satellites whose mean residual over
// the standstill is small (inliers) outnumber the unknowns by a margin:
// with no redundancy among the inliers every subset fits itself and the
// minimum says nothing. Rationale and figures: docs/imu.md.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag::gnss {

struct StandstillVoteOptions {
  bool enabled = true;
  /// Epochs are taken at most this often (s): consecutive epochs repeat
  /// their multipath, and the search's cost grows with the lines kept.
  double sample_interval_s = 1.0;
  /// A standstill shorter than this (s) does not vote.
  double min_duration_s = 10.0;
  /// The vote is cast this long into the standstill (s), or at its end when
  /// that comes first (and after min_duration_s).
  double vote_after_s = 30.0;
  /// Grid around the guess: horizontal half-width and step, vertical
  /// half-width and step (m).
  double search_radius_m = 24.0;
  double search_step_m = 4.0;
  double height_radius_m = 15.0;
  double height_step_m = 5.0;
  /// Late-side width of the Geman-McClure kernel, on the residual over σ.
  double kernel_width = 2.0;
  /// A satellite is an inlier when the mean of its residuals over the
  /// standstill is within this (m).
  double inlier_m = 2.0;
  /// Accepted when inliers >= unknowns (3 + 1 clock + ISBs) + this.
  int min_redundancy = 2;
  /// gnss-imu with the velocity heading rule: a refused vote (the
  /// standstill position is not pinned by redundant clean satellites, so
  /// it slides when the car moves off and the GNSS velocity points the
  /// wrong way) leaves the heading to trajectory matching, which fits the
  /// track with a free offset; an accepted one keeps the velocity rule.
  bool choose_heading = true;
  /// gnss-imu: an accepted vote is also a position prior (measured not to
  /// help, off; docs/imu.md).
  bool position_prior = false;
  /// With position_prior, the accepted vote is a prior on the position of
  /// the epoch it is cast at: σ east/north and up (m). The vertical is loose:
  /// in a canyon the vote's height trades with the clock.
  double prior_sigma_horizontal_m = 1.0;
  double prior_sigma_vertical_m = 30.0;

  /// Ok, or the first figure out of range.
  Status validate() const;
};

struct StandstillVoteResult {
  bool accepted = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< ECEF, m: the cost's minimum found
  double cost = 0;
  int epochs = 0, satellites = 0, inliers = 0, unknowns = 0;
  std::string reason;  ///< why not accepted ("" when accepted)
};

class StandstillVote {
 public:
  explicit StandstillVote(const StandstillVoteOptions& options = {});

  /// Forget every epoch (a new standstill).
  void reset();
  /// Adds one standstill epoch's pseudoranges (skipped when within
  /// sample_interval_s of the last one taken, or with a non-finite field or
  /// a variance <= 0).
  void add(double time, std::span<const PseudorangeRecord> ranges);
  /// Seconds from the first epoch taken to the last one seen by add().
  double duration() const;
  int epochs() const { return epochs_; }

  /// The one-sided cost at `position` with clocks and ISBs profiled out
  /// (IRLS); per satellite (key satellite_id + 1000 * system) the mean
  /// residual (m) when `satellite_means` is given.
  double cost(const Eigen::Vector3d& position, std::vector<std::pair<int, double>>* satellite_means = nullptr) const;
  /// The grid search around `guess` (ECEF), refined, and the inlier test.
  StandstillVoteResult solve(const Eigen::Vector3d& guess) const;

 private:
  struct Line {
    Eigen::Vector3d satellite;
    double pseudorange, sigma;
    int epoch, system_slot, satellite_key;
  };
  StandstillVoteOptions options_;
  std::vector<Line> lines_;
  std::vector<int> systems_;  ///< constellation codes; slot 0 is the clock reference
  int epochs_ = 0;
  double first_time_ = 0, last_taken_ = 0, last_seen_ = 0;
};

}  // namespace fixlag::gnss
