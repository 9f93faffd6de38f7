// lol's C++ API, all of it: include this, link lol::lol.
#pragma once

#include "lol/dilate.hpp"
#include "lol/edges.hpp"
#include "lol/error.hpp"
#include "lol/light_cone.hpp"
#include "lol/loss.hpp"
#include "lol/pipeline.hpp"
#include "lol/simd.hpp"
#include "lol/static_mask.hpp"
#include "lol/types.hpp"
#include "lol/version.hpp"
