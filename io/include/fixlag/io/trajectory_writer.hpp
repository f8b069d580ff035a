// Per-epoch trajectory CSV: one row per epoch with the estimate, its geodetic
// coordinates and, when ground truth is known, the error against it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <fstream>
#include <optional>
#include <ostream>
#include <string>

namespace fixlag::io {

/// The values of one CSV row. Build it with makeTrajectoryRow(), which
/// derives the geodetic and error columns from the position and the truth.
struct TrajectoryRow {
  double t = 0;
  Eigen::Vector3d ecef = Eigen::Vector3d::Zero();  ///< m
  double lat_deg = 0;
  double lon_deg = 0;
  double h_m = 0;
  /// estimate − truth in East-North-Up at the truth point; empty without truth.
  std::optional<Eigen::Vector3d> enu_error;
  std::optional<double> err_2d;  ///< horizontal (East-North) error
  std::optional<double> err_3d;
  double clock_m = 0;            ///< receiver clock bias, m
  int n_used = 0;                ///< pseudoranges used in the epoch
  int n_downweighted = 0;        ///< of those, with a robust weight below 0.5
};

TrajectoryRow makeTrajectoryRow(double t, const Eigen::Vector3d& ecef,
                                const std::optional<Eigen::Vector3d>& truth_ecef,
                                double clock_m, int n_used, int n_downweighted);

class TrajectoryWriter {
 public:
  /// The header line, without newline.
  static const char* header();

  /// Writes to a caller-owned stream (the header at once).
  explicit TrajectoryWriter(std::ostream& out);
  /// Writes to a file; check ok().
  explicit TrajectoryWriter(const std::string& path);

  void write(const TrajectoryRow& row);
  /// False if the file could not be opened or a write failed.
  bool ok() const;
  void flush();

 private:
  std::ofstream file_;
  std::ostream* out_ = nullptr;
};

/// One row as CSV text, without newline.
std::string formatTrajectoryRow(const TrajectoryRow& row);

}  // namespace fixlag::io
