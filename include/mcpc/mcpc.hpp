// Umbrella header: everything mcpc offers.
#pragma once

#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"
