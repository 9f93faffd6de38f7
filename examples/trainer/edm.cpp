#include "edm.hpp"
