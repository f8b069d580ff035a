#include "fixlag/common/status.hpp"

namespace fixlag {

const char* toString(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kInvalidArgument: return "invalid argument";
    case StatusCode::kNotFound: return "not found";
    case StatusCode::kParseError: return "parse error";
    case StatusCode::kIoError: return "i/o error";
    case StatusCode::kNumerical: return "numerical failure";
    case StatusCode::kInternal: return "internal error";
  }
  return "unknown";
}

}  // namespace fixlag
