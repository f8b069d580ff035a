// Elimination orderings for the Bayes tree (private to core).
#pragma once

#include <vector>

namespace fixlag::detail {

/// Fill-reducing ordering of `num_vars` variables, constrained by groups:
/// every variable of group g is eliminated before any of a larger group (the
/// oldest epochs first, the newest last, so that the newest sit at the root).
/// `structures` lists the variables each factor (or cached separator factor)
/// touches. Returns the variables in elimination order. Uses CCOLAMD, except
/// where no choice changes the fill (at most two variables, or at most two a
/// group), and falls back to a stable sort by group if CCOLAMD refuses the
/// input; the stable sort keeps the given order within a group.
std::vector<int> constrainedOrdering(int num_vars, const std::vector<std::vector<int>>& structures,
                                     const std::vector<int>& groups);

}  // namespace fixlag::detail
