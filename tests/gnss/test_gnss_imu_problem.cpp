// gnss-imu's building blocks against independent references: the Euler
// angles against rotations built from them, zero-velocity detection against
// the simulator's standstills (truth velocity), the static alignment of the
// first epoch against the truth attitude. The simulated drive comes from
// ../shared/data/sim (skipped when absent).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/gnss/gnss_imu_problem.hpp"
#include "fixlag/io/load.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fixlag::gnss {
namespace {

const std::string kDrive = std::string(FIXLAG_SHARED_DIR) + "/data/sim/open-sky_s1_consumer";

struct Truth {
  double t;
  Eigen::Vector3d p, v;
  Eigen::Matrix3d R;
  Eigen::Vector3d ba, bg;
};

std::vector<Truth> readTruth(const std::string& path) {
  std::vector<Truth> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream w(line);
    double v[17];
    for (double& x : v) w >> x;
    out.push_back({v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]},
                   Eigen::Quaterniond(v[7], v[8], v[9], v[10]).normalized().toRotationMatrix(),
                   {v[11], v[12], v[13]}, {v[14], v[15], v[16]}});
  }
  return out;
}

TEST(RollPitchYaw, InvertsTheEulerConstruction) {
  const Eigen::Vector3d p = geodeticToEcef({radians(52.51), radians(13.38), 74.0});
  const Eigen::Matrix3d enu_to_ecef = ecefToEnuRotation(p).transpose();
  for (const Eigen::Vector3d& rpy : {Eigen::Vector3d(0.01, -0.02, 0.3), Eigen::Vector3d(-0.5, 0.4, -2.9),
                                    Eigen::Vector3d(0.0, 0.0, 3.1)}) {
    const Eigen::Matrix3d Rn = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
    EXPECT_LE((rollPitchYaw(enu_to_ecef * Rn, p) - rpy).norm(), 1e-12) << rpy.transpose();
  }
  // Body x pointing North, level: yaw +90° (from East towards North).
  const Eigen::Matrix3d north = enu_to_ecef * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(rollPitchYaw(north, p)[2], M_PI / 2, 1e-12);
}

// The detector with the truth's attitude and biases against the truth's
// standstills: every 0.1 s, the last 0.5 s of samples.
TEST(ZeroVelocity, DetectionMatchesTheSimulatorsStandstills) {
  if (!std::filesystem::exists(kDrive + "_Input.txt")) GTEST_SKIP() << "no " << kDrive << " (../shared absent)";
  const std::vector<Truth> truth = readTruth(kDrive + "_truth.txt");
  ASSERT_GT(truth.size(), 2000u);
  Result<io::LoadedData> data = io::loadFile(kDrive + "_Input.txt");
  ASSERT_TRUE(data.ok()) << data.status().message();
  ImuProblemOptions o;
  ImuSampleStream stream(o.stream);
  std::map<long, const Truth*> at;
  for (const Truth& t : truth) at[std::lround(t.t * 10)] = &t;
  long still = 0, still_found = 0, moving = 0, moving_flagged = 0, slow_moving = 0, slow_flagged = 0;
  double stopped_since = -1;
  for (const Epoch& e : data->epochs) {
    for (const ImuRecord& r : e.imu) {
      ImuSample s;
      s.time = r.time;
      s.specific_force = {r.specific_force[0], r.specific_force[1], r.specific_force[2]};
      s.angular_rate = {r.angular_rate[0], r.angular_rate[1], r.angular_rate[2]};
      s.force_variance = {r.variances[0], r.variances[1], r.variances[2]};
      s.rate_variance = {r.variances[3], r.variances[4], r.variances[5]};
      stream.push(s);
    }
    const auto it = at.find(std::lround(e.time * 10));
    ASSERT_NE(it, at.end()) << e.time;
    const Truth& t = *it->second;
    const bool stationary =
        imuSaysStationary(stream.windowStats(e.time - o.zupt_window_s, e.time), o, restSignal(t.R, t.p, t.ba, t.bg));
    const double speed = t.v.norm();
    if (speed > 1e-3) stopped_since = -1;
    else if (stopped_since < 0) stopped_since = e.time;
    if (speed <= 1e-3 && e.time - stopped_since >= 0.6) {
      ++still;
      still_found += stationary;
    }
    // Starting and stopping: slow, accelerating or braking (the speed
    // gate of the problem does not help here).
    if (speed > 0.05 && speed < 3.0) {
      ++slow_moving;
      slow_flagged += stationary;
    }
    if (speed > 0.05) {
      ++moving;
      moving_flagged += stationary;
    }
  }
  ASSERT_GT(still, 300);
  ASSERT_GT(slow_moving, 50);
  EXPECT_GE(double(still_found) / double(still), 0.99) << still_found << " of " << still;
  EXPECT_LE(double(slow_flagged) / double(slow_moving), 0.05) << slow_flagged << " of " << slow_moving;
  // At constant speed on a straight street the simulated IMU (no
  // vibration) looks at rest: that is what the problem's speed gate is for.
  std::printf("flagged while moving: %ld of %ld epochs; while slow: %ld of %ld\n", moving_flagged, moving,
              slow_flagged, slow_moving);
  stream.discardBefore(0);
}

// The first epoch levels the attitude from the mean specific force (here a
// single sample): roll and pitch off by the tilt the accelerometer's
// horizontal bias fakes (|b_xy|/g) plus the noise of the sample (3σ).
TEST(StaticAlignment, FirstEpochTiltMatchesTruth) {
  if (!std::filesystem::exists(kDrive + "_Input.txt")) GTEST_SKIP() << "no " << kDrive << " (../shared absent)";
  const std::vector<Truth> truth = readTruth(kDrive + "_truth.txt");
  Result<io::LoadedData> data = io::loadFile(kDrive + "_Input.txt");
  ASSERT_TRUE(data.ok()) << data.status().message();
  DefaultKernelRegistry reg = makeDefaultKernelRegistry();
  auto problem = makeProblem("gnss-imu", ProblemOptions{reg.registry.create("l2").value()}).value();
  const EpochPlan plan = problem->plan(data->epochs[0]);
  ASSERT_TRUE(plan.status.ok()) << plan.status.message();
  ASSERT_NE(plan.attitude_key, 0u);
  const NewVariable* att = nullptr;
  for (const auto& v : plan.request.variables)
    if (v.key == plan.attitude_key) att = &v;
  ASSERT_NE(att, nullptr);
  EXPECT_EQ(plan.request.variables.front().key, plan.state_key) << "the state first: the update's newest variable";
  const Eigen::Matrix3d R = manifold::quaternionToMatrix(att->initial.data());
  const Eigen::Vector3d est = rollPitchYaw(R, truth.front().p), tru = rollPitchYaw(truth.front().R, truth.front().p);
  const double g = 9.81, sigma = 0.0147;  // consumer per-sample σ at 100 Hz
  const double bound = truth.front().ba.head<2>().norm() / g + 3 * sigma / g;
  EXPECT_LE((est - tru).head<2>().norm(), bound) << (est - tru).transpose();
  EXPECT_GT(bound, 0.0);
}

}  // namespace
}  // namespace fixlag::gnss
