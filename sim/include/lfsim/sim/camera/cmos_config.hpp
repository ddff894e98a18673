// Configuration of the modeled CMOS camera (lfsim/sim/camera/cmos.hpp).
#pragma once

#include <string>

namespace lfsim::sim {

struct CmosConfig {
  std::string preset = "normal";  // ideal | normal | green-cast | weak-light | bright-light
};

}  // namespace lfsim::sim
