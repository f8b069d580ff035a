// Checks the output of examples/realtime_loop against the data it ran on,
// with nothing of fixlag (an independent reading of the files):
//
//   check_realtime_output OUTPUT INPUT_FILE GT_FILE EPOCHS MAX_ERROR_M
//
// OUTPUT holds one line "t x y z sigma" per solved epoch. It must hold
// exactly the first EPOCHS epochs of INPUT_FILE (the distinct times of its
// pseudorange3 lines, in order), every position within MAX_ERROR_M (3-D) of
// the ground-truth point at that time (GT_FILE, point3 lines, nearest within
// 0.05 s), and every sigma positive, finite and below 100 m.
// Exit status 0 when all holds; otherwise 1 with what failed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Point {
  double t = 0, x = 0, y = 0, z = 0;
};

// The time and the three numbers after it of every line whose first word is `type`.
std::vector<Point> readLines(const std::string& path, const std::string& type) {
  std::vector<Point> points;
  std::ifstream in(path);
  std::string line, word;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Point p;
    if (s >> word && word == type && s >> p.t >> p.x >> p.y >> p.z) points.push_back(p);
  }
  return points;
}

int fail(const std::string& why) {
  std::fprintf(stderr, "check_realtime_output: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) return fail("usage: OUTPUT INPUT_FILE GT_FILE EPOCHS MAX_ERROR_M");
  const std::size_t epochs = std::strtoul(argv[4], nullptr, 10);
  const double max_error = std::atof(argv[5]);

  // The epochs of the input: the distinct pseudorange times, in file order.
  std::vector<double> times;
  for (const Point& p : readLines(argv[2], "pseudorange3"))
    if (times.empty() || p.t != times.back()) times.push_back(p.t);
  if (times.size() < epochs) return fail("the input has only " + std::to_string(times.size()) + " epochs");
  const std::vector<Point> truth = readLines(argv[3], "point3");
  if (truth.empty()) return fail(std::string("no point3 lines in ") + argv[3]);

  std::ifstream out(argv[1]);
  std::string line;
  std::size_t n = 0;
  double worst = 0, sigma_min = INFINITY, sigma_max = 0;
  while (std::getline(out, line)) {
    std::istringstream s(line);
    Point p;
    double sigma = 0;
    std::string rest;
    if (!(s >> p.t >> p.x >> p.y >> p.z >> sigma) || (s >> rest))
      return fail("line " + std::to_string(n + 1) + " is not 't x y z sigma': " + line);
    if (n >= epochs) return fail("more than " + std::to_string(epochs) + " lines");
    if (std::abs(p.t - times[n]) > 5e-4)
      return fail("line " + std::to_string(n + 1) + " has time " + std::to_string(p.t) + ", the input's epoch " +
                  std::to_string(n + 1) + " is at " + std::to_string(times[n]));
    if (!(sigma > 0 && sigma < 100)) return fail("sigma " + std::to_string(sigma) + " at t = " + std::to_string(p.t));
    const Point* gt = nullptr;
    for (const Point& g : truth)
      if (std::abs(g.t - p.t) <= 0.05 && (!gt || std::abs(g.t - p.t) < std::abs(gt->t - p.t))) gt = &g;
    if (!gt) return fail("no ground truth within 0.05 s of t = " + std::to_string(p.t));
    const double error = std::sqrt((p.x - gt->x) * (p.x - gt->x) + (p.y - gt->y) * (p.y - gt->y) +
                                   (p.z - gt->z) * (p.z - gt->z));
    if (!(error <= max_error))
      return fail("t = " + std::to_string(p.t) + ": 3-D error " + std::to_string(error) + " m exceeds " +
                  std::to_string(max_error) + " m");
    worst = std::max(worst, error);
    sigma_min = std::min(sigma_min, sigma);
    sigma_max = std::max(sigma_max, sigma);
    ++n;
  }
  if (n != epochs) return fail(std::to_string(n) + " epochs printed, expected " + std::to_string(epochs));
  std::printf("realtime output ok: %zu epochs, max 3-D error %.1f m (limit %.0f m), sigma %.1f-%.1f m\n", n, worst,
              max_error, sigma_min, sigma_max);
  return 0;
}
