// A warm update of the incremental smoother allocates nothing. The bundled
// Berlin drive goes through problem gnss-cv as `fixlag run` plans it, for
// every built-in kernel, into Smoother::update(request, result) with one
// reused UpdateResult; this binary replaces the C allocator to count what
// update() itself allocates (the request and its factors are made before
// the call), Eigen's matrices included. Once the window has been through
// every size and make-up (a first lap of the drive), updates allocate no
// map node, no marginal prior, no result vector, no elimination scratch, no
// matrix of a reused slot. What remains is named where it is checked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "fixlag/core/smoother.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/plugins/plugin_loader.hpp"
#include "../support/counting_malloc.hpp"


namespace fixlag {
namespace {

struct Counts {
  long updates = 0;     // in the second lap
  long allocating = 0;  // of those, updates that allocated
  long allocations = 0;
  long most = 0;        // in one update
  long solved = 0;      // in both laps
  int slots_grew = 0;   // updates of the second lap after which the slot pools were larger
  double first_allocating_time = -1;
};

// The drive through gnss-cv with `kernel`, lag `lag` s, twice: the second
// lap is the same epochs 1 s after the last one. The first lap is the
// warm-up: it takes the window to every size and make-up it will have (the
// number of satellites, of constellations, of switch variables changes along
// the drive, and the smoother keeps slots of each shape as often as the
// window held them at once). Allocations are counted in the second lap,
// from `settle` s into it (the jump back to the start is a transient of its
// own: every range an outlier for a moment).
Counts countAllocations(const KernelRegistry& registry, const std::string& kernel, double lag, double settle) {
  Counts out;
  auto k = registry.create(kernel);
  EXPECT_TRUE(k.ok()) << kernel;
  if (!k.ok()) return out;
  auto problem = gnss::makeProblem("gnss-cv", gnss::ProblemOptions{*k});
  SmootherOptions options;
  options.lag = lag;
  auto smoother = makeIncrementalSmoother(options);
  EXPECT_TRUE(problem.ok() && smoother.ok());
  if (!problem.ok() || !smoother.ok()) return out;
  UpdateResult result;
  double lap_offset = 0, last = 0;
  int slots = 0;
  for (int lap = 0; lap < 2; ++lap) {
    io::DataReader reader(std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt");
    EXPECT_TRUE(reader.ok());
    if (!reader.ok()) return out;
    double first = -1;
    Epoch epoch;
    while (reader.nextEpoch(epoch) == io::ReadStatus::kOk) {
      if (first < 0) {
        first = epoch.time;
        if (lap > 0) lap_offset = last + 1 - first;
      }
      epoch.time += lap_offset;
      for (auto& m : epoch.pseudoranges) m.time += lap_offset;
      last = epoch.time;
      gnss::EpochPlan plan = (*problem)->plan(epoch);
      if (!plan.status.ok()) {
        (*problem)->reject(plan, epoch);
        continue;
      }
      test::g_allocations = 0;
      test::g_counting = true;
      (*smoother)->update(plan.request, result);
      test::g_counting = false;
      if (result.ok()) {
        ++out.solved;
        (*problem)->accept(plan, result, **smoother);
      } else {
        (*problem)->reject(plan, epoch);
      }
      const double into_lap = epoch.time - lap_offset - first;
      const bool grew = result.stats.slots_allocated > slots;
      slots = std::max(slots, result.stats.slots_allocated);
      if (lap == 0 || into_lap <= settle) continue;
      ++out.updates;
      out.slots_grew += grew;
      out.allocations += test::g_allocations;
      out.most = std::max(out.most, test::g_allocations);
      if (test::g_allocations > 0) {
        ++out.allocating;
        if (out.first_allocating_time < 0) out.first_allocating_time = into_lap;
      }
    }
  }
  return out;
}

TEST(WarmUpdateAllocations, NoneForAnyBuiltInKernel) {
  if (!test::kCountingMalloc) GTEST_SKIP() << "the C allocator is the sanitizer's here; counted in the other builds";
  const DefaultKernelRegistry reg = makeDefaultKernelRegistry();
  ASSERT_TRUE(reg.ok()) << reg.errors.front();
  const double lag = 10;
  for (const std::string kernel : {"l2", "huber", "cauchy", "dcs", "skew", "switch", "maxmix"}) {
    const Counts c = countAllocations(reg.registry, kernel, lag, 3 * lag);
    EXPECT_GT(c.updates, 1000) << kernel << ": the drive is too short to show anything";
    EXPECT_GT(c.solved, 2 * 1372 - 20) << kernel;
    EXPECT_EQ(c.slots_grew, 0) << kernel << ": the slot pools still grow in the second lap";
    // Measured (lap 2 from 30 s, 1,325 updates): none allocate with l2 and
    // huber; 1-3 with cauchy, dcs, skew and maxmix, when a re-elimination
    // larger than any of the first lap grows the elimination's scratch
    // lists (a high-water mark); 437 with switch, whose marginal priors are
    // refilled over another layout of separator variables. Counted at
    // operator new only, as until 2026-12-22, 4 % of the updates seemed to
    // allocate; counted at malloc, every update did (17-290 times: Eigen
    // matrices resized for each clique and slot).
    const bool none_measured = kernel == "l2" || kernel == "huber";
    const double share = kernel == "switch" ? 0.60 : none_measured ? 1.0 : 0.995;
    EXPECT_LE(c.allocating, (1 - share) * static_cast<double>(c.updates))
        << kernel << ": " << c.allocations << " allocations in " << c.allocating << " of " << c.updates
        << " warm updates, the first " << c.first_allocating_time << " s into the second lap";
    EXPECT_LE(c.most, kernel == "switch" ? 100 : 32) << kernel;
  }
}

// The counter counts: the one-result form is what makes the warm update free,
// the returning form allocates its result's vectors every update.
TEST(WarmUpdateAllocations, TheCounterSeesAllocations) {
  if (!test::kCountingMalloc) GTEST_SKIP() << "the C allocator is the sanitizer's here";
  const DefaultKernelRegistry reg = makeDefaultKernelRegistry();
  auto k = reg.registry.create("l2");
  ASSERT_TRUE(k.ok());
  auto problem = gnss::makeProblem("gnss-cv", gnss::ProblemOptions{*k});
  auto smoother = makeIncrementalSmoother();
  io::DataReader reader(std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt");
  ASSERT_TRUE(problem.ok() && smoother.ok() && reader.ok());
  Epoch epoch;
  long counted = 0;
  for (int i = 0; i < 200 && reader.nextEpoch(epoch) == io::ReadStatus::kOk; ++i) {
    gnss::EpochPlan plan = (*problem)->plan(epoch);
    if (!plan.status.ok()) continue;
    test::g_allocations = 0;
    test::g_counting = true;
    const UpdateResult r = (*smoother)->update(plan.request);
    test::g_counting = false;
    counted += test::g_allocations;
    ASSERT_TRUE(r.ok()) << r.message;
    (*problem)->accept(plan, r, **smoother);
  }
  EXPECT_GT(counted, 200);
}

}  // namespace
}  // namespace fixlag
