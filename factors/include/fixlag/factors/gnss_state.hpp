// Where each quantity sits inside the state vectors of the reference problems
// (bench/PROBLEM.md). Every GNSS factor takes a GnssStateLayout instead of
// hard-coded offsets, so one factor class serves every problem.
#pragma once

namespace fixlag {

/// Problem gnss-cv: one vector variable per epoch,
/// [p(3) ECEF m, v(3) ECEF m/s, b clock m, d drift m/s, isb_1..isb_n m].
namespace cv_state {
inline constexpr int kPosition = 0;
inline constexpr int kVelocity = 3;
inline constexpr int kClock = 6;
inline constexpr int kDrift = 7;
inline constexpr int kIsb = 8;  ///< first ISB; ISB i is at kIsb + i
/// Dimension of the epoch variable with `n_isb` inter-system biases.
constexpr int dim(int n_isb) { return 8 + n_isb; }
}  // namespace cv_state

/// Problem gnss-odo: one vector variable per epoch [p(3) ECEF m, ψ heading rad
/// (body x axis from East towards North), b clock m, d drift m/s], plus one
/// static vector variable [isb_1..isb_n] (m) for the whole drive.
namespace odo_state {
inline constexpr int kPosition = 0;
inline constexpr int kHeading = 3;
inline constexpr int kClock = 4;
inline constexpr int kDrift = 5;
inline constexpr int kDim = 6;
}  // namespace odo_state

/// Problem gnss-imu: attitude R_k (body to ECEF) as its own SO(3) variable,
/// plus one vector variable per epoch [p(3), v(3), b_a(3) accelerometer bias
/// m/s², b_g(3) gyroscope bias rad/s, b clock m, d drift m/s, isb_1..isb_n m].
namespace imu_state {
inline constexpr int kPosition = 0;
inline constexpr int kVelocity = 3;
inline constexpr int kAccelBias = 6;
inline constexpr int kGyroBias = 9;
inline constexpr int kClock = 12;
inline constexpr int kDrift = 13;
inline constexpr int kIsb = 14;
constexpr int dim(int n_isb) { return 14 + n_isb; }
}  // namespace imu_state

/// Offsets of the quantities inside one epoch variable; -1 marks "not in this
/// variable". ISB i (0-based, one per non-reference constellation) is at
/// `isb + i` when the ISBs live in the epoch variable (isb >= 0); otherwise
/// they live in a separate variable (or there are none).
struct GnssStateLayout {
  int dim = 0;  ///< dimension of the epoch variable
  int position = 0;
  int velocity = -1;
  int heading = -1;
  int clock = -1;
  int drift = -1;
  int isb = -1;
  int n_isb = 0;  ///< number of ISBs (inside the epoch variable when isb >= 0)
  int accel_bias = -1;
  int gyro_bias = -1;

  /// Layout of gnss-cv (cv_state).
  static constexpr GnssStateLayout constantVelocity(int n_isb) {
    return {cv_state::dim(n_isb), cv_state::kPosition, cv_state::kVelocity, -1,
            cv_state::kClock,     cv_state::kDrift,    cv_state::kIsb,      n_isb};
  }
  /// Layout of gnss-odo (odo_state); the `n_isb` ISBs are in a static variable.
  static constexpr GnssStateLayout odometry(int n_isb = 0) {
    return {odo_state::kDim, odo_state::kPosition, -1, odo_state::kHeading,
            odo_state::kClock, odo_state::kDrift, -1, n_isb};
  }

  /// Layout of the vector variable of gnss-imu (imu_state).
  static constexpr GnssStateLayout imu(int n_isb) {
    return {imu_state::dim(n_isb), imu_state::kPosition, imu_state::kVelocity, -1,
            imu_state::kClock,     imu_state::kDrift,    imu_state::kIsb,      n_isb,
            imu_state::kAccelBias, imu_state::kGyroBias};
  }

  /// True when the ISBs are part of the epoch variable.
  constexpr bool isbInState() const { return isb >= 0; }

  /// True when every present offset lies inside [0, dim) (blocks of 3 for
  /// position and velocity, n_isb for the ISBs) and position and clock exist.
  constexpr bool valid() const {
    auto inside = [this](int off, int len) { return off >= 0 && off + len <= dim; };
    if (dim <= 0 || n_isb < 0 || !inside(position, 3) || !inside(clock, 1)) return false;
    if (velocity != -1 && !inside(velocity, 3)) return false;
    if (heading != -1 && !inside(heading, 1)) return false;
    if (drift != -1 && !inside(drift, 1)) return false;
    if (isb != -1 && !inside(isb, n_isb)) return false;
    if (accel_bias != -1 && !inside(accel_bias, 3)) return false;
    if (gyro_bias != -1 && !inside(gyro_bias, 3)) return false;
    return true;
  }
};

}  // namespace fixlag
