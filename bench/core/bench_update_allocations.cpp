// Heap allocations inside Smoother::update(), per epoch, for each kernel on a
// data file: what issue 14's "no allocation in a warm update" measures. The
// epochs are planned by the GNSS problem as `fixlag run` plans them and go
// in through Smoother::update(request, result) with one reused result (the
// request's own factors are made before the update and are not counted);
// only what update() itself allocates is. With --sites N it also prints the
// N call sites that allocate most often after the warm-up (return addresses
// of the allocating frames as symbol+offset; pipe through c++filt).
//
// With --laps N the drive is run N times through the same smoother (each
// lap 1 s after the last epoch of the one before) and only the last lap
// counts: what the window needs once it has been through every size and
// make-up of the drive.
//
//   bench_update_allocations [--data FILE] [--problem gnss-cv] [--lag S] [--laps N]
//                            [--kernels l2,huber,...] [--warmup S] [--sites N]
#include <execinfo.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include "fixlag/core/smoother.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}

namespace {

// Counting is on only inside update(); the bench is single-threaded.
bool g_counting = false;
bool g_sampling = false;
long g_count = 0;
long g_bytes = 0;
constexpr int kSiteDepth = 6;
struct Site {
  void* frames[kSiteDepth];
  bool operator<(const Site& o) const { return std::memcmp(frames, o.frames, sizeof frames) < 0; }
};
std::map<Site, long>* g_sites = nullptr;

void* allocate(std::size_t n) {
  if (g_counting) {
    ++g_count;
    g_bytes += static_cast<long>(n);
    if (g_sampling && g_sites) {
      g_counting = false;  // the map's own nodes and backtrace() are not counted
      void* frames[kSiteDepth + 2] = {};
      const int got = backtrace(frames, kSiteDepth + 2);
      Site s{};
      for (int i = 1; i < got && i - 1 < kSiteDepth; ++i) s.frames[i - 1] = frames[i];  // from the caller of operator new
      ++(*g_sites)[s];
      g_counting = true;
    }
  }
  return __libc_malloc(n ? n : 1);
}

}  // namespace

// Counted at the C allocator, under operator new: Eigen's dense matrices
// allocate with malloc (aligned_malloc), not operator new, and a count of
// operator new alone does not see a matrix resized in a warm update.
extern "C" {
void* malloc(std::size_t n) { return allocate(n); }
void free(void* p) { __libc_free(p); }
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting) {
    ++g_count;
    g_bytes += static_cast<long>(n * size);
  }
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  if (g_counting) {
    ++g_count;
    g_bytes += static_cast<long>(n);
  }
  return __libc_realloc(p, n);
}
}

void* operator new(std::size_t n) {
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

struct Args {
  std::string data = FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt";
  std::string problem = "gnss-cv";
  double lag = 10;
  double warmup = -1;  // default: the lag
  std::vector<std::string> kernels = {"l2", "huber", "cauchy", "dcs", "skew", "switch", "maxmix"};
  int sites = 0;
  int laps = 1;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

double percentile(std::vector<long> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return static_cast<double>(v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]);
}

int runKernel(const Args& a, const fixlag::KernelRegistry& registry, const std::string& spec) {
  using namespace fixlag;
  auto kernel = registry.create(spec);
  if (!kernel.ok()) {
    std::fprintf(stderr, "kernel %s: %s\n", spec.c_str(), kernel.status().message().c_str());
    return 1;
  }
  gnss::ProblemOptions po{*kernel};
  auto problem = gnss::makeProblem(a.problem, po);
  SmootherOptions so;
  so.lag = a.lag;
  auto smoother = makeIncrementalSmoother(so);
  if (!problem.ok() || !smoother.ok()) {
    std::fprintf(stderr, "cannot start on %s\n", a.data.c_str());
    return 1;
  }
  const double warmup = a.warmup >= 0 ? a.warmup : a.lag;
  std::map<Site, long> sites, update_sites;
  std::vector<long> counts, bytes;
  long epochs = 0, zero = 0, grew = 0, allocating_without_growth = 0;
  int slots_before = 0;
  double first = 0, lap_offset = 0, last = 0;
  Epoch epoch;
  UpdateResult r;
  for (int lap = 0; lap < a.laps; ++lap) {
  io::DataReader reader(a.data);
  if (!reader.ok()) {
    std::fprintf(stderr, "cannot read %s\n", a.data.c_str());
    return 1;
  }
  double lap_first = -1;
  while (reader.nextEpoch(epoch) == io::ReadStatus::kOk) {
    // Each lap after the first: the same epochs again, 1 s after the last.
    if (lap_first < 0) {
      lap_first = epoch.time;
      if (lap > 0) lap_offset = last + 1 - lap_first;
    }
    epoch.time += lap_offset;
    for (auto& m : epoch.pseudoranges) m.time += lap_offset;
    for (auto& m : epoch.odometry) m.time += lap_offset;
    for (auto& m : epoch.imu) m.time += lap_offset;
    last = epoch.time;
    gnss::EpochPlan plan = (*problem)->plan(epoch);
    if (!plan.status.ok()) {
      (*problem)->reject(plan, epoch);
      continue;
    }
    if (epochs == 0) first = epoch.time;
    // Warm: past the warm-up, and in the last lap when there are several.
    const bool warm = a.laps > 1 ? lap == a.laps - 1 && epoch.time - lap_offset - lap_first > warmup
                                 : epoch.time - first > warmup;
    g_count = g_bytes = 0;
    g_sites = &update_sites;
    g_sampling = warm && a.sites > 0;
    g_counting = true;
    (*smoother)->update(plan.request, r);  // the real-time form: one result, reused
    g_counting = false;
    g_sampling = false;
    for (const auto& [site, n] : update_sites) sites[site] += n;
    ++epochs;
    if (r.ok()) (*problem)->accept(plan, r, **smoother);
    else (*problem)->reject(plan, epoch);
    const bool growth = r.stats.slots_allocated > slots_before;
    // Sites of updates whose slot pools grew are dropped: a larger window
    // than any before has to allocate; the rest is what --sites shows.
    if (growth)
      for (auto& [site, n] : update_sites) sites[site] -= n;
    update_sites.clear();
    slots_before = std::max(slots_before, r.stats.slots_allocated);
    if (warm) {
      counts.push_back(g_count);
      bytes.push_back(g_bytes);
      zero += g_count == 0;
      grew += growth;
      allocating_without_growth += g_count > 0 && !growth;
    }
  }
  }
  std::printf("%-8s epochs %5ld warm %5zu  allocations/update p50 %6.0f p90 %6.0f max %6.0f  bytes p50 %8.0f  "
              "zero-allocation updates %ld; slot pools grew in %ld, allocated without growing in %ld\n",
              spec.c_str(), epochs, counts.size(), percentile(counts, 0.5), percentile(counts, 0.9),
              percentile(counts, 1.0), percentile(bytes, 0.5), zero, grew, allocating_without_growth);
  if (a.sites > 0) {
    std::vector<std::pair<long, Site>> top;
    for (const auto& [s, n] : sites)
      if (n > 0) top.emplace_back(n, s);
    std::sort(top.begin(), top.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
    for (int i = 0; i < a.sites && i < static_cast<int>(top.size()); ++i) {
      std::printf("  %8ld allocations from\n", top[static_cast<std::size_t>(i)].first);
      std::fflush(stdout);
      Site site = top[static_cast<std::size_t>(i)].second;
      int depth = 0;
      while (depth < kSiteDepth && site.frames[depth]) ++depth;
      backtrace_symbols_fd(site.frames, depth, 1);  // symbol+offset: pipe through c++filt
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (!v) {
      std::fprintf(stderr, "%s needs a value\n", k.c_str());
      return 2;
    }
    ++i;
    if (k == "--data") a.data = v;
    else if (k == "--problem") a.problem = v;
    else if (k == "--lag") a.lag = std::atof(v);
    else if (k == "--warmup") a.warmup = std::atof(v);
    else if (k == "--kernels") a.kernels = split(v);
    else if (k == "--sites") a.sites = std::atoi(v);
    else if (k == "--laps") a.laps = std::max(1, std::atoi(v));
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const fixlag::DefaultKernelRegistry reg = fixlag::makeDefaultKernelRegistry();
  for (const auto& e : reg.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());
  std::printf("%s, problem %s, lag %g s, counted inside Smoother::update() after the first %g s\n", a.data.c_str(),
              a.problem.c_str(), a.lag, a.warmup >= 0 ? a.warmup : a.lag);
  int rc = 0;
  for (const auto& k : a.kernels) rc |= runKernel(a, reg.registry, k);
  return rc;
}
