// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/config/version.hpp"
#pragma once

#include "mcpc/config/version.hpp"
