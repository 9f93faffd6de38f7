// lol's C++ API, all of it: include this, link lol::lol.
#pragma once

#include "lol/dilate.hpp"
#include "lol/edges.hpp"
#include "lol/error.hpp"
#include "lol/loss.hpp"
#include "lol/simd.hpp"
#include "lol/types.hpp"
#include "lol/version.hpp"
