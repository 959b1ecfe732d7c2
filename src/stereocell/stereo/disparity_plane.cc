#include "stereocell/stereo/disparity_plane.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/core/select.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <vector>

namespace stereocell::stereo {

DisparityPlane DisparityPlane::InRightImage() const {
  // x_l = x_r + d and d = a x_l + b y + c, so d (1 - a) = a x_r + b y + c.
  const double k = 1.0 / (1.0 - a);
  return {a * k, b * k, c * k};
}

bool DisparityPlaneOptions::Check(std::string* error) const {
  const char* s = "DisparityPlaneOptions";
  if (!(min_disparity >= 0 && max_disparity > min_disparity + 1)) {
    return ViolatedConstraint(error,
                              s,
                              "max_disparity",
                              max_disparity,
                              "0 <= min_disparity < max_disparity - 1");
  }
  if (coarse_width < 32) {
    return ViolatedConstraint(
        error, s, "coarse_width", coarse_width, "coarse_width >= 32");
  }
  if (window < 3 || window % 2 == 0) {
    return ViolatedConstraint(error, s, "window", window, "odd and >= 3");
  }
  if (!(min_zncc > 0 && min_zncc < 1)) {
    return ViolatedConstraint(
        error, s, "min_zncc", min_zncc, "0 < min_zncc < 1");
  }
  if (!(min_margin >= 0)) {
    return ViolatedConstraint(error, s, "min_margin", min_margin, ">= 0");
  }
  if (!(max_slope > 0 && max_slope < 1)) {
    return ViolatedConstraint(
        error, s, "max_slope", max_slope, "0 < max_slope < 1");
  }
  if (ransac_iterations < 1 || candidates < 1) {
    return ViolatedConstraint(error,
                              s,
                              "ransac_iterations",
                              ransac_iterations,
                              "ransac_iterations >= 1 and candidates >= 1");
  }
  if (!(max_behind >= 0 && max_behind < 1)) {
    return ViolatedConstraint(
        error, s, "max_behind", max_behind, "0 <= max_behind < 1");
  }
  if (!(ransac_inlier_px > 0)) {
    return ViolatedConstraint(
        error, s, "ransac_inlier_px", ransac_inlier_px, "> 0");
  }
  if (finest_level < 1) {
    return ViolatedConstraint(
        error, s, "finest_level", finest_level, "finest_level >= 1");
  }
  return true;
}

namespace {

// Below half a grey level of local contrast a block holds nothing but
// quantisation: its correlation peak means nothing.
constexpr double kMinBlockContrast = 0.5;
// Tukey's biweight constant: 95 % efficiency for Gaussian noise.
constexpr double kTukey = 4.685;

cv::Mat Grey32(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

// Structure, not brightness: a difference of Gaussians keeps the table's
// stains, shadows' edges and contact lines and drops exposure, gain and
// vignetting.
cv::Mat BandPass(const cv::Mat& grey) {
  cv::Mat fine, coarse;
  cv::GaussianBlur(grey, fine, cv::Size(), 0.7);
  cv::GaussianBlur(grey, coarse, cv::Size(), 4.0);
  return fine - coarse;
}

// One resolution: pixel x here is (x + 0.5) s - 0.5 at full resolution.
struct Level {
  int scale = 1;
  cv::Mat left, right, right_gx;  // band-passed CV_32F; d/dx of right
  // Buffers of Accumulate, kept between its calls: allocated anew each
  // time, their page faults cost a tenth of the fit.
  mutable std::vector<float> residual, gradient, abs_residual, select_scratch;
  mutable std::vector<uint8_t> valid;
  mutable std::vector<std::size_t> sampled;
};

Level MakeLevel(const cv::Mat& left, const cv::Mat& right, int scale) {
  Level lv;
  lv.scale = scale;
  cv::Mat l = left, r = right;
  if (scale > 1) {
    const cv::Size size(std::max(1, cvRound(left.cols / double(scale))),
                        std::max(1, cvRound(left.rows / double(scale))));
    cv::resize(left, l, size, 0, 0, cv::INTER_AREA);
    cv::resize(right, r, size, 0, 0, cv::INTER_AREA);
  }
  lv.left = BandPass(l);
  lv.right = BandPass(r);
  cv::Sobel(lv.right, lv.right_gx, CV_32F, 1, 0, 3, 1.0 / 8);
  return lv;
}

DisparityPlane ToLevel(const DisparityPlane& p, int s) {
  const double k = 0.5 * s - 0.5;
  return {p.a, p.b, (p.c + (p.a + p.b) * k) / s};
}

DisparityPlane ToFull(const DisparityPlane& p, int s) {
  const double k = 0.5 * s - 0.5;
  return {p.a, p.b, p.c * s - (p.a + p.b) * k};
}

// The Jacobian of ToFull: (a, b, c)_full = T (a, b, c)_level.
cv::Matx33d ToFullJacobian(int s) {
  const double k = 0.5 * s - 0.5;
  return {1, 0, 0, 0, 1, 0, -k, -k, static_cast<double>(s)};
}

struct Match {
  float x, y, d;
};

// The confident block matches of one level against n shifted copies of
// its right image: shifted(k) is the right image sampled at the disparity
// disparity(k, x, y), the ZNCC over window x window blocks at each k; a
// match is a clear, unique peak (min_zncc, min_margin over any k more
// than one step away), its disparity disparity(k + t, x, y) at the
// fractional index k + t of a parabola through the peak (the disparity
// function interpolates between the shifts). `peak`, when given, gets
// every block's best disparity (NaN where the block has none).
template <typename Shifted, typename DisparityOf>
std::vector<Match> BlockMatches(const cv::Mat& l,
                                int n,
                                const Shifted& shifted,
                                const DisparityOf& disparity,
                                const DisparityPlaneOptions& o,
                                cv::Mat* peak = nullptr) {
  const int w = l.cols, h = l.rows, half = o.window / 2;
  std::vector<Match> out;
  if (peak != nullptr) *peak = cv::Mat(l.size(), CV_32F, cv::Scalar(NAN));
  if (n < 3) return out;
  const cv::Size box(o.window, o.window);
  cv::Mat ml, sl;
  cv::boxFilter(l, ml, CV_32F, box);
  cv::boxFilter(l.mul(l), sl, CV_32F, box);
  sl = sl - ml.mul(ml);
  cv::max(sl, 1e-6, sl);
  cv::sqrt(sl, sl);
  std::vector<cv::Mat> volume(static_cast<std::size_t>(n));
  // The shifts in one chunk a thread, each chunk's buffers reused from one
  // shift to the next: fresh ones for each cost a fifth of the fit in page
  // faults.
  const std::size_t chunks =
      std::min<std::size_t>(static_cast<std::size_t>(n),
                            static_cast<std::size_t>(DefaultThreadCount()));
  ParallelFor(chunks, [&](std::size_t chunk) {
    cv::Mat rs, unseen, rr, lrs, mr, sr, lr, grown;
    const cv::Mat grow = cv::Mat::ones(box, CV_8U);
    for (std::size_t k = chunk; k < static_cast<std::size_t>(n); k += chunks) {
      shifted(static_cast<int>(k), &rs, &unseen);
      cv::multiply(rs, rs, rr);
      cv::multiply(l, rs, lrs);
      cv::boxFilter(rs, mr, CV_32F, box);
      cv::boxFilter(rr, sr, CV_32F, box);
      cv::boxFilter(lrs, lr, CV_32F, box);
      // Where the window reaches past the right image's edge.
      cv::dilate(unseen, grown, grow);
      cv::Mat& z = volume[k];
      z.create(l.size(), CV_32F);
      for (int y = 0; y < h; ++y) {
        const float* pm = mr.ptr<float>(y);
        const float* ps = sr.ptr<float>(y);
        const float* pc = lr.ptr<float>(y);
        const float* pml = ml.ptr<float>(y);
        const float* psl = sl.ptr<float>(y);
        const uint8_t* pg = grown.ptr<uint8_t>(y);
        float* pz = z.ptr<float>(y);
        for (int x = 0; x < w; ++x) {
          const float sd = std::sqrt(std::max(ps[x] - pm[x] * pm[x], 1e-6f));
          pz[x] = pg[x] ? -2.f : (pc[x] - pml[x] * pm[x]) / (psl[x] * sd);
        }
      }
    }
  });
  // The rows scanned in parallel, their matches joined in row order.
  std::vector<std::vector<Match>> rows(static_cast<std::size_t>(h));
  ParallelFor(
      static_cast<std::size_t>(std::max(0, h - 2 * half)),
      [&](std::size_t row) {
        const int y = half + static_cast<int>(row);
        std::vector<Match>& found = rows[row];
        for (int x = half; x < w - half; ++x) {
          if (sl.at<float>(y, x) < kMinBlockContrast) continue;
          int best = -1;
          float best_z = -2;
          for (int k = 0; k < n; ++k) {
            const float z = volume[static_cast<std::size_t>(k)].at<float>(y, x);
            if (z > best_z) {
              best_z = z;
              best = k;
            }
          }
          if (peak != nullptr && best >= 0) {
            peak->at<float>(y, x) =
                static_cast<float>(disparity(double(best), x, y));
          }
          if (best <= 0 || best >= n - 1 || best_z < o.min_zncc) continue;
          float second = -2;
          for (int k = 0; k < n; ++k) {
            if (std::abs(k - best) <= 1) continue;
            second = std::max(
                second, volume[static_cast<std::size_t>(k)].at<float>(y, x));
          }
          if (best_z - second < o.min_margin) continue;
          const float zm =
              volume[static_cast<std::size_t>(best) - 1].at<float>(y, x);
          const float zp =
              volume[static_cast<std::size_t>(best) + 1].at<float>(y, x);
          const float denom = zm - 2 * best_z + zp;
          const float offset = denom < 0 ? 0.5f * (zm - zp) / denom : 0.f;
          found.push_back({static_cast<float>(x),
                           static_cast<float>(y),
                           static_cast<float>(disparity(best + offset, x, y))});
        }
      });
  for (const std::vector<Match>& found : rows) {
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

// The confident block matches of the coarse level over the whole range.
std::vector<Match> CoarseMatches(const Level& lv,
                                 const DisparityPlaneOptions& o,
                                 cv::Mat* peak) {
  const cv::Mat& r = lv.right;
  const int w = r.cols, h = r.rows;
  const int d_lo = std::max(0, static_cast<int>(o.min_disparity / lv.scale));
  const int d_hi =
      std::min(w - o.window - 1,
               static_cast<int>(std::ceil(o.max_disparity / lv.scale)));
  if (d_hi < d_lo + 2) {
    if (peak != nullptr)
      *peak = cv::Mat(lv.left.size(), CV_32F, cv::Scalar(NAN));
    return {};
  }
  auto shifted = [&](int k, cv::Mat* rs, cv::Mat* unseen) {
    const int d = d_lo + k;
    rs->create(r.size(), CV_32F);
    rs->setTo(0);
    r(cv::Rect(0, 0, w - d, h)).copyTo((*rs)(cv::Rect(d, 0, w - d, h)));
    unseen->create(r.size(), CV_8U);
    unseen->setTo(0);
    (*unseen)(cv::Rect(0, 0, std::min(w, d + 1), h)).setTo(1);
  };
  return BlockMatches(
      lv.left,
      d_hi - d_lo + 1,
      shifted,
      [&](double k, int, int) { return d_lo + k; },
      o,
      peak);
}

// The confident block matches of a level within `reach` of its pixels of
// the plane p (this level's), behind it and in front of it: the right
// image warped by the plane once, then shifted by whole pixels (a shift
// by k samples the right image at x - k - p(x - k, y), the disparity
// p(x, y) + k (1 - a), exactly, p being affine). So that a taller object's
// blocks do not take a false peak inside the reach, the shifts go on in
// steps of two up to `up`; matches found there are dropped.
std::vector<Match> MatchesAbout(const Level& lv,
                                const DisparityPlane& p,
                                int reach,
                                int up,
                                const DisparityPlaneOptions& o) {
  const cv::Mat& r = lv.right;
  const int w = r.cols, h = r.rows;
  cv::Mat map_x(r.size(), CV_32F), map_y(r.size(), CV_32F);
  for (int y = 0; y < h; ++y) {
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      mx[x] = static_cast<float>(x - p.At(x, y));
      my[x] = static_cast<float>(y);
    }
  }
  cv::Mat warped;
  cv::remap(r,
            warped,
            map_x,
            map_y,
            cv::INTER_LINEAR,
            cv::BORDER_CONSTANT,
            cv::Scalar(0));
  const cv::Mat outside = (map_x < 0) | (map_x > w - 1);
  std::vector<int> shifts;
  for (int k = -reach; k <= reach + 1; ++k) shifts.push_back(k);
  for (int k = reach + 3; k <= up; k += 2) shifts.push_back(k);
  auto shifted = [&](int i, cv::Mat* rs, cv::Mat* unseen) {
    const int k = shifts[static_cast<std::size_t>(i)];
    rs->create(r.size(), CV_32F);
    rs->setTo(0);
    unseen->create(r.size(), CV_8U);
    unseen->setTo(1);
    const int n = w - std::abs(k);
    if (n > 0) {
      const cv::Rect from(std::max(0, -k), 0, n, h),
          to(std::max(0, k), 0, n, h);
      warped(from).copyTo((*rs)(to));
      outside(from).copyTo((*unseen)(to));
    }
  };
  std::vector<Match> all = BlockMatches(
      lv.left,
      static_cast<int>(shifts.size()),
      shifted,
      [&](double i, int x, int y) {
        // The shift at a fractional index: between its two neighbours.
        const std::size_t i0 =
            std::min(static_cast<std::size_t>(i), shifts.size() - 2);
        const double k = shifts[i0] + (i - i0) * (shifts[i0 + 1] - shifts[i0]);
        return p.At(x, y) + k * (1 - p.a);
      },
      o);
  std::vector<Match> out;
  for (const Match& m : all) {
    if (m.d - p.At(m.x, m.y) <= (reach + 1) * (1 - p.a)) out.push_back(m);
  }
  return out;
}

bool SolvePlane(const std::vector<const Match*>& m, DisparityPlane* p) {
  cv::Matx33d ata = cv::Matx33d::zeros();
  cv::Vec3d atb(0, 0, 0);
  for (const Match* q : m) {
    const cv::Vec3d row(q->x, q->y, 1);
    ata += row * row.t();
    atb += row * q->d;
  }
  cv::Vec3d s;
  if (!cv::solve(ata, atb, s, cv::DECOMP_CHOLESKY)) return false;
  *p = {s[0], s[1], s[2]};
  return std::isfinite(s[0]) && std::isfinite(s[1]) && std::isfinite(s[2]);
}

// Least squares on the matches within `band` of *p, twice (the band
// tightens about the refined plane).
void RefineOnInliers(const std::vector<Match>& matches,
                     double band,
                     DisparityPlane* p) {
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<const Match*> in;
    for (const Match& m : matches) {
      if (std::abs(p->At(m.x, m.y) - m.d) < band) in.push_back(&m);
    }
    if (in.size() >= 3) SolvePlane(in, p);
  }
}

// Sequential RANSAC: the best plane of the matches, then the best of those
// left, up to `count` planes. With `back_most`, each match more than twice
// the inlier band behind a plane (behind as the comparison of the
// candidates counts it: the band alone holds only some of the table's own
// matches, and a plane slightly behind the table then scores better)
// counts against it as much as kBehindCost matches on it: nothing is seen
// through a table. On a plain table most
// matches are the objects' outlines, fattened onto the table beside them
// and a little in front of it; the most matches lie on a plane tilted
// through those, while the table's own (its shadows' edges, the contact
// lines) have nothing behind them. A rendered plain table tilted 15
// degrees with its objects on one side: the plane 5 degrees off without
// this candidate, 1 with it; at 10 degrees, 1.5 -> 0.03. Behind at twice
// the band instead of once: seed 15 at 11 degrees 11.5 -> 0.16 degrees
// off, at 16 degrees 8.3 -> 2.5.
constexpr int kBehindCost = 5;

std::vector<std::pair<DisparityPlane, int>> RansacPlanes(
    std::vector<Match> matches,
    const DisparityPlaneOptions& o,
    int count,
    bool back_most = false) {
  std::vector<std::pair<DisparityPlane, int>> out;
  std::mt19937 rng(o.seed);
  constexpr std::size_t kMinMatches = 30;
  for (int round = 0; round < count && matches.size() >= kMinMatches; ++round) {
    std::uniform_int_distribution<std::size_t> pick(0, matches.size() - 1);
    // The samples drawn in order, the hypotheses scored in parallel over
    // the matches' columns (the same planes and counts as one at a time,
    // in half the time on 2 cores).
    const std::size_t iterations =
        static_cast<std::size_t>(std::max(0, o.ransac_iterations));
    std::vector<std::array<std::size_t, 3>> draws(iterations);
    for (auto& d : draws) d = {pick(rng), pick(rng), pick(rng)};
    std::vector<double> xs, ys, ds;
    for (const Match& m : matches) {
      xs.push_back(m.x);
      ys.push_back(m.y);
      ds.push_back(m.d);
    }
    std::vector<DisparityPlane> planes(iterations);
    std::vector<int> score(iterations, 0);
    const double band = o.ransac_inlier_px;
    ParallelFor(iterations, [&](std::size_t it) {
      const auto& d = draws[it];
      const std::vector<const Match*> s = {
          &matches[d[0]], &matches[d[1]], &matches[d[2]]};
      DisparityPlane& p = planes[it];
      if (!SolvePlane(s, &p)) return;
      if (std::abs(p.a) > o.max_slope || std::abs(p.b) > o.max_slope) return;
      int inliers = 0, behind = 0;
      for (std::size_t j = 0; j < xs.size(); ++j) {
        const double r = ds[j] - p.At(xs[j], ys[j]);
        inliers += std::abs(r) < band;
        behind += r < -2 * band;
      }
      score[it] = back_most ? inliers - kBehindCost * behind : inliers;
    });
    // The first of the best scores, as a sequential search keeps it.
    DisparityPlane best;
    int best_count = 0;
    for (std::size_t it = 0; it < iterations; ++it) {
      if (score[it] > best_count) {
        best_count = score[it];
        best = planes[it];
      }
    }
    if (best_count < static_cast<int>(kMinMatches)) break;
    // Least squares on the inliers, twice (the band tightens).
    RefineOnInliers(matches, o.ransac_inlier_px, &best);
    std::vector<Match> rest;
    int inliers = 0;
    for (const Match& m : matches) {
      if (std::abs(best.At(m.x, m.y) - m.d) < o.ransac_inlier_px) {
        ++inliers;
      } else {
        rest.push_back(m);
      }
    }
    out.emplace_back(best, inliers);
    matches.swap(rest);
  }
  return out;
}

// Matches more than twice the band behind the plane p (the same level).
int Behind(const std::vector<Match>& matches,
           const DisparityPlane& p,
           double band) {
  int n = 0;
  for (const Match& m : matches) n += m.d - p.At(m.x, m.y) < -2 * band;
  return n;
}

// Whether a count of `fewer` is below one of `more` by kSignificant
// standard deviations of their difference (Poisson counts).
constexpr double kSignificant = 3;
bool SignificantlyFewer(int fewer, int more) {
  return more - fewer >= kSignificant * std::sqrt(std::max(1, fewer + more));
}

// Of the planes through three matches within `limit` px of `near` at
// every corner of a w x h image, and with at least kBackMostShare of the
// most inliers any of them has: the one with the fewest matches behind
// it (the most inliers among equals), refined by least squares on its
// inliers.
constexpr double kBackMostShare = 0.5;
DisparityPlane BackMost(const std::vector<Match>& matches,
                        const DisparityPlane& near,
                        double limit,
                        const cv::Size& size,
                        double band,
                        const DisparityPlaneOptions& o) {
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, matches.size() - 1);
  const std::size_t iterations =
      2 * static_cast<std::size_t>(std::max(1, o.ransac_iterations));
  std::vector<std::array<std::size_t, 3>> draws(iterations);
  for (auto& d : draws) d = {pick(rng), pick(rng), pick(rng)};
  std::vector<DisparityPlane> planes(iterations);
  std::vector<int> inliers(iterations, -1), behind(iterations, 0);
  ParallelFor(iterations, [&](std::size_t it) {
    const auto& d = draws[it];
    DisparityPlane& p = planes[it];
    if (!SolvePlane({&matches[d[0]], &matches[d[1]], &matches[d[2]]}, &p)) {
      return;
    }
    for (const double x : {0.0, size.width - 1.0}) {
      for (const double y : {0.0, size.height - 1.0}) {
        if (std::abs(p.At(x, y) - near.At(x, y)) > limit) return;
      }
    }
    int in = 0, b = 0;
    for (const Match& m : matches) {
      const double r = m.d - p.At(m.x, m.y);
      in += std::abs(r) < band;
      b += r < -2 * band;
    }
    inliers[it] = in;
    behind[it] = b;
  });
  const int most = *std::max_element(inliers.begin(), inliers.end());
  std::size_t best = iterations;
  for (std::size_t it = 0; it < iterations; ++it) {
    if (inliers[it] < 0 || inliers[it] < kBackMostShare * most) continue;
    if (best == iterations || behind[it] < behind[best] ||
        (behind[it] == behind[best] && inliers[it] > inliers[best])) {
      best = it;
    }
  }
  if (best == iterations) return near;
  DisparityPlane p = planes[best];
  RefineOnInliers(matches, band, &p);
  return p;
}

// The finer level's confident matches within kBehindReach of its pixels
// of the plane `full` (full resolution) behind and in front of it, the
// shifts going on above it as far as the tallest of the coarse matches
// (their 99.5th percentile above the plane, at most kAboveReach); a match
// where the coarse level's best disparity lies beyond the reach above the
// plane is a taller object's, dropped.
constexpr int kBehindReach = 6;  // px at the finer level
constexpr int kAboveReach = 24;  // px at the finer level
constexpr std::size_t kMinFineMatches = 30;
std::vector<Match> MatchesNear(const Level& fine,
                               const Level& top,
                               const cv::Mat& coarse_peak,
                               const std::vector<Match>& coarse_matches,
                               const DisparityPlane& full,
                               const DisparityPlaneOptions& o) {
  const DisparityPlane at_top = ToLevel(full, top.scale);
  const double f = static_cast<double>(fine.scale) / top.scale;
  std::vector<float> above;
  above.reserve(coarse_matches.size());
  for (const Match& m : coarse_matches) {
    above.push_back(static_cast<float>(m.d - at_top.At(m.x, m.y)));
  }
  double tallest = 0;
  if (!above.empty()) {
    const std::size_t k = static_cast<std::size_t>(0.995 * (above.size() - 1));
    std::nth_element(above.begin(), above.begin() + k, above.end());
    tallest = above[k];
  }
  const int up = std::clamp(
      static_cast<int>(std::ceil(tallest / f)) + 2, kBehindReach, kAboveReach);
  std::vector<Match> out;
  for (const Match& m :
       MatchesAbout(fine, ToLevel(full, fine.scale), kBehindReach, up, o)) {
    const int cx =
        std::clamp(cvRound((m.x + 0.5) * f - 0.5), 0, coarse_peak.cols - 1);
    const int cy =
        std::clamp(cvRound((m.y + 0.5) * f - 0.5), 0, coarse_peak.rows - 1);
    const float peak = coarse_peak.at<float>(cy, cx);
    if (std::isfinite(peak) &&
        peak - at_top.At(cx, cy) > kBehindReach * f + 1) {
      continue;
    }
    out.push_back(m);
  }
  return out;
}

// One level's normal equations at a plane: J^T W J, J^T W r and the
// robust sigma of the residuals r = L(x, y) - R(x - d(x, y), y) over the
// pixels with x in [x_begin, x_end), Tukey's weights at kTukey sigmas.
struct LevelSums {
  cv::Matx33d normal = cv::Matx33d::zeros();
  cv::Vec3d gradient{0, 0, 0};
  double sigma = 0;    // robust, of the difference
  double s2 = 0;       // weighted residual variance
  double support = 0;  // share of the pixels with weight above one half
  bool ok = false;     // enough pixels
};

// Where x - d(x, y) = xr falls in a row of w samples: its left neighbour
// x0 and the weight t of x0 + 1 for linear interpolation; false where it
// falls outside the row (or xr is not a number).
bool WarpedSample(double xr, int w, int* x0, double* t) {
  if (!(xr >= 0) || xr > w - 1.001) return false;
  *x0 = static_cast<int>(xr);
  *t = xr - *x0;
  return true;
}

LevelSums Accumulate(const Level& lv,
                     const DisparityPlane& p,
                     int x_begin,
                     int x_end) {
  const cv::Mat& l = lv.left;
  const int w = l.cols, h = l.rows;
  LevelSums out;
  std::vector<float>& residual = lv.residual;
  std::vector<float>& gradient = lv.gradient;
  std::vector<uint8_t>& valid = lv.valid;
  residual.resize(static_cast<std::size_t>(w) * h);
  gradient.resize(residual.size());
  valid.resize(residual.size());
  const int xb = std::max(0, x_begin), xe = std::min(w, x_end);
  // The robust sigma from every third pixel (a median of 400 000 is as
  // good as one of 1.2 million, at a third of the time): sample j is
  // pixel 3 j, +inf where that pixel is not valid (it sorts past them all).
  std::vector<float>& sample = lv.abs_residual;
  sample.resize((residual.size() + 2) / 3);
  std::vector<std::size_t>& sampled = lv.sampled;
  sampled.assign(static_cast<std::size_t>(h), 0);
  ParallelFor(static_cast<std::size_t>(h), [&](std::size_t yy) {
    const int y = static_cast<int>(yy);
    const float* lp = l.ptr<float>(y);
    const float* rp = lv.right.ptr<float>(y);
    const float* gp = lv.right_gx.ptr<float>(y);
    const std::size_t row = static_cast<std::size_t>(y) * w;
    float* res = residual.data() + row;
    float* grad = gradient.data() + row;
    uint8_t* ok = valid.data() + row;
    std::fill(ok, ok + w, uint8_t{0});
    for (int x = xb; x < xe; ++x) {
      const double xr = x - p.At(x, y);
      int x0 = 0;
      double td = 0;
      if (!WarpedSample(xr, w, &x0, &td)) continue;
      const float t = static_cast<float>(td);
      res[x] = lp[x] - ((1 - t) * rp[x0] + t * rp[x0 + 1]);
      grad[x] = (1 - t) * gp[x0] + t * gp[x0 + 1];
      ok[x] = 1;
    }
    std::size_t n = 0;
    for (std::size_t i = (row + 2) / 3 * 3; i < row + w; i += 3) {
      const std::size_t x = i - row;
      sample[i / 3] =
          ok[x] ? std::abs(res[x]) : std::numeric_limits<float>::infinity();
      n += ok[x];
    }
    sampled[yy] = n;
  });
  std::size_t samples = 0;
  for (const std::size_t n : sampled) samples += n;
  if (samples < 100) return out;
  const double sigma = std::max(
      1e-3,
      1.4826 *
          KthSmallestNonNegative(
              sample.data(), sample.size(), samples / 2, &lv.select_scratch));
  const double cutoff = kTukey * sigma;
  struct Sums {
    std::array<double, 11> s{};  // J^T W J (6), J^T W r (3), W r^2, W
    double pixels = 0, supported = 0;
  };
  std::vector<Sums> rows(static_cast<std::size_t>(h));
  ParallelFor(static_cast<std::size_t>(h), [&](std::size_t yy) {
    const int y = static_cast<int>(yy);
    const std::size_t row = static_cast<std::size_t>(y) * w;
    const float* res = residual.data() + row;
    const float* grad = gradient.data() + row;
    const uint8_t* ok = valid.data() + row;
    // Local sums: stores through the row's struct would alias the byte
    // loads of `ok` and be kept in memory (3x slower).
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0,
           s8 = 0, s9 = 0, s10 = 0, pixels = 0, supported = 0;
    const double dy = y;
    for (int x = xb; x < xe; ++x) {
      if (!ok[x]) continue;
      pixels += 1;
      const double r = res[x];
      const double u = r / cutoff;
      if (std::abs(u) >= 1) continue;
      const double wt = (1 - u * u) * (1 - u * u);
      supported += wt > 0.5;
      const double g = grad[x];
      const double j0 = g * x, j1 = g * dy, j2 = g;
      s0 += wt * j0 * j0;
      s1 += wt * j0 * j1;
      s2 += wt * j0 * j2;
      s3 += wt * j1 * j1;
      s4 += wt * j1 * j2;
      s5 += wt * j2 * j2;
      s6 += wt * j0 * r;
      s7 += wt * j1 * r;
      s8 += wt * j2 * r;
      s9 += wt * r * r;
      s10 += wt;
    }
    rows[yy].s = {s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10};
    rows[yy].pixels = pixels;
    rows[yy].supported = supported;
  });
  std::array<double, 11> sum{};
  double supported = 0, total = 0;
  for (const Sums& row : rows) {
    for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += row.s[k];
    supported += row.supported;
    total += row.pixels;
  }
  out.normal = cv::Matx33d(
      sum[0], sum[1], sum[2], sum[1], sum[3], sum[4], sum[2], sum[4], sum[5]);
  out.gradient = cv::Vec3d(sum[6], sum[7], sum[8]);
  out.sigma = sigma;
  out.s2 = sum[10] > 3 ? sum[9] / (sum[10] - 3) : 0;
  out.support = total > 0 ? supported / total : 0;
  out.ok = true;
  return out;
}

struct Alignment {
  DisparityPlane plane;  // full resolution
  double sigma = 0;      // of the finest level
  double support = 0;    // of the finest level
};

// Direct alignment over several levels at once (several bands of the
// pair's structure: a stain at the finest, the table's shading at the
// coarsest), Gauss-Newton on the sum of each level's cost weighted by its
// own noise (1 / s2): the parameters are the full-resolution plane's,
// each level's equations brought to them by ToFullJacobian. x_begin and
// x_end restrict the pixels (full resolution).
Alignment Align(const std::vector<const Level*>& levels,
                DisparityPlane p,
                int iterations,
                int x_begin = 0,
                int x_end = 1 << 30) {
  Alignment out;
  out.plane = p;
  for (int it = 0; it < iterations; ++it) {
    cv::Matx33d info = cv::Matx33d::zeros();
    cv::Vec3d grad(0, 0, 0);
    double sigma = 0, support = 0;
    for (const Level* lv : levels) {
      const int s = lv->scale;
      // Full-resolution x to this level: (x + 0.5) / s - 0.5.
      const int xb = static_cast<int>(std::floor((x_begin + 0.5) / s - 0.5));
      const int xe = static_cast<int>(
          std::min<double>(lv->left.cols, std::ceil((x_end + 0.5) / s - 0.5)));
      const LevelSums sums = Accumulate(*lv, ToLevel(p, s), xb, xe);
      if (!sums.ok || !(sums.s2 > 0)) continue;
      // In level parameters q the step solves N q = -g; with q = T^-1 p
      // (p full): (T^-T N T^-1) dp = -T^-T g.
      cv::Matx33d t_inv;
      cv::invert(ToFullJacobian(s), t_inv);
      info += t_inv.t() * sums.normal * t_inv * (1 / sums.s2);
      grad += t_inv.t() * sums.gradient * (1 / sums.s2);
      sigma = sums.sigma;  // levels go coarse to fine: the finest stays
      support = sums.support;
    }
    out.sigma = sigma;
    out.support = support;
    cv::Vec3d step;
    if (!cv::solve(info, -grad, step, cv::DECOMP_CHOLESKY)) break;
    // r = L - R(x - d): dr/dp = +g (x, y, 1); the step solves J s = -r.
    p.a += step[0];
    p.b += step[1];
    p.c += step[2];
    out.plane = p;
    const int s0 = levels.back()->scale;
    const double w = levels.back()->left.cols * s0,
                 h = levels.back()->left.rows * s0;
    // Converged when the step moves no corner of the image by 0.01 px
    // (at 0.001 px the fits take twice as long and agree to 0.02 px).
    if (std::abs(step[0]) * w + std::abs(step[1]) * h + std::abs(step[2]) <
        0.01) {
      break;
    }
  }
  return out;
}

// Residuals of neighbouring pixels are not independent: every level is
// band-passed over a few of its pixels (the coarsest, 80 px wide, over
// about 60 px of the full image), and a stain or a shadow's edge is one
// feature however many pixels it covers. The covariance taken from the
// cost's curvature alone counts every pixel as a measurement of its own
// (on the rendered plain tables 10-200 times too small). Tiles of this
// size (px, full resolution), each one measurement, give the
// cluster-robust ("sandwich") covariance H^-1 (sum_k u_k u_k^T) H^-1 with
// u_k the score of tile k.
constexpr int kClusterPx = 128;

// What neither the tiles nor the halves see: pixels that lie within the
// loss but off the plane (the tops of low objects a fraction of a pixel
// above it, the outlines' blur) pull the whole fit by a few hundredths
// of a pixel, the same way in every tile. On the rendered plain tables
// where the plane was right (56 of 69 stages, seeds 1-26, scripts/
// eval_plain_tables.sh) the error at the centre was 0.027 px on average,
// 0.048 rms, the random part 0.002-0.008 px; with this floor 70 % of the
// errors lie within one reported sigma and 96 % within two (as a normal
// error would: 68 and 95).
constexpr double kSystematicPx = 0.04;

// The covariance of (a, b, c), full resolution, at the optimum p of Align
// over `levels`: cluster-robust over kClusterPx tiles. Zero where the
// information matrix is singular.
cv::Matx33d ClusterCovariance(const std::vector<const Level*>& levels,
                              const DisparityPlane& p,
                              cv::Size full) {
  const int ntx = (full.width + kClusterPx - 1) / kClusterPx;
  const int nty = (full.height + kClusterPx - 1) / kClusterPx;
  std::vector<cv::Vec3d> score(static_cast<std::size_t>(ntx) * nty,
                               cv::Vec3d(0, 0, 0));
  cv::Matx33d info = cv::Matx33d::zeros();
  for (const Level* lv : levels) {
    const int s = lv->scale;
    const int w = lv->left.cols, h = lv->left.rows;
    const LevelSums sums = Accumulate(*lv, ToLevel(p, s), 0, w);
    if (!sums.ok || !(sums.s2 > 0)) continue;
    cv::Matx33d t_inv;
    cv::invert(ToFullJacobian(s), t_inv);
    info += t_inv.t() * sums.normal * t_inv * (1 / sums.s2);
    // Accumulate left each pixel's residual and gradient in the level's
    // buffers; the same weights, summed a tile at a time.
    const double cutoff = kTukey * sums.sigma;
    auto tile = [s](int i, int tiles) {
      return std::min(
          tiles - 1,
          std::max(0, static_cast<int>(((i + 0.5) * s - 0.5) / kClusterPx)));
    };
    std::vector<cv::Vec3d> level_score(score.size(), cv::Vec3d(0, 0, 0));
    for (int y = 0; y < h; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * w;
      const int ty = tile(y, nty);
      for (int x = 0; x < w; ++x) {
        if (!lv->valid[row + x]) continue;
        const double r = lv->residual[row + x];
        const double u = r / cutoff;
        if (std::abs(u) >= 1) continue;
        const double wt = (1 - u * u) * (1 - u * u);
        const double g = wt * r * lv->gradient[row + x];
        level_score[static_cast<std::size_t>(ty) * ntx + tile(x, ntx)] +=
            cv::Vec3d(g * x, g * y, g);
      }
    }
    for (std::size_t k = 0; k < score.size(); ++k) {
      score[k] += t_inv.t() * level_score[k] * (1 / sums.s2);
    }
  }
  cv::Matx33d bread;
  if (cv::invert(info, bread, cv::DECOMP_CHOLESKY) == 0) {
    return cv::Matx33d::zeros();
  }
  cv::Matx33d meat = cv::Matx33d::zeros();
  for (const cv::Vec3d& u : score) meat += u * u.t();
  // The small-sample factor of the cluster-robust estimator: G / (G - 1)
  // over the G tiles that carry any score.
  int g = 0;
  for (const cv::Vec3d& u : score) g += cv::norm(u) > 0;
  const double factor = g > 1 ? g / (g - 1.0) : 1.0;
  return bread * meat * bread * factor;
}

// Planes that differ by at most this at every corner of the image (px,
// full resolution) are one candidate.
constexpr double kSamePlanePx = 1.0;
// Candidates whose coarse sigmas agree to this share are ones the coarse
// level cannot tell apart (on the rendered plain tables they agree to
// 0.1-1 %; a plane behind a textured table, with nothing on it, is off by
// tens of per cent).
constexpr double kSameSigma = 0.02;
// Another candidate wins over the first (the best coarse sigma) only when
// its structure cost is lower by this share.
constexpr double kClearlyBetter = 0.03;
// At most this many distinct candidates are refined to the comparison
// level (each costs about a tenth of the fit).
constexpr std::size_t kRefined = 3;
// The share of a level's pixels where the left image has the most
// structure along x: where a plane's residual depends on the plane.
constexpr double kStructureShare = 0.05;

std::vector<int> StructurePixels(const Level& lv) {
  cv::Mat gx;
  cv::Sobel(lv.left, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  gx = cv::abs(gx);
  std::vector<float> all(gx.begin<float>(), gx.end<float>());
  const std::size_t k = static_cast<std::size_t>(
      (1 - kStructureShare) * static_cast<double>(all.size()));
  std::nth_element(all.begin(), all.begin() + k, all.end());
  const float threshold = all[k];
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(gx.total()); ++i) {
    if (gx.at<float>(i / gx.cols, i % gx.cols) >= threshold) out.push_back(i);
  }
  return out;
}

// The mean squared difference between the left image and the right one
// warped by the plane `p` (this level's), truncated at `cutoff`, over
// `pixels`: on a plain table nearly every other pixel is noise for every
// candidate plane, and the robust sigma over the whole image tells them
// apart by a per cent at most. Where the warp leaves the image, cutoff^2.
// Rendered plain tables (scripts/eval_plain_tables.sh): seed 12 at 19
// degrees, 33.6 -> 1.3 degrees off (the best coarse sigma was a plane
// tilted the other way through the objects' outlines; 0.8 with the
// RANSAC's behind at twice the band); the 26 stages of seeds 1-10 the
// same as with the coarse sigma alone.
double StructureCost(const Level& lv,
                     const std::vector<int>& pixels,
                     const DisparityPlane& p,
                     double cutoff) {
  const int w = lv.left.cols;
  const double c2 = cutoff * cutoff;
  double sum = 0;
  for (const int i : pixels) {
    const int x = i % w, y = i / w;
    int x0 = 0;
    double t = 0;
    if (!WarpedSample(x - p.At(x, y), w, &x0, &t)) {
      sum += c2;
      continue;
    }
    const float* rp = lv.right.ptr<float>(y);
    const double r =
        lv.left.at<float>(y, x) - ((1 - t) * rp[x0] + t * rp[x0 + 1]);
    sum += std::min(r * r, c2);
  }
  return pixels.empty() ? 0 : sum / static_cast<double>(pixels.size());
}
}  // namespace

// The pair as both fits take it (checked, grey, float) and the scales of
// the coarse and finest levels.
struct PairLevels {
  cv::Mat left, right;
  int coarse = 1, finest = 1;
};
PairLevels PreparePair(const cv::Mat& left,
                       const cv::Mat& right,
                       const DisparityPlaneOptions& o) {
  CheckOptionsOrThrow(o);
  if (left.empty() || left.size() != right.size() ||
      left.type() != right.type() || left.depth() != CV_8U) {
    throw InvalidInput("the plane fit needs two 8-bit images of one size");
  }
  PairLevels p;
  p.left = Grey32(left);
  p.right = Grey32(right);
  p.coarse = std::max(1, cvRound(left.cols / double(o.coarse_width)));
  p.finest = std::min(o.finest_level, p.coarse);
  return p;
}

// The pyramid of a pair: levels from four times the coarse scale (while at
// least 64 px wide) down to `finest`, coarsest first; `top`, when given,
// is the coarse level already made.
std::vector<Level> Pyramid(const cv::Mat& lg,
                           const cv::Mat& rg,
                           int coarse,
                           int finest,
                           const Level* top = nullptr) {
  std::vector<Level> pyramid;
  for (int s = coarse * 4; s > coarse; s /= 2) {
    if (lg.cols / s >= 64) pyramid.push_back(MakeLevel(lg, rg, s));
  }
  for (int s = coarse; s >= finest; s /= 2) {
    pyramid.push_back(s == coarse && top != nullptr ? *top
                                                    : MakeLevel(lg, rg, s));
    if (s == 1) break;
  }
  return pyramid;
}

// Step 4 of the fit: from `start`, every level of the pyramid at once (the
// coarser levels, down to about 80 px wide, carry the table's smooth
// shading), then the plane's covariance, its halves' spread and its
// uncertainty at the centre into *fit.
void FinishFit(const std::vector<Level>& pyramid,
               const DisparityPlane& start,
               cv::Size size,
               DisparityPlaneFit* fit,
               bool uncertainty = true) {
  std::vector<const Level*> all;
  all.reserve(pyramid.size());
  for (const Level& lv : pyramid) all.push_back(&lv);
  const Alignment best = Align(all, start, 20);
  const DisparityPlane full = best.plane;
  fit->plane = full;
  fit->support = best.support;
  fit->residual_sigma = best.sigma;
  if (!uncertainty) return;
  fit->covariance = ClusterCovariance(all, full, size);
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  const cv::Vec3d at(cx, cy, 1);
  fit->centre_disparity_px = full.At(cx, cy);
  // The halves: the same fit over the left and over the right half.
  const int mid = size.width / 2;
  const Alignment a = Align(all, full, 3, 0, mid);
  const Alignment b = Align(all, full, 3, mid, size.width);
  fit->halves_spread_px = std::abs(a.plane.At(cx, cy) - b.plane.At(cx, cy));
  // The uncertainty at the centre: the random part (the cluster-robust
  // covariance), the halves' disagreement (two fits of half the pixels:
  // the whole one's standard deviation is about half their difference)
  // and the floor of kSystematicPx.
  const double random = std::max(0.0, at.dot(fit->covariance * at));
  fit->centre_sd_px =
      std::sqrt(random + std::pow(fit->halves_spread_px / 2, 2) +
                kSystematicPx * kSystematicPx);
}

DisparityPlaneFit FitDisparityPlane(const cv::Mat& left,
                                    const cv::Mat& right,
                                    const DisparityPlaneOptions& o) {
  const PairLevels p = PreparePair(left, right, o);
  const cv::Mat &lg = p.left, &rg = p.right;
  const int coarse = p.coarse, finest = p.finest;
  // 1. The coarse level's confident matches and their planes.
  const Level top = MakeLevel(lg, rg, coarse);
  cv::Mat coarse_peak;
  const std::vector<Match> matches = CoarseMatches(top, o, &coarse_peak);
  DisparityPlaneFit fit;
  fit.coarse_matches = static_cast<int>(matches.size());
  // Candidates at the matches' precision and at three times it: the tight
  // band keeps a plane tilted about the objects from gathering the
  // matches fattened around their outlines (a plain table has no others),
  // the loose one holds a table whose matches are blurred by texture
  // nearby; the comparison below decides between them.
  auto candidates = RansacPlanes(matches, o, o.candidates);
  DisparityPlaneOptions loose = o;
  loose.ransac_inlier_px = 3 * o.ransac_inlier_px;
  for (const auto& c : RansacPlanes(matches, loose, o.candidates)) {
    candidates.push_back(c);
  }
  // And the plane with the most matches and the fewest behind it, at the
  // matches' precision and at half of it: the outlines' matches fattened
  // onto the table lie a few tenths of a coarse pixel in front of it, and
  // a band that holds them tilts the plane towards them (a rendered plain
  // table at 18 degrees, its objects spread: 2.5 degrees off at 0.35 px,
  // 0.1 with the half band; at 15 degrees, objects on one side: 1.0 and
  // 0.13).
  DisparityPlaneOptions behind_free = o;
  for (const double band : {o.ransac_inlier_px, o.ransac_inlier_px / 2}) {
    behind_free.ransac_inlier_px = band;
    for (const auto& c : RansacPlanes(matches, behind_free, 1, true)) {
      candidates.push_back(c);
    }
  }
  if (candidates.empty()) {
    throw NotConverged("no plane: " + std::to_string(matches.size()) +
                       " confident matches at the coarse level, and no 30 "
                       "of them on one plane");
  }
  // 2. Each refined by direct alignment at the coarse level. The table is
  // the plane with (almost) nothing behind it: objects stand on it, so a
  // plane through their tops has the table's own matches (its stains, the
  // objects' contact lines) behind it. The planes with at most max_behind
  // of the matches more than 2 px behind (or, when none has, the one with
  // the fewest) are the table's candidates, ordered by the median
  // difference (the robust sigma: a plane that holds more of the pixels
  // has more of them at the noise level).
  struct Candidate {
    Alignment coarse;
    double behind = 0;
    int inliers = 0;
  };
  std::vector<Candidate> scored;
  for (const auto& [plane, inliers] : candidates) {
    Candidate c;
    c.coarse = Align({&top}, ToFull(plane, coarse), 10);
    const DisparityPlane at_top = ToLevel(c.coarse.plane, coarse);
    int behind_count = 0;
    for (const Match& m : matches) {
      behind_count += m.d < at_top.At(m.x, m.y) - 2 * o.ransac_inlier_px;
    }
    c.behind = std::max(o.max_behind, behind_count / double(matches.size()));
    c.inliers = inliers;
    scored.push_back(c);
  }
  std::stable_sort(
      scored.begin(), scored.end(), [](const Candidate& p, const Candidate& q) {
        return p.behind < q.behind ||
               (p.behind == q.behind && p.coarse.sigma < q.coarse.sigma);
      });
  // The distinct ones of the first tier whose sigmas agree with the best
  // (kSameSigma), at most kRefined: on a plain table the coarse level
  // cannot tell them apart (nearly every pixel is plain table, noise for
  // any plane).
  const double w = left.cols, h = left.rows;
  auto same = [&](const DisparityPlane& p, const DisparityPlane& q) {
    for (const double x : {0.0, w - 1}) {
      for (const double y : {0.0, h - 1}) {
        if (std::abs(p.At(x, y) - q.At(x, y)) > kSamePlanePx) return false;
      }
    }
    return true;
  };
  // Whether one of the first `n` of `planes` is the same plane as q.
  auto seen = [&](const std::vector<DisparityPlane>& planes,
                  std::size_t n,
                  const DisparityPlane& q) {
    for (std::size_t j = 0; j < n; ++j) {
      if (same(planes[j], q)) return true;
    }
    return false;
  };
  std::vector<const Candidate*> tier;
  std::vector<DisparityPlane> tier_planes;
  for (const Candidate& c : scored) {
    if (c.behind != scored.front().behind || tier.size() == kRefined ||
        c.coarse.sigma > (1 + kSameSigma) * scored.front().coarse.sigma) {
      break;
    }
    if (!seen(tier_planes, tier_planes.size(), c.coarse.plane)) {
      tier.push_back(&c);
      tier_planes.push_back(c.coarse.plane);
    }
  }
  // 3. Coarse to fine, each of them: the finer levels carry the table's
  // stains, the shadows' edges and the objects' contact lines, the only
  // pixels where a plain table's planes differ. The one with the smallest
  // difference at its structure wins (StructureCost).
  std::vector<Level> pyramid = Pyramid(lg, rg, coarse, finest, &top);
  std::size_t first_fine = 0;  // the first level finer than the coarse one
  while (pyramid[first_fine].scale >= coarse) ++first_fine;
  // The candidates are compared at the last level but one (a quarter of
  // the pixels of the finest, and the same choice on the stages above),
  // the winner alone refined further.
  const std::size_t compare_at =
      pyramid.size() - (pyramid.size() - first_fine >= 2 ? 2 : 1);
  // One level after the other, levels [begin, end) of the pyramid; the
  // robust sigma of the last one into *sigma.
  auto coarse_to_fine =
      [&](DisparityPlane p, std::size_t begin, std::size_t end, double* sigma) {
        for (std::size_t k = begin; k < end; ++k) {
          // Each finer level starts within a fraction of its pixel: few steps.
          const Alignment a = Align({&pyramid[k]}, p, 15);
          p = a.plane;
          *sigma = a.sigma;
        }
        return p;
      };
  std::vector<DisparityPlane> refined;
  double noise = HUGE_VAL;
  for (const Candidate* c : tier) {
    double sigma = c->coarse.sigma;
    refined.push_back(
        coarse_to_fine(c->coarse.plane, first_fine, compare_at + 1, &sigma));
    noise = std::min(noise, sigma);
  }
  std::size_t winner = 0;
  if (refined.size() > 1) {
    const Level& lv = pyramid[compare_at];
    const std::vector<int> pixels = StructurePixels(lv);
    double best_cost = HUGE_VAL;
    for (std::size_t k = 0; k < refined.size(); ++k) {
      // Refined into one plane: the first (the better coarse sigma) stands.
      if (seen(refined, k, refined[k])) continue;
      const double cost = StructureCost(
          lv, pixels, ToLevel(refined[k], lv.scale), kTukey * noise);
      if (k == 0) {
        best_cost = cost;
      } else if (cost < (1 - kClearlyBetter) * best_cost) {
        best_cost = cost;
        winner = k;
      }
    }
  }
  // 3b. Nothing is seen through a table. At the coarse level a plane
  // through the tops of low objects lies within a pixel or two of the
  // table there and leaves few matches behind it; at the finer level the
  // objects' contact lines (where a side meets the table: no disparity
  // step, so no fattening) stand clearly behind such a plane. Of the
  // planes near the winner, the one with the fewest of that level's
  // confident matches behind it (BackMost) replaces it when it has
  // significantly fewer behind it (kSignificant). Rendered plain tables
  // (scripts/eval_plain_tables.sh, 69 stages of seeds 1-26 at tilts of
  // 10-20 degrees): the plane within 0.3 degrees and 1 mm on 56, 53
  // without; a 40 mm baseline at 11 degrees (seed 14): 4.5 -> 0.2 degrees
  // off. The 18 real tables: distances within 0.2 mm but the laptop's,
  // 4.4 mm nearer the others (the spread over the 18: 4.5 -> 1.0 mm).
  DisparityPlane chosen = refined[winner];
  const int sf = std::max(finest, coarse / 2);
  const Level* fine = nullptr;
  for (const Level& lv : pyramid) {
    if (lv.scale == sf) fine = &lv;
  }
  // Only at a level finer than the coarse one (an image under about
  // 480 px wide has none).
  if (fine != nullptr && sf < coarse) {
    const double band = o.ransac_inlier_px;
    const std::vector<Match> near =
        MatchesNear(*fine, top, coarse_peak, matches, chosen, o);
    if (near.size() >= kMinFineMatches) {
      const DisparityPlane at = ToLevel(chosen, sf);
      const DisparityPlane back =
          BackMost(near, at, kBehindReach / 2.0, fine->left.size(), band, o);
      if (SignificantlyFewer(Behind(near, back, band),
                             Behind(near, at, band))) {
        chosen = ToFull(back, sf);
      }
    }
  }
  // A replaced plane goes on from the level after the comparison, as the
  // winner does. Aligned again at the comparison level first, it gained
  // one rendered stage of 69 (57 within 0.3 degrees and 1 mm) but moved
  // the real open laptop's table 2.1 mm nearer (the 18 real tables'
  // spread 1.0 -> 2.2 mm): that level pulls it back towards the tops.
  double sigma = 0;
  const DisparityPlane start =
      coarse_to_fine(chosen, compare_at + 1, pyramid.size(), &sigma);
  // 4. Every level at once, and the plane's uncertainty.
  FinishFit(pyramid, start, left.size(), &fit);
  {
    const DisparityPlane at_coarse = ToLevel(fit.plane, coarse);
    fit.coarse_inliers = 0;
    for (const Match& m : matches) {
      fit.coarse_inliers +=
          std::abs(at_coarse.At(m.x, m.y) - m.d) < o.ransac_inlier_px;
    }
  }
  return fit;
}

DisparityPlaneFit RefineDisparityPlane(const cv::Mat& left,
                                       const cv::Mat& right,
                                       const DisparityPlane& start,
                                       const DisparityPlaneOptions& o,
                                       bool uncertainty) {
  const PairLevels p = PreparePair(left, right, o);
  const cv::Mat &lg = p.left, &rg = p.right;
  const int coarse = p.coarse, finest = p.finest;
  DisparityPlaneFit fit;
  FinishFit(
      Pyramid(lg, rg, coarse, finest), start, left.size(), &fit, uncertainty);
  if (!(fit.support > 0)) {
    throw NotConverged("the plane aligns with no pixel of the pair");
  }
  return fit;
}

cv::Mat WarpByPlane(const cv::Mat& right,
                    const DisparityPlane& plane,
                    const cv::Scalar& border) {
  cv::Mat map_x(right.size(), CV_32F), map_y(right.size(), CV_32F);
  for (int y = 0; y < right.rows; ++y) {
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    for (int x = 0; x < right.cols; ++x) {
      mx[x] = static_cast<float>(x - plane.At(x, y));
      my[x] = static_cast<float>(y);
    }
  }
  cv::Mat out;
  cv::remap(
      right, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, border);
  return out;
}

}  // namespace stereocell::stereo
