// The body of the census, cost-row and sweep kernels, included twice by
// sgm_kernels.cc: once portable (SGM_SUFFIX Generic) and once compiled for
// AVX2 (SGM_SUFFIX Avx2, SGM_TARGET the target attribute). The compiler
// vectorises the census loops for the target; the per-pixel path update is
// the hand-written CostRow and Pixel of each suffix.
//
// Expects: SGM_SUFFIX, SGM_TARGET, CostRow##SUFFIX and Pixel##SUFFIX.

#define SGM_CAT2(a, b) a##b
#define SGM_CAT(a, b) SGM_CAT2(a, b)
#define SGM_FN(name) SGM_CAT(name, SGM_SUFFIX)

// Census of rows [y0, y1) from the border-replicated image `padded`. The
// bits are gathered byte by byte (plane k: bits 8k..8k+7 of every pixel's
// code, each window pixel doubling its plane and adding its bit), which
// the compiler vectorises 32 pixels to an instruction, then interleaved
// into the 64-bit codes: measured on sgm_bench's pair, several times
// faster than shifting 64-bit codes four pixels at a time.
SGM_TARGET void SGM_FN(CensusRows)(const cv::Mat& padded,
                                   int census_width,
                                   int census_height,
                                   int y0,
                                   int y1,
                                   cv::Mat* out) {
  const int hw = census_width / 2, hh = census_height / 2, cols = out->cols;
  const int bits = census_width * census_height - 1;  // at most 63
  const auto wz = static_cast<std::size_t>(cols);
  std::vector<uint8_t> planes(8 * wz);
  for (int y = y0; y < y1; ++y) {
    std::fill(planes.begin(), planes.end(), uint8_t{0});
    const uint8_t* centre = padded.ptr<uint8_t>(y + hh) + hw;
    int bit = bits - 1;  // of the next window pixel, row-major
    for (int dy = -hh; dy <= hh; ++dy) {
      const uint8_t* row = padded.ptr<uint8_t>(y + hh + dy) + hw;
      for (int dx = -hw; dx <= hw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const uint8_t* __restrict p = row + dx;
        uint8_t* __restrict plane = planes.data() + wz * (bit / 8);
        for (int x = 0; x < cols; ++x) {
          plane[x] = static_cast<uint8_t>(plane[x] * 2 + (p[x] < centre[x]));
        }
        --bit;
      }
    }
    auto* code = out->ptr<uint64_t>(y);
    for (int x = 0; x < cols; ++x) {
      uint64_t c = 0;
      for (int k = 0; k < 8; ++k) {
        c |= static_cast<uint64_t>(planes[wz * k + x]) << (8 * k);
      }
      code[x] = c;
    }
  }
}

// One sweep over all rows. Path buffers hold a block of stride + 16 lanes
// per pixel (the last 16 are guards at 0xFFFF, and one guard block leads
// the buffer; the 8-bit kernel: PathLanes8(n) + 32 lanes, guards at 0xFF),
// so the kernels read L(d - 1) and L(d + 1) with plain
// offset loads; a path without a previous pixel reads a block of zeros
// with min 0, which gives L = C whatever its P2. The row paths' buffers
// start as such blocks, with a block more at x = -1 and x = w that is never
// written: the first row and the diagonals at the ends need no test. Each
// row's P2 steps are looked up in a pass of their own first, which the
// AVX2 suffix runs 32 pixels at a time (see P2StepsAvx2).
// Lane is the type of the path values (uint16_t, or uint8_t where the
// suffix has an 8-bit Pixel); kVectors goes to Pixel (0: from n).
template <class Lane, int kVectors>
SGM_TARGET void SGM_FN(SweepRows)(const SweepInput& in,
                                  bool forward,
                                  const SweepBuffers& b,
                                  const PathBuffers<Lane>& pb,
                                  const RowSink& sink) {
  static constexpr int kPreviousDx[3] = {0, -1, 1};
  const int w = in.width, h = in.height, n = in.num_disparities,
            stride = in.stride, p1 = in.p1;
  const std::size_t block = pb.block;
  const int dir = forward ? 1 : -1;
  const int row_paths = in.diagonals ? 3 : 1;
  const uint16_t* p2 = in.p2_by_intensity_step;
  Lane* prev[3] = {pb.prev[0], pb.prev[1], pb.prev[2]};
  Lane* cur[3] = {pb.cur[0], pb.cur[1], pb.cur[2]};
  Lane* min_prev[3] = {pb.min_prev[0], pb.min_prev[1], pb.min_prev[2]};
  Lane* min_cur[3] = {pb.min_cur[0], pb.min_cur[1], pb.min_cur[2]};
  // P2 of each path at each pixel of the row: along the row, then the
  // paths from the previous row (0 where a path starts).
  std::vector<Lane> p2_row(static_cast<std::size_t>(w) * (1 + row_paths));
  const P2Groups p2_groups(p2);
  for (int i = 0; i < h; ++i) {
    const int y = forward ? i : h - 1 - i;
    const RowBuffers row = sink.begin(sink.context, y, b.sum);
    if (row.compute_cost) SGM_FN(CostRow)(in, y, row.cost, b);
    uint16_t* sum = row.sum;
    const uint16_t* add = row.add;
    const bool stream = row.stream;
    const uint8_t* cost = row.cost;
    const uint8_t* g = in.gray->ptr<uint8_t>(y);
    const uint8_t* gp = i > 0 ? in.gray->ptr<uint8_t>(y - dir) : nullptr;
    Lane* const p2_along = p2_row.data();
    p2_along[forward ? 0 : w - 1] = 0;
    SGM_FN(P2Steps)
    (g + (forward ? 1 : 0),
     g + (forward ? 0 : 1),
     w - 1,
     p2,
     p2_groups,
     p2_along + (forward ? 1 : 0));
    for (int j = 0; j < row_paths; ++j) {
      Lane* const p2_from_row =
          p2_row.data() + static_cast<std::size_t>(w) * (j + 1);
      const int dx = kPreviousDx[j];
      const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
      std::fill(p2_from_row, p2_from_row + w, Lane{0});
      if (gp == nullptr) continue;
      SGM_FN(P2Steps)
      (g + x0, gp + x0 + dx, x1 - x0, p2, p2_groups, p2_from_row + x0);
    }
    Lane h_min = 0;
    int h_buffer = 0;
    for (int xi = 0; xi < w; ++xi) {
      const int x = forward ? xi : w - 1 - xi;
      const std::size_t at = static_cast<std::size_t>(x) * stride;
      const Lane* from[4];
      Lane* to[4];
      Lane mins[4], new_mins[4];
      uint16_t p2s[4];
      // Path 0: along the row.
      from[0] = xi == 0 ? pb.zero : pb.horizontal[h_buffer ^ 1];
      mins[0] = xi == 0 ? 0 : h_min;
      p2s[0] = p2_along[x];
      to[0] = pb.horizontal[h_buffer];
      // Paths 1..: from the previous row (x - 1 and x + 1 may be the
      // blocks past the ends).
      for (int j = 0; j < row_paths; ++j) {
        const std::ptrdiff_t xp = x + kPreviousDx[j];
        from[j + 1] = prev[j] + xp * static_cast<std::ptrdiff_t>(block);
        mins[j + 1] = min_prev[j][xp];
        p2s[j + 1] = p2_row[static_cast<std::size_t>(w) * (j + 1) + x];
        to[j + 1] = cur[j] + static_cast<std::size_t>(x) * block;
      }
      if (row_paths == 3) {
        SGM_FN(Pixel)<4, kVectors>(from,
                                   mins,
                                   p2s,
                                   cost + at,
                                   to,
                                   new_mins,
                                   sum + at,
                                   add == nullptr ? nullptr : add + at,
                                   stream,
                                   p1,
                                   n,
                                   stride);
      } else {
        SGM_FN(Pixel)<2, kVectors>(from,
                                   mins,
                                   p2s,
                                   cost + at,
                                   to,
                                   new_mins,
                                   sum + at,
                                   add == nullptr ? nullptr : add + at,
                                   stream,
                                   p1,
                                   n,
                                   stride);
      }
      h_min = new_mins[0];
      for (int j = 0; j < row_paths; ++j) min_cur[j][x] = new_mins[j + 1];
      h_buffer ^= 1;
    }
    if (stream) SGM_FN(Fence)();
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
