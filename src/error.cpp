#include "lol/error.hpp"

#include "lol/version.hpp"

#define LOL_STRINGIFY_(x) #x
#define LOL_STRINGIFY(x) LOL_STRINGIFY_(x)

namespace lol {

const char* status_string(Status status) noexcept {
  switch (status) {
    case Status::ok:
      return "ok";
    case Status::invalid_argument:
      return "invalid argument";
    case Status::shape:
      return "bad shape";
    case Status::nonfinite:
      return "non-finite input";
    case Status::out_of_memory:
      return "out of memory";
    case Status::internal:
      return "internal error";
  }
  return "unknown status";
}

Error::Error(Status status, const std::string& message)
    : std::runtime_error(message), status_(status) {}

const char* version_string() noexcept {
  return LOL_STRINGIFY(LOL_VERSION_MAJOR) "." LOL_STRINGIFY(LOL_VERSION_MINOR) "." LOL_STRINGIFY(
      LOL_VERSION_PATCH);
}

}  // namespace lol
