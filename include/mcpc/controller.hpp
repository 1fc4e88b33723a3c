// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/control/controller.hpp"
#pragma once

#include "mcpc/control/controller.hpp"
