// SGM inner loops, written once over a SIMD policy S and compiled once per instruction set by
// sgm.cpp (SSE4.1 baseline, AVX2 under `#pragma GCC target` for runtime dispatch, or scalar).
// Included inside a namespace that defines S:
//   S::kBytes        bytes per vector (16 or 32), 0 for the scalar path
//   S::V             the vector type; load/store/set1_8/set1_16/zero; 8-bit min_u8, adds_u8,
//                    sub_8, add_8, cmpgt_8, blend; 16-bit add_16, min_16, max_16, cmplt_16,
//                    cmpeq_16; bitwise or_, and_, xor_; shuffle (per 128-bit lane pshufb)
//   S::widen_lo/hi   bytes [0, kBytes/2) / [kBytes/2, kBytes) zero-extended to 16 bits, in order
//   S::bcast128      a 128-bit vector in every 128-bit lane
//   S::lanes8        bytes 0, 1, ..., kBytes - 1;  S::lanes16: 16-bit 0, 1, ..., kBytes/2 - 1
//   S::hmin_u8(v)    min over the bytes
//   S::wta_reduce(vmin, vmin2, vidx, best_cost, best, near3 fn): see wta below
// Everything here sees the per-ISA S; helpers that do not depend on it live in sgm.cpp.

// Aggregates NP paths at one pixel over all D disparities: path p's new costs go to
// paths[p].out and their minimum over d to mins[p]. With SUM, also sum = sum_in (or 0) + the NE
// stored costs of this pixel's paths done earlier (done[e], d = 0) + the NP new costs.
// PAIR: path costs are below 128 (max census cost + P2 < 128), so two paths add exactly in 8 bits
// before widening to the 16-bit sum.
template <int NP, int NE, bool SUM, bool PAIR>
[[gnu::always_inline]] inline void aggregate(const PathIn* paths, const PathCost* const* done,
                                             const std::uint8_t* cost, std::uint16_t p1, int D,
                                             const std::uint16_t* sum_in, std::uint16_t* sum,
                                             std::uint16_t* mins) {
#if OMNI_SGM_KERNEL_SIMD
  {
    using V = typename S::V;
    constexpr int L = S::kBytes, H = S::kBytes / 2;
    const V vp1 = S::set1_8(p1);
    V thr[NP], pm[NP], vmin[NP];
    for (int p = 0; p < NP; ++p) {
      thr[p] = S::set1_8(std::min<int>(paths[p].prev_min + paths[p].p2, 0xFF));
      pm[p] = S::set1_8(paths[p].prev_min);
      vmin[p] = S::set1_8(0xFF);
    }
    // Unrolled: the loop's own counting and branching was ~10 % of the kernel's instructions
    // at 256 disparities.
#pragma GCC unroll 4
    for (int d = 0; d < D; d += L) {
      const V c = S::load(cost + d);
      V terms[NE + NP];  // the 8-bit path costs that make up this pixel's sum
      for (int e = 0; e < NE; ++e) terms[e] = S::load(done[e] + d);
      for (int p = 0; p < NP; ++p) {
        const PathCost* prev = paths[p].prev + d;
        const V near = S::adds_u8(S::min_u8(S::load(prev - 1), S::load(prev + 1)), vp1);
        const V m = S::min_u8(S::min_u8(S::load(prev), near), thr[p]);
        const V l = S::adds_u8(S::sub_8(m, pm[p]), c);
        S::store(paths[p].out + d, l);
        vmin[p] = S::min_u8(vmin[p], l);
        terms[NE + p] = l;
      }
      if constexpr (SUM) {
        V lo = sum_in ? S::load(sum_in + d) : S::zero();
        V hi = sum_in ? S::load(sum_in + d + H) : S::zero();
        constexpr int kStep = PAIR ? 2 : 1;
        for (int t = 0; t < NE + NP; t += kStep) {
          const V w = PAIR && t + 1 < NE + NP ? S::add_8(terms[t], terms[t + 1]) : terms[t];
          lo = S::add_16(lo, S::widen_lo(w));
          hi = S::add_16(hi, S::widen_hi(w));
        }
        S::store(sum + d, lo);
        S::store(sum + d + H, hi);
      }
    }
    for (int p = 0; p < NP; ++p) mins[p] = S::hmin_u8(vmin[p]);
  }
#else
  {
    for (int p = 0; p < NP; ++p) mins[p] = kInf;
    for (int d = 0; d < D; ++d) {
      unsigned acc = sum_in ? sum_in[d] : 0u;
      for (int e = 0; e < NE; ++e) acc += done[e][d];
      for (int p = 0; p < NP; ++p) {
        const PathCost* prev = paths[p].prev + d;
        const unsigned thr = std::min<unsigned>(paths[p].prev_min + paths[p].p2, 0xFF);
        const unsigned near = std::min(std::min(prev[-1], prev[1]) + unsigned(p1), 0xFFu);
        const unsigned m = std::min({unsigned(prev[0]), near, thr});
        const PathCost l = PathCost(std::min(m - paths[p].prev_min + cost[d], 0xFFu));
        paths[p].out[d] = l;
        mins[p] = std::min<std::uint16_t>(mins[p], l);
        acc += l;
      }
      if (SUM) sum[d] = std::uint16_t(acc);
    }
  }
#endif
}

// Hamming costs of one row: cost[x * D + d] = popcount(cl[x] ^ cr[x - first - d]), `border` where
// x < first + d (first: the row's lowest disparity, see SgmMatcher::set_row_windows).
// The right census row is given as NP nibble planes, reversed: planes[k * stride + j] = nibble k
// of cr[W - 1 - j], so the D right pixels of one left pixel are contiguous bytes and a 16-lane
// byte shuffle counts the bits of 16 disparities at once (SSE has no popcount instruction).
// DC: D known at compile time (0: the run-time D).
// With ad.cap > 0 the AD term is added: min(max(|gl[x] - gr[x - first - d]| - dead, 0) >> shift,
// cap), the right grey row reversed as the planes are (ad.right_reversed[j] = gr[W - 1 - j]).
template <int NP, int DC>
void cost_row(const std::uint32_t* cl, const std::uint8_t* planes, std::size_t stride, int W,
              int run_time_d, int first, std::uint8_t border, const AdRow& ad,
              std::uint8_t* cost) {
  const int D = DC > 0 ? DC : run_time_d;
#if OMNI_SGM_KERNEL_SIMD
  {
    using V = typename S::V;
    constexpr int L = S::kBytes;
    const V lut = S::bcast128(_mm_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4));
    const V vborder = S::set1_8(border);
    const V lane = S::lanes8();
    const __m128i low4 = _mm_set1_epi8(0x0F);
    const V vcap = S::set1_8(ad.cap), vdead = S::set1_8(ad.dead);
    for (int x = 0; x < W; ++x) {
      // Nibble k of the left census in all lanes: bytes 0-3 low nibbles, 4-7 high nibbles.
      const __m128i v = _mm_cvtsi32_si128(int(cl[x]));
      const V nib = S::bcast128(_mm_and_si128(_mm_unpacklo_epi32(v, _mm_srli_epi32(v, 4)), low4));
      V lb[NP];
      for (int k = 0; k < NP; ++k) lb[k] = S::shuffle(nib, S::set1_8((k >> 1) + 4 * (k & 1)));
      const std::uint8_t* r = planes + (W - 1 - x + first);
      std::uint8_t* out = cost + std::size_t(x) * D;
      const int xf = x - first;  // the right pixel of d = 0
      // Without the AD term the rows are null: no offset may be applied to them.
      const V gl = ad.cap > 0 ? S::set1_8(ad.left[x]) : S::zero();
      const std::uint8_t* gr = ad.cap > 0 ? ad.right_reversed + (W - 1 - x + first) : nullptr;
      for (int d = 0; d < D; d += L) {
        V c = S::shuffle(lut, S::xor_(lb[0], S::load(r + d)));
        for (int k = 1; k < NP; ++k)
          c = S::add_8(c, S::shuffle(lut, S::xor_(lb[k], S::load(r + k * stride + d))));
        if (ad.cap > 0)
          c = S::add_8(c, S::min_u8(S::shr_u8(S::subs_u8(S::absdiff_u8(gl, S::load(gr + d)), vdead),
                                              ad.shift),
                                    vcap));
        if (d + L - 1 > xf) {  // some of these disparities reach left of the right image
          const int t = std::max(xf - d, -1);
          c = S::blend(c, vborder, S::cmpgt_8(lane, S::set1_8(t)));
        }
        S::store(out + d, c);
      }
    }
  }
#else
  {
    for (int x = 0; x < W; ++x) {
      const std::uint8_t* r = planes + (W - 1 - x + first);
      std::uint8_t* out = cost + std::size_t(x) * D;
      for (int d = 0; d < D; ++d) {
        int c = 0;
        for (int k = 0; k < NP; ++k)
          c += __builtin_popcount(((cl[x] >> (4 * k)) & 15) ^ r[k * stride + d]);
        if (ad.cap > 0 && d <= x - first)
          c += std::min(std::max(std::abs(int(ad.left[x]) -
                                          int(ad.right_reversed[W - 1 - x + first + d])) -
                                     ad.dead,
                                 0) >>
                            ad.shift,
                        ad.cap);
        out[d] = d > x - first ? border : std::uint8_t(c);
      }
    }
  }
#endif
}

// Winner-take-all over one pixel's D sums: best disparity and cost, and the smallest sum beyond
// best +- 1 (when need_second); with track_right, the right image's running minima (rmin/rarg
// indexed by disparity, pointing at right pixel x - d).
[[gnu::always_inline]] inline void wta_sums(const std::uint16_t* s, int D, bool track_right,
                                            bool need_second,
                     std::int16_t* rmin, std::int16_t* rarg, int& best, unsigned& best_cost,
                     unsigned& second) {
#if OMNI_SGM_KERNEL_SIMD
  {
    // One branch-free pass: per-lane smallest and second smallest sums with the smallest's
    // disparity (first occurrence), and the right image's running minima. Sums stay below 32768,
    // so signed 16-bit compares are exact.
    using V = typename S::V;
    constexpr int H = S::kBytes / 2;  // 16-bit lanes
    V vmin = S::set1_16(0x7FFF), vmin2 = vmin, vidx = S::zero();
    V dv = S::lanes16();
    const V step = S::set1_16(H);
    if (track_right) {
#pragma GCC unroll 4
      for (int d = 0; d < D; d += H, dv = S::add_16(dv, step)) {
        const V v = S::load(s + d);
        vidx = S::blend(vidx, dv, S::cmplt_16(v, vmin));
        vmin2 = S::min_16(vmin2, S::max_16(v, vmin));
        vmin = S::min_16(v, vmin);
        // Right pixel x - d: keep the smallest sum over the left pixels that map to it.
        const V rm = S::load(rmin + d);
        const V lt = S::cmplt_16(v, rm);
        S::store(rmin + d, S::min_16(v, rm));
        S::store(rarg + d, S::blend(S::load(rarg + d), dv, lt));
      }
    } else {
      for (int d = 0; d < D; d += H, dv = S::add_16(dv, step)) {
        const V v = S::load(s + d);
        vidx = S::blend(vidx, dv, S::cmplt_16(v, vmin));
        vmin2 = S::min_16(vmin2, S::max_16(v, vmin));
        vmin = S::min_16(v, vmin);
      }
    }
    // 8 lanes, lane l: the disparities d = l (mod 8), the same for every vector width.
    __m128i m, m2, idx;
    S::to8lanes(vmin, vmin2, vidx, m, m2, idx);
    const unsigned r = unsigned(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
    alignas(16) std::int16_t ids[8];
    _mm_store_si128(reinterpret_cast<__m128i*>(ids), idx);
    best_cost = r & 0xFFFF;
    best = ids[r >> 16];
    second = 0xFFFF;
    if (need_second) {
      // The best beyond best +- 1: those three disparities sit in three different lanes;
      // a lane whose smallest is one of them offers its second smallest instead.
      const __m128i near =
          _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi16(idx, _mm_set1_epi16(short(best - 1))),
                                    _mm_cmpeq_epi16(idx, _mm_set1_epi16(short(best)))),
                       _mm_cmpeq_epi16(idx, _mm_set1_epi16(short(best + 1))));
      second = unsigned(_mm_cvtsi128_si32(_mm_minpos_epu16(_mm_blendv_epi8(m, m2, near)))) & 0xFFFF;
    }
  }
#else
  {
    // Ties broken as the SIMD kernels break them: the smallest d mod 8 (their lane), then the
    // smallest d.
    best = 0;
    best_cost = 0xFFFF;
    for (int d = 0; d < D; ++d)
      if (s[d] < best_cost || (s[d] == best_cost && (d & 7) < (best & 7)))
        best_cost = s[d], best = d;
    second = 0xFFFF;
    for (int d = 0; d < D; ++d) {
      if (need_second && (d < best - 1 || d > best + 1)) second = std::min<unsigned>(second, s[d]);
      if (track_right && std::int16_t(s[d]) < rmin[d])
        rmin[d] = std::int16_t(s[d]), rarg[d] = std::int16_t(d);
    }
  }
#endif
}

// One strip (or its bottom-up second pass): cost rows, aggregation, WTA, left-right check, with
// NV vertical/diagonal paths; PAIR: see aggregate. Sweep 1 (x ascending) runs the vertical paths
// and L-R and keeps their 8-bit costs; sweep 2 (x descending) runs R-L and adds up each pixel's
// sum over all paths while it is in L1, so no row of 16-bit sums goes through memory.
template <int NV, bool PAIR, int DC>
void run_strip_rows(const StripJob& j) {
  SgmMatcher::Workspace& ws = *j.ws;
  const SgmOptions& o = *j.options;
  // DC > 0: the search range is known at compile time (the front end's 32), so every disparity
  // loop is unrolled completely (no loop and remainder bookkeeping per pixel).
  const int W = j.W, D = DC > 0 ? DC : j.D;
  const bool down = j.down, final_pass = j.final_pass;
  const int y0 = j.y0, y1 = j.y1;
  const int first = down ? std::max(0, y0 - SgmMatcher::kStripOverlapRows)
                         : std::min(j.H, y1 + SgmMatcher::kStripOverlapRows) - 1;
  const int last = down ? y1 - 1 : y0;
  const int step = down ? 1 : -1;
  constexpr int n_vert = NV;
  // In the top-down pass the row paths (L-R, R-L) run too; the bottom-up pass has only the
  // vertical and diagonal paths.
  const bool two_pass = o.paths == 8;
  const std::uint16_t p1 = std::uint16_t(o.p1);
  const std::uint8_t border = std::uint8_t(o.max_cost());
  const bool cs9x7 = o.census == "cs9x7";
  const std::uint8_t* p2 = j.p2_lut;
  const bool subpixel = o.subpixel;
  const bool parabola = o.subpixel_fit == "parabola";
  const int uniq = o.uniqueness_percent;
  const bool need_second = uniq > 0 || j.want_confidence;
  const bool track_right = o.lr_max_diff >= 0;
  // Sub-pixel from the row paths only (L-R + R-L): on surfaces slanted across the rows (the
  // floor in the tilted channels) the top-down paths lag behind and skew the cost curve.
  const bool sub_rows = o.subpixel_costs == "rows" && !two_pass;
  ws.reset_pads();
  // Path dx of the previous pixel for the vertical paths: straight, then the two diagonals.
  static constexpr int kDx[3] = {0, -1, 1};
  const auto lr_px = [&](int x) { return ws.lr.data() + std::size_t(x) * ws.Dp + kPad; };

  int parity = 0;
  bool first_row = true;
  for (int y = first;; y += step) {
    const bool output = down ? y >= y0 : y < y1;
    // Row paths carry nothing from row to row: warm-up rows need only the vertical paths.
    const bool horizontal = down && output;
    const bool wta = output && final_pass;
    const std::uint32_t* cl = j.census_left + std::size_t(y) * W;
    const std::uint8_t* planes = j.right_planes + std::size_t(y) * 8 * j.plane_stride;
    // The row's disparity window starts at d_first; the previous row's entry d + shift is the
    // same disparity as this row's d (its pads, kInf, stand for disparities it did not search).
    const int d_first = j.first ? j.first[y] : 0;
    const int shift = j.first && !first_row ? d_first - j.first[y - step] : 0;
    const AdRow ad = ad_row(j, y);
    if (cs9x7)
      cost_row<8, DC>(cl, planes, j.plane_stride, W, D, d_first, border, ad, ws.cost.data());
    else
      cost_row<6, DC>(cl, planes, j.plane_stride, W, D, d_first, border, ad, ws.cost.data());

    const std::uint8_t* img = j.left->ptr<std::uint8_t>(y);
    const std::uint8_t* img_prev = first_row ? img : j.left->ptr<std::uint8_t>(y - step);
    const int cur = parity, prv = parity ^ 1;
    // The bottom-up pass adds its paths to the top-down pass's sums (8 paths).
    const std::uint16_t* sum_in_row =
        (two_pass && !down && output) ? j.volume + std::size_t(y) * W * D : nullptr;
    std::uint16_t* sum_out_row =
        (two_pass && down && output) ? j.volume + std::size_t(y) * W * D : nullptr;

    std::int16_t* out = j.disp16->ptr<std::int16_t>(y);
    float* fout = j.dispf->ptr<float>(y);
    float* conf = j.confidence->ptr<float>(y);
    if (wta) {
      std::fill(ws.right_min.begin(), ws.right_min.end(), std::int16_t(0x7FFF));
      std::fill(ws.right_arg.begin(), ws.right_arg.end(), std::int16_t(-1));
    }
    // Winner-take-all, uniqueness, sub-pixel, and the right image's disparities of pixel x from
    // its sums (ws.pixel_sum); rl: its R-L costs (row-path sub-pixel), else null.
    const auto wta_pixel = [&](int x, const PathCost* rl) __attribute__((always_inline)) {
      const std::uint16_t* s = ws.pixel_sum.data();
      int best = 0;
      unsigned best_cost = 0xFFFF, second = 0xFFFF;
      wta_sums(s, D, track_right, need_second, ws.right_min.data() + (W - 1 - x),
               ws.right_arg.data() + (W - 1 - x), best, best_cost, second);
      if (need_second && uniq > 0 && second * unsigned(100 - uniq) < best_cost * 100u) {
        out[x] = -16;
        conf[x] = 0;
        return;
      }
      // Sub-pixel offset in full precision (a 1/16 px grid alone is ~0.5 % of depth at
      // 14 px); the 1/16 px copy serves the speckle filter and the left-right check.
      float offset = 0;
      if (subpixel && best > 0 && best < D - 1) {
        int cm = s[best - 1], cp = s[best + 1], c0 = int(best_cost);
        if (rl) {
          const PathCost* lr = lr_px(x);
          cm = lr[best - 1] + rl[best - 1];
          c0 = lr[best] + rl[best];
          cp = lr[best + 1] + rl[best + 1];
        }
        // Equiangular (V) fit: census/SGM cost curves are closer to |d - d0| than to a
        // parabola, which pulls sub-pixel estimates towards whole pixels.
        const int denom = parabola ? cm + cp - 2 * c0 : std::max(cm, cp) - c0;
        if (denom > 0) offset = std::clamp(0.5f * float(cm - cp) / float(denom), -1.0f, 1.0f);
      }
      const float df = std::max(float(best + d_first) + offset, 0.0f);
      fout[x] = df;
      out[x] = std::int16_t(int(df * 16.0f + 0.5f));  // df >= 0: round half up
      conf[x] = !need_second ? 1.0f
                : second > 0 ? float(second - std::min(second, best_cost)) / float(second)
                             : 0.0f;
    };

    // Sweep 1, x ascending: vertical paths and L-R (costs kept in ws.vert / ws.lr). In the
    // bottom-up pass, the sums and the WTA too (in x order, as the right minima's ties need).
    PathIn in[4];
    std::uint16_t mins[4];
    std::uint16_t horiz_min = 0;
    const PathCost* row_start = ws.zeros.data() + kPad;  // the row paths start from zeros
    for (int x = 0; x < W; ++x) {
      int np = 0;
      for (int p = 0; p < n_vert; ++p) {
        const int px = x + kDx[p];
        in[np].prev = ws.vert_px(p, prv, px) + shift;
        in[np].prev_min = ws.vert_min[p][prv][std::size_t(px + 1)];
        const int pxc = std::clamp(px, 0, W - 1);
        in[np].p2 = p2[std::abs(int(img[x]) - int(img_prev[pxc]))];
        in[np].out = ws.vert_px(p, cur, x);
        ++np;
      }
      if (horizontal) {
        in[np].prev = x > 0 ? lr_px(x - 1) : row_start;
        in[np].prev_min = horiz_min;
        in[np].p2 = p2[std::abs(int(img[x]) - int(img[std::max(x - 1, 0)]))];
        in[np].out = lr_px(x);
        ++np;
      }
      const std::uint8_t* c = ws.cost.data() + std::size_t(x) * D;
      const std::uint16_t* sin = sum_in_row ? sum_in_row + std::size_t(x) * D : nullptr;
      if (horizontal)
        aggregate<NV + 1, 0, false, PAIR>(in, nullptr, c, p1, D, nullptr, nullptr, mins);
      else if (sin)
        aggregate<NV, 0, true, PAIR>(in, nullptr, c, p1, D, sin, ws.pixel_sum.data(), mins);
      else
        aggregate<NV, 0, false, PAIR>(in, nullptr, c, p1, D, nullptr, nullptr, mins);
      for (int p = 0; p < n_vert; ++p)
        ws.vert_min[p][cur][std::size_t(x + 1)] = std::uint8_t(mins[p]);
      if (horizontal) horiz_min = mins[np - 1];
      if (sin && wta) wta_pixel(x, nullptr);
    }
    // Sweep 2, x descending: R-L, and each pixel's sum over all paths, then its WTA (top-down
    // pass with 3, 4 or 5 paths) or the sums stored for the bottom-up pass (8 paths).
    if (horizontal) {
      const PathCost* done[NV + 1];
      horiz_min = 0;
      for (int x = W - 1; x >= 0; --x) {
        in[0].prev = x < W - 1 ? ws.rl_px(x + 1) : row_start;
        in[0].prev_min = horiz_min;
        in[0].p2 = p2[std::abs(int(img[x]) - int(img[std::min(x + 1, W - 1)]))];
        in[0].out = ws.rl_px(x);
        for (int p = 0; p < n_vert; ++p) done[p] = ws.vert_px(p, cur, x);
        done[n_vert] = lr_px(x);
        std::uint16_t* s = sum_out_row ? sum_out_row + std::size_t(x) * D : ws.pixel_sum.data();
        aggregate<1, NV + 1, true, PAIR>(in, done, ws.cost.data() + std::size_t(x) * D, p1, D,
                                         nullptr, s, mins);
        horiz_min = mins[0];
        if (wta) wta_pixel(x, sub_rows ? ws.rl_px(x) : nullptr);
      }
    }
    if (wta && track_right) {
      // Like OpenCV: the sub-pixel left disparity lands between two right pixels; the match
      // is inconsistent only when neither of them points back within the tolerance.
      // right_arg[W - 1 - d_first - xr]: right pixel xr's best d - d_first (or -1).
      const int tol = o.lr_max_diff;
      for (int x = 0; x < W; ++x) {
        const int d16 = out[x];
        if (d16 < 0) continue;
        const int d_lo = d16 >> 4, d_hi = (d16 + 15) >> 4;
        const int x_lo = x - d_lo, x_hi = x - d_hi;
        const auto bad = [&](int xr, int d) {
          if (xr < 0 || xr > W - 1 - d_first) return true;
          const int dr = ws.right_arg[std::size_t(W - 1 - d_first - xr)];
          return dr < 0 || std::abs(dr + d_first - d) > tol;
        };
        ++ws.candidates;
        if (bad(x_lo, d_lo) && bad(x_hi, d_hi))
          out[x] = -16;
        else
          ++ws.lr_consistent;
      }
    }
    parity ^= 1;
    first_row = false;
    if (y == last) break;
  }
}

// run_strip_rows for the options' path count (3: T-B; 4: + top-left diagonal; 5 and 8: both top
// diagonals) and whether two path costs add exactly in 8 bits.
inline void run_strip_kernel(const StripJob& j) {
  const SgmOptions& o = *j.options;
  const bool pair = o.max_cost() + o.p2 < 128;
  const int n_vert = o.paths == 3 ? 1 : o.paths == 4 ? 2 : 3;
  const auto run = [&]<bool PAIR>() {
    const bool d32 = j.D == 32;  // the front end's disparity windows
    if (n_vert == 1)
      d32 ? run_strip_rows<1, PAIR, 32>(j) : run_strip_rows<1, PAIR, 0>(j);
    else if (n_vert == 2)
      d32 ? run_strip_rows<2, PAIR, 32>(j) : run_strip_rows<2, PAIR, 0>(j);
    else
      d32 ? run_strip_rows<3, PAIR, 32>(j) : run_strip_rows<3, PAIR, 0>(j);
  };
  if (pair)
    run.template operator()<true>();
  else
    run.template operator()<false>();
}
