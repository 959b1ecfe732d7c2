// The body of the census, cost-row and sweep kernels, included twice by
// sgm_kernels.cc: once portable (SGM_SUFFIX Generic) and once compiled for
// AVX2 (SGM_SUFFIX Avx2, SGM_TARGET the target attribute). The compiler
// vectorises the census loops for the target; the per-pixel path update is
// the hand-written Step/Init of each suffix.
//
// Expects: SGM_SUFFIX, SGM_TARGET, and Step##SUFFIX / Init##SUFFIX.

#define SGM_CAT2(a, b) a##b
#define SGM_CAT(a, b) SGM_CAT2(a, b)
#define SGM_FN(name) SGM_CAT(name, SGM_SUFFIX)

// Census of rows [y0, y1) from the border-replicated image `padded`.
SGM_TARGET void SGM_FN(CensusRows)(const cv::Mat& padded,
                                   int census_width,
                                   int census_height,
                                   int y0,
                                   int y1,
                                   cv::Mat* out) {
  const int hw = census_width / 2, hh = census_height / 2, cols = out->cols;
  for (int y = y0; y < y1; ++y) {
    auto* code = out->ptr<uint64_t>(y);
    for (int x = 0; x < cols; ++x) code[x] = 0;
    const uint8_t* centre = padded.ptr<uint8_t>(y + hh) + hw;
    for (int dy = -hh; dy <= hh; ++dy) {
      const uint8_t* row = padded.ptr<uint8_t>(y + hh + dy) + hw;
      for (int dx = -hw; dx <= hw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const uint8_t* p = row + dx;
        for (int x = 0; x < cols; ++x) {
          code[x] = (code[x] << 1) | static_cast<uint64_t>(p[x] < centre[x]);
        }
      }
    }
  }
}

// Hamming costs of row y: lane k of pixel x is left x against right
// x - min_disparity - k, or kOutside where that pixel does not exist.
SGM_TARGET void SGM_FN(CostRow)(const SweepInput& in, int y, uint8_t* out) {
  const auto* cl = in.census_left->ptr<uint64_t>(y);
  const auto* cr = in.census_right->ptr<uint64_t>(y);
  const int w = in.width, n = in.num_disparities, stride = in.stride,
            dmin = in.min_disparity;
  for (int x = 0; x < w; ++x) {
    uint8_t* o = out + static_cast<std::size_t>(x) * stride;
    const uint64_t l = cl[x];
    const int k_lo = std::clamp(x - dmin - w + 1, 0, n);
    const int k_hi = std::clamp(x - dmin + 1, 0, n);
    int k = 0;
    for (; k < k_lo; ++k) o[k] = kOutside;
    const uint64_t* r = cr + (x - dmin);  // right pixel of lane k: r[-k]
    for (; k < k_hi; ++k) {
      o[k] = static_cast<uint8_t>(__builtin_popcountll(l ^ r[-k]));
    }
    for (; k < stride; ++k) o[k] = kOutside;
  }
}

// Path offsets of the previous pixel in the previous row for the vertical
// path and the two diagonals.
SGM_TARGET void SGM_FN(SweepRows)(const SweepInput& in,
                                  bool forward,
                                  const SweepBuffers& b,
                                  const RowSink& sink) {
  static constexpr int kPreviousDx[3] = {0, -1, 1};
  const int w = in.width, h = in.height, n = in.num_disparities,
            stride = in.stride, p1 = in.p1;
  const int dir = forward ? 1 : -1;
  const int row_paths = in.diagonals ? 3 : 1;
  const uint16_t* p2 = in.p2_by_intensity_step;
  const std::size_t row_lanes = static_cast<std::size_t>(w) * stride;
  uint16_t* prev[3] = {b.prev[0], b.prev[1], b.prev[2]};
  uint16_t* cur[3] = {b.cur[0], b.cur[1], b.cur[2]};
  uint16_t* min_prev[3] = {b.min_prev[0], b.min_prev[1], b.min_prev[2]};
  uint16_t* min_cur[3] = {b.min_cur[0], b.min_cur[1], b.min_cur[2]};
  for (int i = 0; i < h; ++i) {
    const int y = forward ? i : h - 1 - i;
    SGM_FN(CostRow)(in, y, b.cost);
    uint16_t* sum = sink.begin(sink.context, y, b.sum);
    for (std::size_t k = 0; k < row_lanes; ++k) sum[k] = 0;
    const uint8_t* g = in.gray->ptr<uint8_t>(y);
    const uint8_t* gp = i > 0 ? in.gray->ptr<uint8_t>(y - dir) : nullptr;
    uint16_t h_min = 0;
    int h_buffer = 0;
    for (int xi = 0; xi < w; ++xi) {
      const int x = forward ? xi : w - 1 - xi;
      const std::size_t at = static_cast<std::size_t>(x) * stride;
      const uint8_t* c = b.cost + at;
      uint16_t* s = sum + at;
      uint16_t* h_out = b.horizontal[h_buffer];
      if (xi == 0) {
        h_min = SGM_FN(Init)(c, h_out, s, n, stride);
      } else {
        h_min = SGM_FN(Step)(b.horizontal[h_buffer ^ 1],
                             h_min,
                             c,
                             h_out,
                             s,
                             p1,
                             p2[std::abs(g[x] - g[x - dir])],
                             n,
                             stride);
      }
      h_buffer ^= 1;
      for (int j = 0; j < row_paths; ++j) {
        const int xp = x + kPreviousDx[j];
        uint16_t* out = cur[j] + at;
        if (i == 0 || xp < 0 || xp >= w) {
          min_cur[j][x] = SGM_FN(Init)(c, out, s, n, stride);
        } else {
          min_cur[j][x] =
              SGM_FN(Step)(prev[j] + static_cast<std::size_t>(xp) * stride,
                           min_prev[j][xp],
                           c,
                           out,
                           s,
                           p1,
                           p2[std::abs(g[x] - gp[xp])],
                           n,
                           stride);
        }
      }
    }
    sink.end(sink.context, y, sum);
    for (int j = 0; j < row_paths; ++j) {
      std::swap(prev[j], cur[j]);
      std::swap(min_prev[j], min_cur[j]);
    }
  }
}

#undef SGM_FN
#undef SGM_CAT
#undef SGM_CAT2
