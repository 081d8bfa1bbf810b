#pragma once
/// @file angles.h
/// @brief Degrees and radians. Files and flags speak degrees; every computation takes radians.
#include <numbers>

namespace reliefdf {

constexpr double radians(double degrees) { return degrees * std::numbers::pi / 180; }
constexpr double degrees(double radians) { return radians * 180 / std::numbers::pi; }

}  // namespace reliefdf
