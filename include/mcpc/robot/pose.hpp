// mcpc-forwarding-header: deprecated in 0.1, include "mcpc/math/pose.hpp"
#pragma once

#include "mcpc/math/pose.hpp"
