// lol's version: compile-time macros (lol/version.h) and the linked library's, to compare.
#pragma once

#include "lol/export.h"
#include "lol/version.h"

namespace lol {

// "MAJOR.MINOR.PATCH" of the linked library; equals LOL_VERSION_* unless header and library
// come from different releases.
LOL_API const char* version_string() noexcept;

}  // namespace lol
