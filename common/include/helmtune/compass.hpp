// A heading measurement as delivered by the compass (or the simulated one).
#pragma once

#include <cstdint>

namespace helmtune {

struct CompassSample {
  double heading_rad = 0.0;  // [0, 2 pi)
  double stamp_s = 0.0;      // time of delivery on the loop's clock
  std::uint64_t seq = 0;     // increments with each new sample; 0: none yet
};

}  // namespace helmtune
