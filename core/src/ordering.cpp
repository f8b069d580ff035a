#include "ordering.hpp"

#include <ccolamd.h>

#include <algorithm>
#include <numeric>

namespace fixlag::detail {

// Stable by construction (ties broken by index), and std::sort needs no
// buffer where std::stable_sort would allocate one.
const std::vector<int>& ConstrainedOrdering::sortedByGroup(int n, const std::vector<int>& groups) {
  order_.resize(static_cast<std::size_t>(n));
  std::iota(order_.begin(), order_.end(), 0);
  std::sort(order_.begin(), order_.end(),
            [&](int a, int b) { return groups[a] != groups[b] ? groups[a] < groups[b] : a < b; });
  return order_;
}

const std::vector<int>& ConstrainedOrdering::compute(int num_vars, const NestedRows& structures,
                                                     const std::vector<int>& groups) {
  if (num_vars <= 2) return sortedByGroup(num_vars, groups);
  // With at most two variables a group there is nothing for CCOLAMD to
  // choose that changes the fill (both end up in their epoch's clique), and
  // its set-up costs more than the incremental update of a chain it orders.
  sorted_.assign(groups.begin(), groups.end());
  std::sort(sorted_.begin(), sorted_.end());
  bool small_groups = true;
  for (std::size_t i = 2; i < sorted_.size() && small_groups; ++i) small_groups = sorted_[i] != sorted_[i - 2];
  if (small_groups) return sortedByGroup(num_vars, groups);
  // Columns are variables, rows are factors: CCOLAMD orders the columns of A
  // so that the Cholesky factor of AᵀA has little fill.
  count_.assign(static_cast<std::size_t>(num_vars) + 1, 0);
  int nnz = 0;
  for (const auto& s : structures) {
    for (int v : s) ++count_[static_cast<std::size_t>(v) + 1];
    nnz += static_cast<int>(s.size());
  }
  const int n_row = static_cast<int>(structures.size());
  if (nnz == 0 || n_row == 0) return sortedByGroup(num_vars, groups);
  const std::size_t alen = ccolamd_recommended(nnz, n_row, num_vars);
  if (alen == 0) return sortedByGroup(num_vars, groups);
  A_.resize(alen);
  p_.resize(static_cast<std::size_t>(num_vars) + 1);
  std::partial_sum(count_.begin(), count_.end(), p_.begin());
  fill_.assign(p_.begin(), p_.end() - 1);
  for (int r = 0; r < n_row; ++r)
    for (int v : structures[static_cast<std::size_t>(r)]) A_[static_cast<std::size_t>(fill_[v]++)] = r;
  // CCOLAMD wants the constraint sets numbered 0..k-1 without gaps.
  distinct_.assign(groups.begin(), groups.end());
  std::sort(distinct_.begin(), distinct_.end());
  distinct_.erase(std::unique(distinct_.begin(), distinct_.end()), distinct_.end());
  cmember_.resize(static_cast<std::size_t>(num_vars));
  for (int j = 0; j < num_vars; ++j)
    cmember_[j] = static_cast<int>(std::lower_bound(distinct_.begin(), distinct_.end(), groups[j]) -
                                   distinct_.begin());
  double knobs[CCOLAMD_KNOBS];
  int stats[CCOLAMD_STATS];
  ccolamd_set_defaults(knobs);
  if (!ccolamd(n_row, num_vars, static_cast<int>(alen), A_.data(), p_.data(), knobs, stats, cmember_.data()))
    return sortedByGroup(num_vars, groups);
  order_.assign(p_.begin(), p_.begin() + num_vars);
  return order_;
}

}  // namespace fixlag::detail
