// Uses core, common and io types from an installed fixlag, one module header
// at a time (the example, examples/realtime_loop, uses the umbrella header).
#include <cmath>
#include <cstdio>
#include <fixlag/core/noise_model.hpp>
#include <fixlag/core/values.hpp>
#include <fixlag/common/geodesy.hpp>
#include <fixlag/io/load.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  // Noise model: sigma 2 halves the residual; a sigma of 0 is refused, not thrown.
  const fixlag::Result<fixlag::NoiseModelPtr> noise = fixlag::NoiseModel::isotropic(1, 2.0);
  if (!noise.ok()) return 1;
  Eigen::VectorXd r(1);
  r << 3.0;
  (*noise)->whiten(r);
  if ((*noise)->dim() != 1 || std::abs(r[0] - 1.5) > 1e-12) return 1;
  if (fixlag::NoiseModel::isotropic(1, 0.0).ok()) return 1;

  fixlag::Values values;
  values.insertVector(fixlag::symbol('x', 0), Eigen::Vector3d(1, 2, 3));
  if (values.size() != 1 || values.at(fixlag::symbol('x', 0))[2] != 3.0) return 1;

  const Eigen::Vector3d eq = fixlag::geodeticToEcef({0, 0, 0});
  if (std::abs(eq.x() - 6378137.0) > 1e-6) return 1;

  const fixlag::Result<fixlag::io::LoadedData> data = fixlag::io::loadFile(argv[1]);
  if (!data.ok()) {
    std::fprintf(stderr, "%s\n", data.status().message().c_str());
    return 1;
  }
  std::printf("consumer ok: %zu epochs\n", data->epochs.size());
  return 0;
}
