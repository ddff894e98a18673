// Angle units. Everything inside lfsim works in radians; degrees appear only at the
// edges (scene keys named *_deg, printed reports).
#pragma once

#include <numbers>

namespace lfsim {

inline constexpr double kPi = std::numbers::pi;

// deg -> rad
constexpr double radians(double deg) { return deg * (kPi / 180.0); }
// rad -> deg
constexpr double degrees(double rad) { return rad * (180.0 / kPi); }

}  // namespace lfsim
