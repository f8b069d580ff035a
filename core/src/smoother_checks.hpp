// What both smoothers (Bayes tree and batch) report the same way: the
// message for a request factor whose construction failed. Private to core.
#pragma once

#include <cstddef>
#include <string>

#include "fixlag/core/factor.hpp"

namespace fixlag {

/// "factor <index> of the request is invalid: <its status message>".
std::string invalidFactorMessage(std::size_t index, const Factor& factor);

}  // namespace fixlag
