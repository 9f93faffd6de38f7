#include "breakout.hpp"
