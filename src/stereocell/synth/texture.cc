#include "stereocell/synth/texture.h"

#include <cmath>

namespace stereocell::synth {
namespace {

// Integer hash (lowbias32) to [0, 1).
double Hash(int64_t x, int64_t y, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^
               static_cast<uint32_t>(y) * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h / 4294967296.0;
}

double Smooth(double t) { return t * t * (3 - 2 * t); }

}  // namespace

double ValueNoise(double x, double y, uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = Smooth(x - fx), ty = Smooth(y - fy);
  const double a = Hash(ix, iy, seed), b = Hash(ix + 1, iy, seed);
  const double c = Hash(ix, iy + 1, seed), d = Hash(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

double Fractal(
    double x_mm, double y_mm, double cell_mm, int octaves, uint32_t seed) {
  double sum = 0, weight = 0, amplitude = 1, cell = cell_mm;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * ValueNoise(x_mm / cell, y_mm / cell, seed + 977u * o);
    weight += amplitude;
    amplitude *= 0.6;
    cell /= 2;
  }
  return sum / weight;
}

}  // namespace stereocell::synth
