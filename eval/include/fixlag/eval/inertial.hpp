// What the runner adds for problem gnss-imu (docs/outputs.md, docs/imu.md):
// epochs made from the IMU alone through GNSS gaps, the full-state truth of
// the simulator (`_truth.txt`) with attitude errors, the consistency of the
// newest state's position covariance, and the IMU events of the run.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/eval/streaming_quantiles.hpp"

namespace fixlag::eval {

/// gnss-imu's per-epoch extras (EpochOutcome::inertial).
struct InertialOutcome {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< ECEF, m/s
  Eigen::Vector3d roll_pitch_yaw = Eigen::Vector3d::Zero();  ///< rad, gnss::rollPitchYaw()
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Identity();    ///< body to ECEF
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  /// Marginal covariance of the filtered position (ECEF, m²), from the update.
  std::optional<Eigen::Matrix3d> position_covariance;
  bool imu_only = false;       ///< made from the IMU alone (a GNSS gap)
  bool zero_velocity = false;  ///< zero-velocity factors added
  bool heading_known = false;
};

/// One line of the simulator's `_truth.txt`.
struct StateTruth {
  double time = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Identity();  ///< body to ECEF
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero(), gyro_bias = Eigen::Vector3d::Zero();
};

/// Reads a `_truth.txt` (21 columns, `#` comments): an error naming the file,
/// line and field for a bad line, or for a file without a state.
Result<std::vector<StateTruth>> loadStateTruth(const std::string& path);

/// The truth state within `tolerance` s of t (nearest), or nullptr. `truth` sorted by time.
const StateTruth* nearestState(const std::vector<StateTruth>& truth, double t, double tolerance = 1e-3);

/// Splits the IMU records of an epoch that comes after a GNSS gap into
/// epochs of their own at the GNSS rate (each with the records up to its
/// time and no pseudorange), so that the smoother keeps its epochs through
/// the gap. The rate is the smallest step between epochs seen so far; a gap
/// is a step longer than 1.5 of them.
class GnssGapFiller {
 public:
  /// The epochs to run in order: the IMU-only ones, then `epoch` itself
  /// with the records after the last of them.
  std::vector<Epoch> split(Epoch&& epoch);

 private:
  double last_time_ = 0;
  bool have_last_ = false;
  double period_ = 0;  ///< 0 until two epochs were seen
};

/// Running statistics of the gnss-imu extras over the final epochs.
class InertialScorer {
 public:
  explicit InertialScorer(std::vector<StateTruth> truth = {}) : truth_(std::move(truth)) {}
  /// One final epoch: `filtered` its position, `truth` its point3 truth.
  void add(double time, bool solved, const Eigen::Vector3d& filtered, const std::optional<Eigen::Vector3d>& truth,
           const std::optional<InertialOutcome>& inertial);
  void addEvents(const std::vector<std::pair<std::string, int>>& events);
  void countGapEpoch() { ++gap_epochs_; }
  /// summary.json `imu` (docs/outputs.md).
  nlohmann::json json(const std::string& grade, const std::string& truth_state_path) const;

  // For tests.
  long insideEllipsoid() const { return inside_95_; }
  long withCovariance() const { return with_covariance_; }

 private:
  std::vector<StateTruth> truth_;
  std::map<std::string, long> events_;
  long gap_epochs_ = 0, imu_only_solved_ = 0, zero_velocity_ = 0;
  long inside_95_ = 0, with_covariance_ = 0;
  bool moving_ = false;  ///< the truth speed has exceeded 1 m/s
  StreamingQuantiles roll_, pitch_, yaw_, yaw_moving_;  ///< |error| deg
  StreamingQuantiles gap_2d_;  ///< 2D error of solved IMU-only epochs, m
};

/// Trajectory CSV columns gnss-imu adds (after the common ones) and one
/// row's values ("" values for an unsolved epoch).
const char* inertialCsvHeader();
std::string inertialCsvColumns(const std::optional<InertialOutcome>& inertial, const Eigen::Vector3d& position);

}  // namespace fixlag::eval
