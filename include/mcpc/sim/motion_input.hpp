// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/control/motion_input.hpp"
#pragma once

#include "mcpc/control/motion_input.hpp"
