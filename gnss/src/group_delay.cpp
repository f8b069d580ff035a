#include "fixlag/gnss/group_delay.hpp"

#include <algorithm>

#include "fixlag/common/constants.hpp"

namespace fixlag::gnss {

std::optional<GroupDelayCorrection> GroupDelayCorrection::fromNavFile(const std::string& path, std::string& error,
                                                                      std::vector<std::string>* issues) {
  const Result<io::NavFile> loaded = io::loadRinexNav(path);
  if (!loaded) {
    error = loaded.status().message();
    return std::nullopt;
  }
  const io::NavFile& nav = *loaded;
  if (issues)
    for (const auto& i : nav.issues) issues->push_back(i.toString());
  if (nav.gps.empty()) {
    error = path + ": no GPS ephemeris record" +
            (nav.issues.empty() ? std::string() : " (" + std::to_string(nav.issues.size()) + " skipped as bad)") +
            ": group delays come from the GPS broadcast message";
    return std::nullopt;
  }
  return fromEphemerides(nav.gps);
}

GroupDelayCorrection GroupDelayCorrection::fromEphemerides(const std::vector<io::KeplerEphemeris>& records) {
  std::map<int, std::map<double, int>> votes;
  for (const auto& r : records) ++votes[r.prn][r.tgd()];
  std::map<int, double> tgd;
  std::vector<int> varying;
  for (const auto& [prn, counts] : votes) {
    const auto best = std::max_element(counts.begin(), counts.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
    tgd[prn] = best->first;
    if (counts.size() > 1) varying.push_back(prn);
  }
  GroupDelayCorrection c(std::move(tgd));
  c.varying_ = std::move(varying);
  return c;
}

int GroupDelayCorrection::apply(Epoch& epoch) {
  int n = 0;
  for (auto& m : epoch.pseudoranges) {
    if (m.system != Constellation::kGps) continue;
    const auto it = tgd_s_.find(m.satellite_id);
    if (it == tgd_s_.end()) {
      ++uncorrected_;
      continue;
    }
    m.pseudorange -= kSpeedOfLight * it->second;
    ++n;
  }
  corrected_ += n;
  return n;
}

}  // namespace fixlag::gnss
