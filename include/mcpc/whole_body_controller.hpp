// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/control/whole_body_controller.hpp"
#pragma once

#include "mcpc/control/whole_body_controller.hpp"
