// Procedural textures: deterministic value noise.
#pragma once

#include <cstdint>

namespace stereocell::synth {

// Smooth value noise in [0, 1] at (x, y) with lattice spacing 1.
double ValueNoise(double x, double y, uint32_t seed);

// Sum of octaves of value noise from `cell_mm` down to cell_mm / 2^(n-1),
// in [0, 1]: a high-frequency texture that stereo can match.
double Fractal(
    double x_mm, double y_mm, double cell_mm, int octaves, uint32_t seed);

}  // namespace stereocell::synth
