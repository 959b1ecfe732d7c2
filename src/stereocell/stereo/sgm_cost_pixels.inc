// The per-pixel part of the AVX2 cost row (CostRowAvx2 in sgm_kernels.cc),
// included once for each way of counting the bits of 32 bytes: lane k of
// left pixel x is the Hamming distance of its census to the right census
// at plane index j0 + k, summed over the 8 byte planes; lanes whose right
// pixel does not exist are then set to kOutside.
//
// Expects: SGM_COST_PIXELS (the name), SGM_COST_TARGET (its target
// attribute) and SGM_BYTE_COUNTS (the per-byte popcount of a vector).
SGM_COST_TARGET void SGM_COST_PIXELS(const SweepInput& in,
                                     int y,
                                     uint8_t* out,
                                     const SweepBuffers& b) {
  const auto* cl = in.census_left->ptr<uint64_t>(y);
  const int w = in.width, n = in.num_disparities, stride = in.stride,
            dmin = in.min_disparity;
  const std::size_t plane = b.plane_size;
  const int vectors = (stride + 31) / 32;
  for (int x = 0; x < w; ++x) {
    uint8_t* o = out + static_cast<std::size_t>(x) * stride;
    const uint64_t l = cl[x];
    __m256i lb[8];
    for (int k = 0; k < 8; ++k) {
      lb[k] = _mm256_set1_epi8(static_cast<char>(l >> (8 * k)));
    }
    const std::size_t j0 =
        static_cast<std::size_t>(w - 1 - x + dmin) + b.plane_offset;
    for (std::ptrdiff_t i = 0; i < vectors; ++i) {
      __m256i acc = _mm256_setzero_si256();
      for (int k = 0; k < 8; ++k) {
        acc = _mm256_add_epi8(
            acc,
            SGM_BYTE_COUNTS(_mm256_xor_si256(
                _mm256_loadu_si256(reinterpret_cast<const __m256i*>(
                    b.planes + plane * k + j0 + 32 * i)),
                lb[k])));
      }
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + 32 * i), acc);
    }
    const int k_lo = std::clamp(x - dmin - w + 1, 0, n);
    const int k_hi = std::clamp(x - dmin + 1, 0, n);
    std::fill(o, o + k_lo, kOutside);
    std::fill(o + k_hi, o + n, kOutside);
  }
}
