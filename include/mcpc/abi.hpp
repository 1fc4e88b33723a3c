// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/config/abi.hpp"
#pragma once

#include "mcpc/config/abi.hpp"
