// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/sim/sensor_noise.hpp"
#pragma once

#include "mcpc/sim/sensor_noise.hpp"
