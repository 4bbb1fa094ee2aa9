// The front end's case of run_strip_rows, specialised: 32 disparities a row (its disparity
// windows) with AVX2, one top-down pass (3, 4 or 5 paths). Included by sgm.cpp in the AVX2
// namespace, after sgm_kernels.inl (cost_row).
//
// One pixel's 32 path costs fill one register, so what costs is the per-pixel bookkeeping around
// the vector work (~460 instructions a pixel in run_strip_rows). Here: each path's previous
// minimum is a byte broadcast from memory or kept as a vector, each row's P2 of every path comes
// from one table pass, and the winner-take-all runs on 16-bit keys, sum << 5 | a 5-bit tie code,
// whose unsigned minimum gives the best cost and disparity at once (the right image's minima
// too). The output is run_strip_rows' bit for bit: the tie codes order equal sums the way its
// lanes do (tests compare this kernel with the SSE4.1 ones).

namespace d32 {

constexpr int D = 32;
constexpr int kDp = D + 2 * kPad;  // bytes a pixel in the workspace's path cost rows

inline __m256i load(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
inline void store(void* p, __m256i v) { _mm256_storeu_si256(static_cast<__m256i*>(p), v); }
inline __m256i bcast8(const std::uint8_t* p) { return _mm256_set1_epi8(char(*p)); }

// Minimum over the 32 bytes, in the low byte of the result (its other bytes are not used).
inline __m128i hmin8(__m256i v) {
  __m128i m = _mm_min_epu8(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  m = _mm_min_epu8(m, _mm_srli_epi16(m, 8));  // low bytes: pair minima, high bytes: 0
  return _mm_minpos_epu16(m);
}
// Minimum over the 32 16-bit lanes of lo and hi.
inline unsigned hmin16(__m256i lo, __m256i hi) {
  const __m256i m = _mm256_min_epu16(lo, hi);
  return unsigned(_mm_cvtsi128_si32(_mm_minpos_epu16(
             _mm_min_epu16(_mm256_castsi256_si128(m), _mm256_extracti128_si256(m, 1))))) &
         0xFFFF;
}

// One path's costs at one pixel (see aggregate): prev: the previous pixel's costs at d = 0 in
// memory (kInf pads around), prev_d: the same in a register, pm: their minimum in every byte.
inline __m256i path_step(const PathCost* prev, __m256i prev_d, __m256i pm, const std::uint8_t* p2,
                         __m256i cost, __m256i p1) {
  const __m256i near = _mm256_adds_epu8(_mm256_min_epu8(load(prev - 1), load(prev + 1)), p1);
  const __m256i thr = _mm256_adds_epu8(pm, bcast8(p2));  // saturates at 0xFF as aggregate's
  const __m256i m = _mm256_min_epu8(_mm256_min_epu8(prev_d, near), thr);
  return _mm256_adds_epu8(_mm256_sub_epi8(m, pm), cost);
}

// out[x] = lut[|a[x] - b[x + dx]|], b's index clamped to the row (dx: -1, 0 or 1); di: W bytes
// of scratch. The differences in SIMD, the table look-ups scalar.
inline void p2_row(const std::uint8_t* a, const std::uint8_t* b, int dx, int W,
                   const std::uint8_t* lut, std::uint8_t* di, std::uint8_t* out) {
  const int x0 = dx < 0 ? 1 : 0, x1 = dx > 0 ? W - 1 : W;
  int x = x0;
  for (; x + 32 <= x1; x += 32) {
    const __m256i va = load(a + x), vb = load(b + x + dx);
    store(di + x, _mm256_or_si256(_mm256_subs_epu8(va, vb), _mm256_subs_epu8(vb, va)));
  }
  for (; x < x1; ++x) di[x] = std::uint8_t(std::abs(int(a[x]) - int(b[x + dx])));
  if (dx < 0) di[0] = std::uint8_t(std::abs(int(a[0]) - int(b[0])));
  if (dx > 0) di[W - 1] = std::uint8_t(std::abs(int(a[W - 1]) - int(b[W - 1])));
#pragma GCC unroll 8
  for (int i = 0; i < W; ++i) out[i] = lut[di[i]];
}

// Tie codes. Left image: run_strip_rows takes, among equal sums, the smallest d mod 8 (its lane),
// then the smallest d. Right image (pixels visited with x descending, so d descending): the first
// visitor, the largest d.
constexpr std::uint16_t left_code(int d) { return std::uint16_t(((d & 7) << 2) | (d >> 3)); }
constexpr std::uint16_t right_code(int d) { return std::uint16_t(D - 1 - d); }
constexpr std::uint16_t kNoKey = 0xFFFF;  // above every key: sums < 2048 (8 paths of < 256)

struct Tables {
  alignas(32) std::uint16_t lcode[D], rcode[D];
  alignas(32) std::uint16_t near[D][D];  // near[b][d]: 0xFFFF where |d - b| <= 1
  std::uint8_t left_d[D];                // the d of a left tie code
};
constexpr Tables make_tables() {
  Tables t{};
  for (int d = 0; d < D; ++d) {
    t.lcode[d] = left_code(d);
    t.rcode[d] = right_code(d);
    t.left_d[left_code(d)] = std::uint8_t(d);
    for (int b = 0; b < D; ++b) t.near[b][d] = d >= b - 1 && d <= b + 1 ? 0xFFFF : 0;
  }
  return t;
}
constexpr Tables kTables = make_tables();

// Each pixel's winner of a row, recorded by the R-L sweep for finish_row.
struct Winners {
  std::int32_t *best, *cost, *second;  // window-relative disparity, its sum, the best beyond +- 1
  std::int32_t *cm, *c0, *cp;  // the costs for the sub-pixel fit at best - 1, best, best + 1
};
inline Winners winners(SgmMatcher::Workspace& ws, int W) {
  std::int32_t* w = ws.winners.data();
  return {w, w + W, w + 2 * W, w + 3 * W, w + 4 * W, w + 5 * W};
}

// One pixel's outputs from its winner, as run_strip_rows' wta_pixel (the same float operations in
// the same order): uniqueness test (uniq > 0), sub-pixel fit, 1/16 px and float disparities,
// confidence.
inline void finish_pixel(const Winners& w, int x, int d_first, int uniq, bool need_second,
                         bool parabola, std::int16_t* out, float* fout, float* conf) {
  const unsigned best_cost = unsigned(w.cost[x]), second = unsigned(w.second[x]);
  if (uniq > 0 && second * unsigned(100 - uniq) < best_cost * 100u) {
    out[x] = -16;
    conf[x] = 0;
    return;
  }
  const int cm = w.cm[x], c0 = w.c0[x], cp = w.cp[x];
  float offset = 0;
  const int denom = parabola ? cm + cp - 2 * c0 : std::max(cm, cp) - c0;
  if (denom > 0) offset = std::clamp(0.5f * float(cm - cp) / float(denom), -1.0f, 1.0f);
  const float df = std::max(float(w.best[x] + d_first) + offset, 0.0f);
  fout[x] = df;
  out[x] = std::int16_t(int(df * 16.0f + 0.5f));  // df >= 0: round half up
  conf[x] = !need_second ? 1.0f
            : second > 0 ? float(second - std::min(second, best_cost)) / float(second)
                         : 0.0f;
}
// finish_pixel over a row, 8 pixels at a time.
inline void finish_row(const Winners& w, int W, int d_first, int uniq, bool need_second,
                       bool parabola, std::int16_t* out, float* fout, float* conf) {
  const __m256i zero = _mm256_setzero_si256();
  const __m256 fzero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  int x = 0;
  for (; x + 8 <= W; x += 8) {
    const __m256i cost = load(w.cost + x), second = load(w.second + x);
    const __m256i cm = load(w.cm + x), c0 = load(w.c0 + x), cp = load(w.cp + x);
    // Products below 2^24: exact in 32 bits, signed.
    const __m256i rejected =
        uniq > 0 ? _mm256_cmpgt_epi32(_mm256_mullo_epi32(cost, _mm256_set1_epi32(100)),
                                      _mm256_mullo_epi32(second, _mm256_set1_epi32(100 - uniq)))
                 : zero;
    const __m256i denom = parabola
                              ? _mm256_sub_epi32(_mm256_add_epi32(cm, cp), _mm256_add_epi32(c0, c0))
                              : _mm256_sub_epi32(_mm256_max_epi32(cm, cp), c0);
    const __m256 ratio = _mm256_div_ps(
        _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_cvtepi32_ps(_mm256_sub_epi32(cm, cp))),
        _mm256_cvtepi32_ps(denom));
    const __m256 offset =
        _mm256_and_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(denom, zero)),
                      _mm256_min_ps(_mm256_max_ps(ratio, _mm256_set1_ps(-1.0f)), one));
    const __m256i d = _mm256_add_epi32(load(w.best + x), _mm256_set1_epi32(d_first));
    const __m256 df = _mm256_max_ps(_mm256_add_ps(_mm256_cvtepi32_ps(d), offset), fzero);
    __m256i d16 = _mm256_cvttps_epi32(
        _mm256_add_ps(_mm256_mul_ps(df, _mm256_set1_ps(16.0f)), _mm256_set1_ps(0.5f)));
    d16 = _mm256_blendv_epi8(d16, _mm256_set1_epi32(-16), rejected);
    __m256 c = one;
    if (need_second) {
      const __m256 s = _mm256_cvtepi32_ps(second);
      const __m256 q = _mm256_div_ps(
          _mm256_cvtepi32_ps(_mm256_sub_epi32(second, _mm256_min_epi32(second, cost))), s);
      c = _mm256_and_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(second, zero)), q);
    }
    c = _mm256_andnot_ps(_mm256_castsi256_ps(rejected), c);
    _mm256_storeu_ps(fout + x, df);  // rejected pixels too: nothing reads them (disp16 < 0)
    _mm_storeu_si128(
        reinterpret_cast<__m128i*>(out + x),
        _mm_packs_epi32(_mm256_castsi256_si128(d16), _mm256_extracti128_si256(d16, 1)));
    _mm256_storeu_ps(conf + x, c);
  }
  for (; x < W; ++x) finish_pixel(w, x, d_first, uniq, need_second, parabola, out, fout, conf);
}

template <int NV, bool PAIR>
void run_strip(const StripJob& j) {
  SgmMatcher::Workspace& ws = *j.ws;
  const SgmOptions& o = *j.options;
  const int W = j.W;
  const int y0 = j.y0, y1 = j.y1;
  const int first = std::max(0, y0 - SgmMatcher::kStripOverlapRows);
  const std::uint8_t border = std::uint8_t(o.max_cost());
  const bool cs9x7 = o.census == "cs9x7";
  const std::uint8_t* lut = j.p2_lut;
  const bool subpixel = o.subpixel;
  const bool parabola = o.subpixel_fit == "parabola";
  const int uniq = o.uniqueness_percent;
  const bool need_second = uniq > 0 || j.want_confidence;
  const bool track_right = o.lr_max_diff >= 0;
  const bool sub_rows = o.subpixel_costs == "rows";
  static constexpr int kDx[3] = {0, -1, 1};
  const __m256i p1 = _mm256_set1_epi8(char(o.p1));
  const __m256i lcode_lo = load(kTables.lcode), lcode_hi = load(kTables.lcode + 16);
  const __m256i rcode_lo = load(kTables.rcode), rcode_hi = load(kTables.rcode + 16);
  ws.reset_pads();
  // Row pointers in locals: the byte stores below may alias anything the compiler cannot see.
  const PathCost* row_start = ws.zeros.data() + kPad;
  PathCost* const lr_row = ws.lr.data() + kPad;
  PathCost* const rl_row = ws.rl.data() + kPad;
  const std::uint8_t* const cost = ws.cost.data();
  std::uint16_t* const right_key = ws.right_key.data();
  std::uint8_t* const di = ws.p2[4].data();
  std::uint8_t* p2v[NV];
  for (int p = 0; p < NV; ++p) p2v[p] = ws.p2[p].data();
  std::uint8_t* const p2h = ws.p2[NV].data();

  int parity = 0;
  for (int y = first; y < y1; ++y) {
    const bool output = y >= y0;  // else a warm-up row: the vertical paths only
    const std::uint32_t* cl = j.census_left + std::size_t(y) * W;
    const std::uint8_t* planes = j.right_planes + std::size_t(y) * 8 * j.plane_stride;
    const int d_first = j.first ? j.first[y] : 0;
    const int shift = j.first && y > first ? d_first - j.first[y - 1] : 0;
    const AdRow ad = ad_row(j, y);
    if (cs9x7)
      cost_row<8, D>(cl, planes, j.plane_stride, W, D, d_first, border, ad, ws.cost.data());
    else
      cost_row<6, D>(cl, planes, j.plane_stride, W, D, d_first, border, ad, ws.cost.data());
    const std::uint8_t* img = j.left->ptr<std::uint8_t>(y);
    const std::uint8_t* img_prev = y > first ? j.left->ptr<std::uint8_t>(y - 1) : img;
    const int cur = parity, prv = parity ^ 1;
    parity ^= 1;
    // P2 of each step into pixel x: vertical paths from (x + dx, y - 1), L-R from x - 1, R-L
    // from x + 1 (L-R's of pixel x + 1; pixel W - 1 steps from itself).
    for (int p = 0; p < NV; ++p) p2_row(img, img_prev, kDx[p], W, lut, di, p2v[p]);
    if (output) {
      p2_row(img, img, -1, W, lut, di, p2h);
      p2h[W] = lut[0];
    }

    // Sweep 1, x ascending: vertical paths and L-R (costs kept in ws.vert / ws.lr).
    const PathCost* vprev[NV];
    PathCost* vcur[NV];
    const std::uint8_t* vmin_prev[NV];
    std::uint8_t* vmin_cur[NV];
    for (int p = 0; p < NV; ++p) {
      vprev[p] = ws.vert_px(p, prv, kDx[p]) + shift;
      vcur[p] = ws.vert_px(p, cur, 0);
      vmin_prev[p] = ws.vert_min[p][prv].data() + 1 + kDx[p];
      vmin_cur[p] = ws.vert_min[p][cur].data() + 1;
    }
    __m256i lr = _mm256_setzero_si256(), lr_min = lr;
    const PathCost* lr_prev = row_start;
    for (int x = 0; x < W; ++x) {
      const std::size_t px = std::size_t(x) * kDp;
      const __m256i c = load(cost + std::size_t(x) * D);
      for (int p = 0; p < NV; ++p) {
        const PathCost* prev = vprev[p] + px;
        const __m256i l = path_step(prev, load(prev), bcast8(vmin_prev[p] + x), p2v[p] + x, c, p1);
        store(vcur[p] + px, l);
        vmin_cur[p][x] = std::uint8_t(_mm_cvtsi128_si32(hmin8(l)));
      }
      if (output) {
        lr = path_step(lr_prev, lr, lr_min, p2h + x, c, p1);
        store(lr_row + px, lr);
        lr_prev = lr_row + px;
        lr_min = _mm256_broadcastb_epi8(hmin8(lr));
      }
    }
    if (!output) continue;

    // Sweep 2, x descending: R-L, each pixel's sum over all paths and its winner.
    std::int16_t* out = j.disp16->ptr<std::int16_t>(y);
    float* fout = j.dispf->ptr<float>(y);
    float* conf = j.confidence->ptr<float>(y);
    if (track_right) std::fill(ws.right_key.begin(), ws.right_key.end(), kNoKey);
    __m256i rl = _mm256_setzero_si256(), rl_min = rl;
    const PathCost* rl_prev = row_start;
    alignas(32) std::uint16_t sums[D];
    const Winners win = winners(ws, W);
    for (int x = W - 1; x >= 0; --x) {
      const std::size_t px = std::size_t(x) * kDp;
      rl = path_step(rl_prev, rl, rl_min, p2h + x + 1, load(cost + std::size_t(x) * D), p1);
      store(rl_row + px, rl);
      rl_prev = rl_row + px;
      rl_min = _mm256_broadcastb_epi8(hmin8(rl));

      // The sum over paths, 16-bit, d in order (lo: 0-15, hi: 16-31).
      __m256i terms[NV + 2];
      for (int p = 0; p < NV; ++p) terms[p] = load(vcur[p] + px);
      terms[NV] = load(lr_row + px);
      terms[NV + 1] = rl;
      __m256i lo = _mm256_setzero_si256(), hi = lo;
      constexpr int kStep = PAIR ? 2 : 1;
      for (int t = 0; t < NV + 2; t += kStep) {
        const __m256i w =
            PAIR && t + 1 < NV + 2 ? _mm256_add_epi8(terms[t], terms[t + 1]) : terms[t];
        lo = _mm256_add_epi16(lo, _mm256_cvtepu8_epi16(_mm256_castsi256_si128(w)));
        hi = _mm256_add_epi16(hi, _mm256_cvtepu8_epi16(_mm256_extracti128_si256(w, 1)));
      }
      const __m256i key_lo = _mm256_slli_epi16(lo, 5), key_hi = _mm256_slli_epi16(hi, 5);
      if (track_right) {
        // Right pixel x - d: the smallest key over the left pixels that map to it.
        std::uint16_t* rk = right_key + (W - 1 - x);
        store(rk, _mm256_min_epu16(load(rk), _mm256_or_si256(key_lo, rcode_lo)));
        store(rk + 16, _mm256_min_epu16(load(rk + 16), _mm256_or_si256(key_hi, rcode_hi)));
      }
      const __m256i left_lo = _mm256_or_si256(key_lo, lcode_lo);
      const __m256i left_hi = _mm256_or_si256(key_hi, lcode_hi);
      const unsigned best_key = hmin16(left_lo, left_hi);
      const unsigned best_cost = best_key >> 5;
      const int best = kTables.left_d[best_key & 31];
      unsigned second = 0xFFFF;
      if (need_second) {
        // The best beyond best +- 1: those three keys masked out.
        const std::uint16_t* near = kTables.near[best];
        const unsigned second_key =
            hmin16(_mm256_or_si256(left_lo, load(near)), _mm256_or_si256(left_hi, load(near + 16)));
        second = second_key >> 5;
      }
      // The cost curve beside the winner for the sub-pixel fit (zeros: no fit), as run_strip_rows'.
      int cm = 0, c0 = 0, cp = 0;
      if (subpixel && best > 0 && best < D - 1) {
        if (sub_rows) {
          const PathCost* l = lr_row + px;
          const PathCost* r = rl_row + px;
          cm = l[best - 1] + r[best - 1];
          c0 = l[best] + r[best];
          cp = l[best + 1] + r[best + 1];
        } else {
          store(sums, lo);
          store(sums + 16, hi);
          cm = sums[best - 1];
          c0 = int(best_cost);
          cp = sums[best + 1];
        }
      }
      win.best[x] = best;
      win.cost[x] = int(best_cost);
      win.second[x] = int(second);
      win.cm[x] = cm;
      win.c0[x] = c0;
      win.cp[x] = cp;
    }
    finish_row(win, W, d_first, need_second ? uniq : 0, need_second, parabola, out, fout, conf);
    if (track_right) {
      // As run_strip_rows: consistent when either right pixel beside the sub-pixel match points
      // back within the tolerance. right_key[W - 1 - d_first - xr]: right pixel xr's best.
      const int tol = o.lr_max_diff;
      const auto bad = [&](int xr, int d) {
        if (xr < 0 || xr > W - 1 - d_first) return true;
        const unsigned key = right_key[std::size_t(W - 1 - d_first - xr)];
        return key == kNoKey || std::abs(D - 1 - int(key & 31) + d_first - d) > tol;
      };
      std::size_t candidates = 0, consistent = 0;
      int x = 0;
      {
        // 8 pixels at a time, the right keys gathered: the same test as bad() below.
        const __m256i last = _mm256_set1_epi32(W - 1 - d_first);
        const __m256i no_key = _mm256_set1_epi32(kNoKey), low5 = _mm256_set1_epi32(D - 1);
        const __m256i low16 = _mm256_set1_epi32(0xFFFF), vtol = _mm256_set1_epi32(tol);
        const __m256i base = _mm256_set1_epi32(D - 1 + d_first);  // dr + d_first = base - code
        const __m256i zero = _mm256_setzero_si256();
        const auto good = [&](__m256i xr, __m256i d) {
          const __m256i out_of_row =
              _mm256_or_si256(_mm256_cmpgt_epi32(zero, xr), _mm256_cmpgt_epi32(xr, last));
          const __m256i index = _mm256_andnot_si256(out_of_row, _mm256_sub_epi32(last, xr));
          // 32 bits at 2 * index: the key in the low half (right_key has W + D + 8 entries).
          const __m256i key = _mm256_and_si256(
              _mm256_i32gather_epi32(reinterpret_cast<const int*>(right_key), index, 2), low16);
          const __m256i diff = _mm256_abs_epi32(
              _mm256_sub_epi32(_mm256_sub_epi32(base, _mm256_and_si256(key, low5)), d));
          const __m256i rejected =
              _mm256_or_si256(_mm256_or_si256(out_of_row, _mm256_cmpeq_epi32(key, no_key)),
                              _mm256_cmpgt_epi32(diff, vtol));
          return _mm256_andnot_si256(rejected, _mm256_set1_epi32(-1));
        };
        const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        for (; x + 8 <= W; x += 8) {
          const __m128i d16_8 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(out + x));
          const __m256i d16 = _mm256_cvtepi16_epi32(d16_8);
          const __m256i valid = _mm256_cmpgt_epi32(d16, _mm256_set1_epi32(-1));
          const __m256i d_lo = _mm256_srai_epi32(d16, 4);
          const __m256i d_hi = _mm256_srai_epi32(_mm256_add_epi32(d16, _mm256_set1_epi32(15)), 4);
          const __m256i vx = _mm256_add_epi32(_mm256_set1_epi32(x), lanes);
          const __m256i ok =
              _mm256_and_si256(valid, _mm256_or_si256(good(_mm256_sub_epi32(vx, d_lo), d_lo),
                                                      good(_mm256_sub_epi32(vx, d_hi), d_hi)));
          const __m256i drop = _mm256_andnot_si256(ok, valid);
          const __m128i drop16 =
              _mm_packs_epi32(_mm256_castsi256_si128(drop), _mm256_extracti128_si256(drop, 1));
          _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x),
                           _mm_blendv_epi8(d16_8, _mm_set1_epi16(-16), drop16));
          candidates +=
              unsigned(__builtin_popcount(_mm256_movemask_ps(_mm256_castsi256_ps(valid))));
          consistent += unsigned(__builtin_popcount(_mm256_movemask_ps(_mm256_castsi256_ps(ok))));
        }
      }
      for (; x < W; ++x) {
        const int d16 = out[x];
        if (d16 < 0) continue;
        const int d_lo = d16 >> 4, d_hi = (d16 + 15) >> 4;
        ++candidates;
        if (bad(x - d_lo, d_lo) && bad(x - d_hi, d_hi))
          out[x] = -16;
        else
          ++consistent;
      }
      ws.candidates += candidates;
      ws.lr_consistent += consistent;
    }
  }
}

// run_strip for the options' vertical path count and whether two path costs add in 8 bits.
inline void run_strip_kernel(const StripJob& j) {
  const SgmOptions& o = *j.options;
  const bool pair = o.max_cost() + o.p2 < 128;
  const int n_vert = o.paths == 3 ? 1 : o.paths == 4 ? 2 : 3;
  const auto run = [&]<bool PAIR>() {
    if (n_vert == 1)
      run_strip<1, PAIR>(j);
    else if (n_vert == 2)
      run_strip<2, PAIR>(j);
    else
      run_strip<3, PAIR>(j);
  };
  if (pair)
    run.template operator()<true>();
  else
    run.template operator()<false>();
}

}  // namespace d32
