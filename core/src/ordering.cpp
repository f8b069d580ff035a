#include "ordering.hpp"

#include <ccolamd.h>

#include <algorithm>
#include <numeric>

namespace fixlag::detail {

namespace {
std::vector<int> sortedByGroup(int n, const std::vector<int>& groups) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return groups[a] < groups[b]; });
  return order;
}
}  // namespace

std::vector<int> constrainedOrdering(int num_vars, const std::vector<std::vector<int>>& structures,
                                     const std::vector<int>& groups) {
  if (num_vars <= 2) return sortedByGroup(num_vars, groups);
  // With at most two variables a group there is nothing for CCOLAMD to
  // choose that changes the fill (both end up in their epoch's clique), and
  // its set-up costs more than the incremental update of a chain it orders.
  {
    std::vector<int> sorted(groups.begin(), groups.end());
    std::sort(sorted.begin(), sorted.end());
    bool small_groups = true;
    for (std::size_t i = 2; i < sorted.size() && small_groups; ++i) small_groups = sorted[i] != sorted[i - 2];
    if (small_groups) return sortedByGroup(num_vars, groups);
  }
  // Columns are variables, rows are factors: CCOLAMD orders the columns of A
  // so that the Cholesky factor of AᵀA has little fill.
  std::vector<int> count(num_vars + 1, 0);
  int nnz = 0;
  for (const auto& s : structures) {
    for (int v : s) ++count[v + 1];
    nnz += static_cast<int>(s.size());
  }
  const int n_row = static_cast<int>(structures.size());
  if (nnz == 0 || n_row == 0) return sortedByGroup(num_vars, groups);
  const std::size_t alen = ccolamd_recommended(nnz, n_row, num_vars);
  if (alen == 0) return sortedByGroup(num_vars, groups);
  std::vector<int> A(alen);
  std::vector<int> p(num_vars + 1);
  std::partial_sum(count.begin(), count.end(), p.begin());
  std::vector<int> fill(p.begin(), p.end() - 1);
  for (int r = 0; r < n_row; ++r)
    for (int v : structures[r]) A[fill[v]++] = r;
  // CCOLAMD wants the constraint sets numbered 0..k-1 without gaps.
  std::vector<int> distinct(groups.begin(), groups.end());
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<int> cmember(num_vars);
  for (int j = 0; j < num_vars; ++j)
    cmember[j] = static_cast<int>(std::lower_bound(distinct.begin(), distinct.end(), groups[j]) -
                                  distinct.begin());
  double knobs[CCOLAMD_KNOBS];
  int stats[CCOLAMD_STATS];
  ccolamd_set_defaults(knobs);
  if (!ccolamd(n_row, num_vars, static_cast<int>(alen), A.data(), p.data(), knobs, stats,
               cmember.data()))
    return sortedByGroup(num_vars, groups);
  return std::vector<int>(p.begin(), p.begin() + num_vars);
}

}  // namespace fixlag::detail
