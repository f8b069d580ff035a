// The single-epoch fix on the first epoch of the real Berlin drive lands near
// the ground truth. Skipped when the data files are not present.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <fstream>
#include <sstream>
#include <string>

#include "fixlag/gnss/single_epoch_fix.hpp"

namespace fixlag::gnss {
namespace {

std::filesystem::path findData(const std::string& name) {
  for (const std::filesystem::path& dir :
       {std::filesystem::path(FIXLAG_REPO_DATA_DIR), std::filesystem::path(FIXLAG_REPO_DATA_DIR) / "smartloc",
        std::filesystem::path(FIXLAG_SHARED_DIR) / "data" / "smartloc"}) {
    if (std::filesystem::exists(dir / name)) return dir / name;
  }
  return {};
}

// pseudorange3 lines of the first epoch (the first timestamp in the file).
std::vector<PseudorangeRecord> firstEpoch(const std::filesystem::path& file, double* t0) {
  std::ifstream in(file);
  std::vector<PseudorangeRecord> out;
  std::string line;
  bool have_t = false;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string type;
    if (!(ss >> type) || type != "pseudorange3") continue;
    double t, rho, var, x, y, z, id, sys;
    if (!(ss >> t >> rho >> var >> x >> y >> z >> id >> sys)) continue;
    if (!have_t) {
      *t0 = t;
      have_t = true;
    }
    if (t != *t0) break;
    PseudorangeRecord r;
    r.time = t;
    r.pseudorange = rho;
    r.variance = var;
    r.satellite = {x, y, z};
    r.satellite_id = static_cast<int>(id);
    r.system = static_cast<Constellation>(static_cast<int>(sys));
    out.push_back(r);
  }
  return out;
}

bool truthAt(const std::filesystem::path& file, double t, Eigen::Vector3d* p) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string type;
    double tt, x, y, z;
    if (!(ss >> type >> tt >> x >> y >> z) || type != "point3") continue;
    if (std::abs(tt - t) < 1e-3) {
      *p = Eigen::Vector3d(x, y, z);
      return true;
    }
  }
  return false;
}

TEST(SingleEpochFixOnBerlinData, FirstEpochNearGroundTruth) {
  const auto input = findData("Berlin_Potsdamer_Platz_Input.txt");
  const auto gt = findData("Berlin_Potsdamer_Platz_GT.txt");
  if (input.empty() || gt.empty()) GTEST_SKIP() << "Berlin data not found";
  double t0 = 0;
  const auto meas = firstEpoch(input, &t0);
  ASSERT_GE(meas.size(), 5u);
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  ASSERT_TRUE(truthAt(gt, t0, &truth));

  const SingleEpochFix robust = solveSingleEpochFix(meas, robustSingleEpochFixOptions());
  ASSERT_TRUE(robust.ok()) << toString(robust.status);
  EXPECT_LE((robust.position - truth).norm(), 100.0);

  const SingleEpochFix plain = solveSingleEpochFix(meas);
  ASSERT_TRUE(plain.ok()) << toString(plain.status);
  EXPECT_LE((plain.position - truth).norm(), 100.0);
  std::cout << "first epoch (" << meas.size() << " pseudoranges): plain WLS error "
            << (plain.position - truth).norm() << " m, robust error " << (robust.position - truth).norm()
            << " m\n";
}

}  // namespace
}  // namespace fixlag::gnss
