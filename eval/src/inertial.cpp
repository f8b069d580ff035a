#include "fixlag/eval/inertial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/eval/scoring.hpp"
#include "fixlag/gnss/gnss_imu_problem.hpp"

namespace fixlag::eval {
namespace {

constexpr double kChi2_3dof_95 = 7.814727903251178;  // P(χ²₃ ≤ x) = 0.95
constexpr double kDeg = 180.0 / std::numbers::pi;

double wrapAngle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

nlohmann::json statsJson(const StreamingQuantiles& v) {
  const auto s = errorStats(v);
  return s ? io::toJson(*s) : nlohmann::json(nullptr);
}

}  // namespace

Result<std::vector<StateTruth>> loadStateTruth(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::ioError("cannot read truth-state file '" + path + "'");
  std::vector<StateTruth> out;
  std::string line;
  int number = 0;
  static const char* kFields[] = {"t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz",
                                  "bax", "bay", "baz", "bgx", "bgy", "bgz"};
  while (std::getline(in, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream words(line);
    double v[17];
    for (int i = 0; i < 17; ++i) {
      std::string w;
      if (!(words >> w))
        return Status::parseError(path + ":" + std::to_string(number) + ": field " + kFields[i] +
                                  " missing (a _truth.txt line has 21 columns)");
      char* end = nullptr;
      v[i] = std::strtod(w.c_str(), &end);
      if (end == w.c_str() || *end != '\0' || !std::isfinite(v[i]))
        return Status::parseError(path + ":" + std::to_string(number) + ": field " + kFields[i] + " is '" + w +
                                  "', not a finite number");
    }
    StateTruth s;
    s.time = v[0];
    s.position = {v[1], v[2], v[3]};
    s.velocity = {v[4], v[5], v[6]};
    Eigen::Quaterniond q(v[7], v[8], v[9], v[10]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3))
      return Status::parseError(path + ":" + std::to_string(number) + ": the quaternion (qw qx qy qz) is not a unit quaternion");
    s.attitude = q.normalized().toRotationMatrix();
    s.accel_bias = {v[11], v[12], v[13]};
    s.gyro_bias = {v[14], v[15], v[16]};
    if (!out.empty() && !(s.time > out.back().time))
      return Status::parseError(path + ":" + std::to_string(number) + ": field t does not increase");
    out.push_back(s);
  }
  if (out.empty()) return Status::parseError(path + ": no state line (t x y z vx vy vz qw qx qy qz ...)");
  return out;
}

const StateTruth* nearestState(const std::vector<StateTruth>& truth, double t, double tolerance) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), t,
                                   [](const StateTruth& s, double v) { return s.time < v; });
  const StateTruth* best = nullptr;
  if (it != truth.end()) best = &*it;
  if (it != truth.begin() && (!best || t - (it - 1)->time < best->time - t)) best = &*(it - 1);
  if (best && std::abs(best->time - t) <= tolerance) return best;
  return nullptr;
}

std::vector<Epoch> GnssGapFiller::split(Epoch&& epoch) {
  std::vector<Epoch> out;
  if (have_last_ && period_ > 0 && epoch.time - last_time_ > 1.5 * period_) {
    const long n = static_cast<long>(std::floor((epoch.time - last_time_) / period_ - 0.5));
    std::size_t next = 0;
    for (long i = 1; i <= n; ++i) {
      Epoch e;
      // On the microsecond grid of the text format, so that the sample at
      // the epoch's time (the simulator puts one there) belongs to it.
      e.time = std::round((last_time_ + static_cast<double>(i) * period_) * 1e6) / 1e6;
      while (next < epoch.imu.size() && epoch.imu[next].time <= e.time) e.imu.push_back(epoch.imu[next++]);
      out.push_back(std::move(e));
    }
    epoch.imu.erase(epoch.imu.begin(), epoch.imu.begin() + static_cast<std::ptrdiff_t>(next));
  }
  if (have_last_) {
    const double step = epoch.time - (out.empty() ? last_time_ : out.back().time);
    if (out.empty() && step > 0) period_ = period_ > 0 ? std::min(period_, step) : step;
  }
  last_time_ = epoch.time;
  have_last_ = true;
  out.push_back(std::move(epoch));
  return out;
}

void InertialScorer::add(double time, bool solved, const Eigen::Vector3d& filtered,
                         const std::optional<Eigen::Vector3d>& truth, const std::optional<InertialOutcome>& in) {
  if (!solved || !in) return;
  if (in->imu_only) ++imu_only_solved_;
  if (in->zero_velocity) ++zero_velocity_;
  if (truth) {
    if (in->imu_only) gap_2d_.add(truthError(filtered, *truth).horizontal_m);
    if (in->position_covariance) {
      const Eigen::Vector3d e = filtered - *truth;
      const Eigen::Matrix3d& P = *in->position_covariance;
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(P);
      if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
        ++with_covariance_;
        if (e.dot(ldlt.solve(e)) <= kChi2_3dof_95) ++inside_95_;
      }
    }
  }
  if (const StateTruth* s = nearestState(truth_, time)) {
    const Eigen::Vector3d t = gnss::rollPitchYaw(s->attitude, s->position);
    const Eigen::Vector3d d = in->roll_pitch_yaw - t;
    const double yaw = std::abs(wrapAngle(d[2])) * kDeg;
    roll_.add(std::abs(wrapAngle(d[0])) * kDeg);
    pitch_.add(std::abs(wrapAngle(d[1])) * kDeg);
    yaw_.add(yaw);
    if (s->velocity.norm() > 1.0) moving_ = true;
    if (moving_) yaw_moving_.add(yaw);
  }
}

void InertialScorer::addEvents(const std::vector<std::pair<std::string, int>>& events) {
  for (const auto& [name, n] : events) events_[name] += n;
}

nlohmann::json InertialScorer::json(const std::string& grade, const std::string& truth_state_path) const {
  nlohmann::json j;
  j["grade"] = grade;
  j["events"] = events_;
  j["gap_epochs"] = gap_epochs_;
  j["imu_only_solved"] = imu_only_solved_;
  j["zero_velocity_epochs"] = zero_velocity_;
  j["gap_errors_2d"] = statsJson(gap_2d_);
  j["consistency"] = {{"epochs_with_covariance", with_covariance_},
                      {"inside_95", inside_95_},
                      {"share_inside_95", with_covariance_ ? double(inside_95_) / double(with_covariance_) : 0.0}};
  j["truth_state"] = truth_state_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(truth_state_path);
  if (!truth_.empty())
    j["attitude_errors_deg"] = {{"roll", statsJson(roll_)},
                                {"pitch", statsJson(pitch_)},
                                {"yaw", statsJson(yaw_)},
                                {"yaw_once_moving", statsJson(yaw_moving_)}};
  return j;
}

const char* inertialCsvHeader() {
  return "vx,vy,vz,roll_deg,pitch_deg,yaw_deg,bax,bay,baz,bgx,bgy,bgz,sigma_e,sigma_n,sigma_u,imu_only,zero_velocity,"
         "heading_known";
}

std::string inertialCsvColumns(const std::optional<InertialOutcome>& in, const Eigen::Vector3d& position) {
  if (!in) return ",,,,,,,,,,,,,,,,,";
  std::string row;
  bool first = true;
  const auto add = [&row, &first](const std::string& v) {
    if (!first) row += ",";
    row += v;
    first = false;
  };
  for (int i = 0; i < 3; ++i) add(fixed(in->velocity[i], 4));
  for (int i = 0; i < 3; ++i) add(fixed(in->roll_pitch_yaw[i] * kDeg, 4));
  for (int i = 0; i < 3; ++i) add(fixed(in->accel_bias[i], 6));
  for (int i = 0; i < 3; ++i) add(fixed(in->gyro_bias[i], 8));
  if (in->position_covariance) {
    const Eigen::Matrix3d R = ecefToEnuRotation(position);
    const Eigen::Matrix3d C = R * *in->position_covariance * R.transpose();
    for (int i = 0; i < 3; ++i) add(fixed(std::sqrt(std::max(0.0, C(i, i))), 4));
  } else {
    add("");
    add("");
    add("");
  }
  add(in->imu_only ? "1" : "0");
  add(in->zero_velocity ? "1" : "0");
  add(in->heading_known ? "1" : "0");
  return row;
}

}  // namespace fixlag::eval
