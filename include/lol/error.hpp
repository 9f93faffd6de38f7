// Errors of the C++ API: every failure throws lol::Error, whose status() is the C ABI's code.
#pragma once

#include <stdexcept>
#include <string>

#include "lol/export.h"

namespace lol {

// The values are the C ABI's LOL_OK, LOL_ERR_* and never change.
enum class Status : int {
  ok = 0,
  invalid_argument = 1,  // a null pointer, an option or a value out of its range
  shape = 2,             // a size that is not positive, or sizes whose product overflows
  nonfinite = 3,         // NaN or Inf in an input while check_finite is on
  out_of_memory = 4,     // the workspace could not be allocated
  internal = 5,          // a bug in lol
};

// A short English name of a status ("ok", "invalid argument", ...).
LOL_API const char* status_string(Status status) noexcept;

// Thrown by every function of the C++ API on bad input; what() names the argument and its value,
// for example "lol::loss: shape.height = 0, must be > 0".
class LOL_API Error : public std::runtime_error {
 public:
  Error(Status status, const std::string& message);
  Status status() const noexcept { return status_; }

 private:
  Status status_;
};

}  // namespace lol
