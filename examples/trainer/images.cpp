#include "images.hpp"
