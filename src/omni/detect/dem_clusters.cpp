#include "omni/detect/dem_clusters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>

namespace omni {

namespace {

// Lattice points (cell corners) packed into one integer so sorting and hull stay integer-exact.
constexpr std::int64_t kPack = 1 << 20;
std::int64_t pack(std::int64_t x, std::int64_t y) { return x * kPack + y; }
std::int64_t px(std::int64_t p) { return p / kPack; }
std::int64_t py(std::int64_t p) { return p % kPack; }
std::int64_t cross(std::int64_t o, std::int64_t a, std::int64_t b) {
  return (px(a) - px(o)) * (py(b) - py(o)) - (py(a) - py(o)) * (px(b) - px(o));
}

// Andrew's monotone chain: counter-clockwise hull of sorted, unique points.
void convex_hull(const std::vector<std::int64_t>& pts, std::vector<std::int64_t>& hull) {
  hull.resize(2 * pts.size() + 1);
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
}

}  // namespace

void DemClusterOptions::check() const {
  require(gap_tolerance_cells >= 0 && gap_tolerance_cells <= 10, "gap_tolerance_cells",
          "an integer in [0, 10]");
  require(min_cells >= 1, "min_cells", "an integer >= 1");
  require(small_min_cells >= 0 && small_min_cells <= min_cells, "small_min_cells",
          "an integer in [0, min_cells]");
  require(small_min_margins >= 1 && std::isfinite(small_min_margins), "small_min_margins",
          "a number >= 1");
  require(sliver_contact_fraction >= 0 && sliver_contact_fraction <= 1, "sliver_contact_fraction",
          "a fraction in [0, 1]");
  require(split_head_prominence_m >= 0, "split_head_prominence_m", "a non-negative height (m)");
  require(person_min_height_m >= 0, "person_min_height_m", "a non-negative height (m)");
  require(person_max_height_m == 0 || person_max_height_m > person_min_height_m,
          "person_max_height_m", "0 (no bound) or a height above person_min_height_m (m)");
  require(piece_size_fraction >= 0 && piece_size_fraction <= 1, "piece_size_fraction",
          "a fraction in [0, 1]");
  require(high_piece_gap_cells >= 0 && high_piece_gap_cells <= 5, "high_piece_gap_cells",
          "an integer in [0, 5]");
  require(hidden_rise_m >= 0 && std::isfinite(hidden_rise_m), "hidden_rise_m",
          "a non-negative height (m)");
  require(low_piece_gap_cells >= 0 && low_piece_gap_cells <= 5, "low_piece_gap_cells",
          "an integer in [0, 5]");
  require(high_piece_host_fraction >= 0 && high_piece_host_fraction <= 1,
          "high_piece_host_fraction", "a fraction in [0, 1]");
  require(max_height_step_m >= 0, "max_height_step_m", "a non-negative height step (m)");
  require(split_prominence_m >= 0, "split_prominence_m", "a non-negative height (m)");
  require(split_summit_cells >= 1 && split_summit_cells <= 8, "split_summit_cells",
          "an integer in [1, 8]");
  require(split_min_cells >= 1, "split_min_cells", "an integer >= 1");
  require(plateau_drop_m >= 0 && std::isfinite(plateau_drop_m), "plateau_drop_m",
          "a non-negative height (m)");
  require(plateau_tolerance_m > 0 && plateau_tolerance_m <= 0.5, "plateau_tolerance_m",
          "metres in (0, 0.5]");
  require(plateau_min_cells >= 1, "plateau_min_cells", "an integer >= 1");
  require(plateau_max_piece_cells >= 0, "plateau_max_piece_cells", "an integer >= 0");
  require(min_height_m >= 0, "min_height_m", "a non-negative height (m)");
  require(footprint_inset_m >= 0 && footprint_inset_m <= 1, "footprint_inset_m",
          "metres in [0, 1]");
}

Cuboid cells_cuboid(const Dem& dem, const std::int32_t* cells, int num_cells, double height_m,
                    CuboidScratch& scratch) {
  // Only each row's outermost cells can put corners on the hull.
  scratch.row_lo.assign(dem.rows(), dem.cols());
  scratch.row_hi.assign(dem.rows(), -1);
  for (int k = 0; k < num_cells; ++k) {
    const int c = dem.col_of(cells[k]), r = dem.row_of(cells[k]);
    scratch.row_lo[r] = std::min(scratch.row_lo[r], c);
    scratch.row_hi[r] = std::max(scratch.row_hi[r], c);
  }
  std::vector<std::int64_t>& corners = scratch.corners;
  std::vector<std::int64_t>& hull = scratch.hull;
  corners.clear();
  for (int r = 0; r < dem.rows(); ++r) {
    if (scratch.row_hi[r] < 0) continue;
    const std::int64_t lo = scratch.row_lo[r], hi = scratch.row_hi[r] + 1;
    corners.push_back(pack(lo, r));
    corners.push_back(pack(lo, r + 1));
    corners.push_back(pack(hi, r));
    corners.push_back(pack(hi, r + 1));
  }
  std::sort(corners.begin(), corners.end());
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  convex_hull(corners, hull);

  // Rotating calipers: the minimum-area rectangle has a side on a hull edge.
  const std::size_t h = hull.size();
  double best_area = std::numeric_limits<double>::infinity();
  double best_ux = 1, best_uy = 0, bu0 = 0, bu1 = 0, bv0 = 0, bv1 = 0;
  for (std::size_t i = 0; i < h; ++i) {
    const std::int64_t a = hull[i], b = hull[(i + 1) % h];
    double ux = double(px(b) - px(a)), uy = double(py(b) - py(a));
    const double len = std::hypot(ux, uy);
    if (len == 0) continue;
    ux /= len;
    uy /= len;
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (std::size_t j = 0; j < h; ++j) {
      const double x = double(px(hull[j])), y = double(py(hull[j]));
      const double u = x * ux + y * uy, v = -x * uy + y * ux;
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
      v0 = std::min(v0, v);
      v1 = std::max(v1, v);
    }
    const double area = (u1 - u0) * (v1 - v0);
    if (area < best_area - 1e-9) {
      best_area = area;
      best_ux = ux;
      best_uy = uy;
      bu0 = u0, bu1 = u1, bv0 = v0, bv1 = v1;
    }
  }
  const double cs = dem.cell_size();
  const double uc = (bu0 + bu1) / 2, vc = (bv0 + bv1) / 2;
  const double cx = uc * best_ux - vc * best_uy, cy = uc * best_uy + vc * best_ux;
  double length = (bu1 - bu0) * cs, width = (bv1 - bv0) * cs;
  double yaw = std::atan2(best_uy, best_ux);
  if (width > length) {
    std::swap(length, width);
    yaw += std::numbers::pi / 2;
  }
  while (yaw > std::numbers::pi / 2 + 1e-12) yaw -= std::numbers::pi;
  while (yaw <= -std::numbers::pi / 2 + 1e-12) yaw += std::numbers::pi;

  Cuboid out;
  const Eigen::Vector2d o = dem.origin();
  const double x = o.x() + cx * cs, y = o.y() + cy * cs;
  const double ground = dem.ground().height_at(x, y);
  out.center = {x, y, ground + height_m / 2};
  out.size = {length, width, height_m};
  out.yaw = yaw;
  return out;
}

namespace {

std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// Splits one connected component (cells, n of them) at the saddles between its summits: cells are
// flooded from the highest down (union-find over the cells reached so far, within `reach`
// cells); where a cell joins parts with different summits, a part whose summit rises less than
// the prominence above the cell merges into the one with the higher summit (persistence-based
// merging, as in topological watersheds). Parts under min_cells then rejoin the neighbour they
// touch most. Writes the cells regrouped by part to s.part_cells and each part's end offset to
// part_ends.
void split_summits(const Dem& dem, const std::int32_t* cells, int n, int reach,
                   const DemClusterOptions& o, CuboidScratch& s, std::vector<int>& part_ends) {
  const int cols = dem.cols(), rows = dem.rows();
  for (int i = 0; i < n; ++i) s.local[cells[i]] = i;
  // Highest first, ties by cell index: sorted as one integer key a cell, the height's bits
  // flipped so that the integer order is the descending height order (+0 for -0, which compares
  // equal), the cell in the low half.
  std::vector<std::uint64_t>& keys = s.sort_keys;
  keys.resize(n);
  for (int i = 0; i < n; ++i) {
    const float h = dem.height(cells[i]) + 0.0f;
    std::uint32_t bits;
    std::memcpy(&bits, &h, sizeof(bits));
    const std::uint32_t ascending = bits & 0x80000000u ? ~bits : bits | 0x80000000u;
    keys[i] = std::uint64_t(~ascending) << 32 | std::uint32_t(cells[i]);
  }
  std::sort(keys.begin(), keys.end());
  s.order.resize(n);
  for (int i = 0; i < n; ++i)
    s.order[i] = s.local[static_cast<std::int32_t>(keys[i] & 0xffffffffu)];
  s.parent.assign(n, -1);
  s.size.assign(n, 0);
  s.summit.resize(n);
  // Each part keeps its k highest heights (cells arrive in descending height order); its summit is
  // the k-th, -inf while it has fewer cells.
  const int k_top = o.split_summit_cells;
  auto summit = [&](std::int32_t root) {
    return s.size[root] >= k_top ? s.summit[root][k_top - 1]
                                 : -std::numeric_limits<float>::infinity();
  };
  auto absorb = [&](std::int32_t into, std::int32_t from) {  // merges part `from` into `into`
    std::array<float, 16> merged{};
    const int na = std::min(s.size[into], k_top), nb = std::min(s.size[from], k_top);
    std::merge(s.summit[into].begin(), s.summit[into].begin() + na, s.summit[from].begin(),
               s.summit[from].begin() + nb, merged.begin(), std::greater<float>());
    std::copy(merged.begin(), merged.begin() + 8, s.summit[into].begin());
    s.parent[from] = into;
    s.size[into] += s.size[from];
  };
  const float prominence = static_cast<float>(o.split_prominence_m);
  const float head_prominence = static_cast<float>(
      o.split_head_prominence_m > 0 ? o.split_head_prominence_m : o.split_prominence_m);
  auto prominence_of = [&](float summit_m) {
    return o.in_person_band(summit_m) ? head_prominence : prominence;
  };
  std::array<std::int32_t, 128> roots{};
  std::int32_t highest = -1;  // set by neighbour_roots: the highest neighbour it met
  auto neighbour_roots = [&](int i, bool reached_only) {
    int count = 0;
    highest = -1;
    const int c = dem.col_of(cells[i]), r = dem.row_of(cells[i]);
    for (int rr = std::max(0, r - reach); rr <= std::min(rows - 1, r + reach); ++rr)
      for (int cc = std::max(0, c - reach); cc <= std::min(cols - 1, c + reach); ++cc) {
        const std::int32_t j = s.local[rr * cols + cc];
        if (j < 0 || j == i || (reached_only && s.parent[j] < 0)) continue;
        if (highest < 0 || dem.height(cells[j]) > dem.height(cells[highest])) highest = j;
        const std::int32_t root = find_root(s.parent, j);
        if (std::find(roots.begin(), roots.begin() + count, root) == roots.begin() + count &&
            count < int(roots.size()))
          roots[count++] = root;
      }
    return count;
  };
  for (const std::int32_t i : s.order) {
    const float h = dem.height(cells[i]);
    const int count = neighbour_roots(i, true);
    const std::int32_t steepest = highest;
    s.parent[i] = i;
    s.size[i] = 1;
    s.summit[i][0] = h;
    if (count == 0) continue;  // a new summit
    std::sort(roots.begin(), roots.begin() + count, [&](std::int32_t a, std::int32_t b) {
      const float sa = summit(a), sb = summit(b);
      if (sa != sb) return sa > sb;
      return s.summit[a][0] != s.summit[b][0] ? s.summit[a][0] > s.summit[b][0] : a < b;
    });
    const std::int32_t top = roots[0];
    for (int k = 1; k < count; ++k)
      if (summit(roots[k]) - h < prominence_of(summit(roots[k])))
        absorb(top, roots[k]);  // else: a summit of its own
    // The cell drains to the part of its highest reached neighbour (steepest ascent), so at a
    // saddle between two summits that stay apart each side's slope keeps to its own summit.
    absorb(find_root(s.parent, steepest), i);
  }
  // Small parts rejoin the neighbouring part they touch most, smallest first.
  std::vector<std::int32_t>& parts = s.parts;
  parts.clear();
  for (int i = 0; i < n; ++i)
    if (s.parent[i] == i) parts.push_back(i);
  if (parts.size() > 1) {
    std::sort(parts.begin(), parts.end(), [&](std::int32_t a, std::int32_t b) {
      return s.size[a] != s.size[b] ? s.size[a] < s.size[b] : a < b;
    });
    // Each part's own cells as a linked list (head per root, next per cell), so a small part's
    // contacts cost its cells only.
    s.head.assign(n, -1);
    s.next.resize(n);
    for (int i = n - 1; i >= 0; --i) {
      const std::int32_t root = find_root(s.parent, i);
      s.next[i] = s.head[root];
      s.head[root] = i;
    }
    std::vector<std::pair<std::int32_t, std::int32_t>>& touch = s.touch;  // (root, cells)
    for (const std::int32_t p : parts) {
      if (s.parent[p] != p || s.size[p] >= o.split_min_cells) continue;
      touch.clear();
      for (std::int32_t i = s.head[p]; i >= 0; i = s.next[i]) {
        const int count = neighbour_roots(i, false);
        for (int k = 0; k < count; ++k) {
          if (roots[k] == p) continue;
          auto it = std::find_if(touch.begin(), touch.end(),
                                 [&](const auto& t) { return t.first == roots[k]; });
          if (it == touch.end()) {
            touch.push_back({roots[k], 1});
          } else {
            ++it->second;
          }
        }
      }
      if (touch.empty()) continue;
      const auto best =
          std::max_element(touch.begin(), touch.end(), [](const auto& a, const auto& b) {
            return a.second != b.second ? a.second < b.second : a.first > b.first;
          });
      absorb(best->first, p);
    }
  }
  // Regroup the cells by part, parts in order of their first cell.
  s.part_cells.resize(n);
  std::vector<std::int32_t>& position = s.order;  // reused: each root's part position
  std::fill(position.begin(), position.end(), -1);
  part_ends.clear();
  for (int i = 0; i < n; ++i) {
    const std::int32_t root = find_root(s.parent, i);
    if (position[root] < 0) {
      position[root] = static_cast<std::int32_t>(part_ends.size());
      part_ends.push_back(s.size[root]);
    }
  }
  for (std::size_t k = 1; k < part_ends.size(); ++k) part_ends[k] += part_ends[k - 1];
  std::vector<int>& fill = s.part_fill;  // each part's next write position
  fill.assign(part_ends.size(), 0);
  for (std::size_t k = 1; k < part_ends.size(); ++k) fill[k] = part_ends[k - 1];
  for (int i = 0; i < n; ++i) s.part_cells[fill[position[find_root(s.parent, i)]]++] = cells[i];
  for (int i = 0; i < n; ++i) s.local[cells[i]] = -1;
}

// Splits a broad flat plateau well under the summit off one part (cells, n of them, reordered in
// place: the plateau's cells first, then each taller piece's), for the plateau split
// (DemClusterOptions::plateau_drop_m). Appends the sub-parts' ends (base + offsets, ascending) to
// ends and whether each is the plateau to is_plateau; returns false, leaving cells as they are,
// when the part holds no such plateau or no taller piece qualifies.
bool split_plateau(const Dem& dem, std::int32_t* cells, int n, int reach,
                   const DemClusterOptions& o, CuboidScratch& s, int base, std::vector<int>& ends,
                   std::vector<std::uint8_t>& is_plateau) {
  if (n < o.plateau_min_cells + o.split_min_cells) return false;
  const int k_top = std::min(o.split_summit_cells, n);
  std::vector<float>& h = s.heights;
  h.resize(n);
  for (int i = 0; i < n; ++i) h[i] = dem.height(cells[i]);
  std::sort(h.begin(), h.end());
  const float summit = h[n - k_top];
  const float drop = static_cast<float>(o.plateau_drop_m);
  const float window = static_cast<float>(2 * o.plateau_tolerance_m);
  // The candidates h[0, m) lie at least `drop` under the summit; the densest window among them.
  const int m = static_cast<int>(std::upper_bound(h.begin(), h.end(), summit - drop) - h.begin());
  int best = 0, best_lo = 0;
  for (int lo = 0, hi = 0; lo < m; ++lo) {
    while (hi < m && h[hi] <= h[lo] + window) ++hi;
    if (hi - lo > best) {
      best = hi - lo;
      best_lo = lo;
    }
  }
  if (best < o.plateau_min_cells) return false;
  const float cut = h[best_lo + best - 1];               // the plateau's top
  const float level = (h[best_lo] + cut) / 2;            // its level
  // The cells above the plateau's top, grouped into connected pieces (breadth-first, within
  // `reach` cells like the clustering); piece_of: -2 plateau, -1 not reached yet, else the piece.
  const int cols = dem.cols(), rows = dem.rows();
  s.piece_of.resize(n);
  for (int i = 0; i < n; ++i) {
    s.local[cells[i]] = i;
    s.piece_of[i] = dem.height(cells[i]) > cut ? -1 : -2;
  }
  std::vector<std::int32_t>& queue = s.queue;  // the pieces' cells (local indices), piece by piece
  queue.clear();
  std::vector<int>& piece_ends = s.part_fill;  // reused: each piece's end in queue, -end if kept
  piece_ends.clear();
  int kept = 0;
  for (int seed = 0; seed < n; ++seed) {
    if (s.piece_of[seed] != -1) continue;
    const int piece = static_cast<int>(piece_ends.size());
    const std::size_t qb = queue.size();
    queue.push_back(seed);
    s.piece_of[seed] = piece;
    for (std::size_t q = qb; q < queue.size(); ++q) {
      const int c = dem.col_of(cells[queue[q]]), r = dem.row_of(cells[queue[q]]);
      for (int rr = std::max(0, r - reach); rr <= std::min(rows - 1, r + reach); ++rr)
        for (int cc = std::max(0, c - reach); cc <= std::min(cols - 1, c + reach); ++cc) {
          const std::int32_t j = s.local[rr * cols + cc];
          if (j < 0 || s.piece_of[j] != -1) continue;
          s.piece_of[j] = piece;
          queue.push_back(j);
        }
    }
    const int size = static_cast<int>(queue.size() - qb);
    bool keep = size >= o.split_min_cells &&
                (o.plateau_max_piece_cells <= 0 || size <= o.plateau_max_piece_cells);
    if (keep) {
      h.resize(size);
      for (int k = 0; k < size; ++k) h[k] = dem.height(cells[queue[qb + k]]);
      const int kk = std::min(k_top, size) - 1;
      std::nth_element(h.begin(), h.begin() + kk, h.end(), std::greater<float>());
      const float top = h[kk];
      keep = top - level >= drop && (!o.plateau_summit_in_band || o.in_person_band(top));
    }
    kept += keep;
    piece_ends.push_back(keep ? -static_cast<int>(queue.size()) : static_cast<int>(queue.size()));
  }
  if (kept == 0) {
    for (int i = 0; i < n; ++i) s.local[cells[i]] = -1;
    return false;
  }
  // Regroup: the plateau (with the pieces too small or low to stand apart), then the kept pieces.
  std::vector<std::int32_t>& out = s.part_cells;
  out.clear();
  for (int i = 0; i < n; ++i) {
    const int p = s.piece_of[i];
    if (p == -2 || piece_ends[p] > 0) out.push_back(cells[i]);
  }
  ends.push_back(base + static_cast<int>(out.size()));
  is_plateau.push_back(1);
  for (std::size_t p = 0, qb = 0; p < piece_ends.size(); ++p) {
    const std::size_t qe = static_cast<std::size_t>(std::abs(piece_ends[p]));
    if (piece_ends[p] < 0) {
      for (std::size_t q = qb; q < qe; ++q) out.push_back(cells[queue[q]]);
      ends.push_back(base + static_cast<int>(out.size()));
      is_plateau.push_back(0);
    }
    qb = qe;
  }
  for (int i = 0; i < n; ++i) s.local[cells[i]] = -1;
  std::copy(out.begin(), out.end(), cells);
  return true;
}

// Whether a cluster of host_size cells may take in a piece above the pedestrian band.
bool can_host_high_piece(const DemClusterOptions& o, double piece_size, double host_size) {
  return o.piece_size_fraction > 0 && (piece_size <= o.piece_size_fraction * host_size ||
                                       (o.high_piece_host_fraction > 0 &&
                                        host_size >= o.high_piece_host_fraction * piece_size));
}

// Whether every cell strictly between (c0, r0) and (c1, r1), on a straight digital line, is
// unknown: no evidence of floor between two clusters.
bool unknown_between(const Dem& dem, int c0, int r0, int c1, int r1) {
  const int steps = std::max(std::abs(c1 - c0), std::abs(r1 - r0));
  for (int t = 1; t < steps; ++t) {
    const int c = c0 + static_cast<int>(std::lround(double(c1 - c0) * t / steps));
    const int r = r0 + static_cast<int>(std::lround(double(r1 - r0) * t / steps));
    if (dem.state(r * dem.cols() + c) != CellState::kUnknown) return false;
  }
  return true;
}

// The cluster (root) that accepts(root) and that the cells of cluster a (root ra) come within
// reach cells of most often (ties: the lower root), through unknown cells only when asked; -1 if
// none.
template <class Accepts>
std::int32_t nearby_cluster(const Dem& dem, DemClusters& out, int a, std::int32_t ra, int reach,
                            bool unknown_only, const Accepts& accepts) {
  CuboidScratch& s = out.scratch;
  const int cols = dem.cols(), rows = dem.rows();
  std::vector<std::pair<std::int32_t, std::int32_t>>& near = s.touch;  // root, cells that reach it
  near.clear();
  const DemCluster& ca = out.clusters[a];
  for (int i = ca.begin; i < ca.end; ++i) {
    const int cell = out.cells[i], c = dem.col_of(cell), r = dem.row_of(cell);
    std::int32_t seen[64];
    int n_seen = 0;
    for (int rr = std::max(0, r - reach); rr <= std::min(rows - 1, r + reach); ++rr)
      for (int cc = std::max(0, c - reach); cc <= std::min(cols - 1, c + reach); ++cc) {
        const std::int32_t l = out.label[rr * cols + cc];
        if (l < 0) continue;
        const std::int32_t root = find_root(s.parent, l);
        if (root == ra || !accepts(root)) continue;
        if (std::find(seen, seen + n_seen, root) != seen + n_seen || n_seen == 64) continue;
        if (unknown_only && !unknown_between(dem, c, r, cc, rr)) continue;
        seen[n_seen++] = root;
        auto it = std::find_if(near.begin(), near.end(), [&](const auto& e) { return e.first == root; });
        if (it == near.end())
          near.emplace_back(root, 1);
        else
          ++it->second;
      }
  }
  std::int32_t best = -1;
  int best_count = 0;
  for (const auto& [root, count] : near)
    if (count > best_count || (count == best_count && root < best)) best = root, best_count = count;
  return best;
}

// The cluster above the pedestrian band that the cells of cluster a (root ra, also above it)
// come nearest to within high_piece_gap_cells free or unknown cells, if it is big enough to host
// a (high_piece_host_fraction): a forklift's overhead guard and its mast, parted by the chassis
// cells the mast's crossbar hides from the cameras. -1 if none.
std::int32_t nearby_high_host(const Dem& dem, const DemClusterOptions& o, DemClusters& out, int a,
                              std::int32_t ra) {
  const std::int32_t best =
      nearby_cluster(dem, out, a, ra, o.high_piece_gap_cells + 1, false, [&](std::int32_t root) {
        return out.clusters[root].max_height_m > o.person_max_height_m;
      });
  if (best < 0) return -1;
  CuboidScratch& s = out.scratch;
  return can_host_high_piece(o, s.size[ra], s.size[best]) ? best : -1;
}

// The cluster below the pedestrian band, at least twice as big as cluster a (root ra, also below
// it) and with a top within the height step of a's, that a's cells come nearest to across at most
// low_piece_gap_cells unknown cells: the far edge of a box whose textureless top stayed unknown.
// -1 if none.
std::int32_t nearby_low_host(const Dem& dem, const DemClusterOptions& o, DemClusters& out, int a,
                             std::int32_t ra) {
  const CuboidScratch& s = out.scratch;
  return nearby_cluster(dem, out, a, ra, o.low_piece_gap_cells + 1, true, [&](std::int32_t root) {
    const float top = out.clusters[root].max_height_m;
    return top < o.person_min_height_m && s.size[root] >= 2 * s.size[ra] &&
           std::abs(top - out.clusters[ra].max_height_m) <= o.max_height_step_m;
  });
}

// Whether a cluster was clearly seen: one of its cells rose hidden_rise_m above the line of sight
// over nearer obstacle tops. One that never did is smear behind a nearer object. A cluster none
// of whose cells the occlusion check saw (no slack) has nothing to say against it.
bool seen_clearly(const Dem& dem, const DemClusterOptions& o, const DemClusters& out,
                  const DemCluster& c) {
  if (!o.drop_hidden) return true;
  const float rise = static_cast<float>(o.hidden_rise_m);
  bool any = false;
  for (int i = c.begin; i < c.end; ++i) {
    const float s = dem.occlusion_slack(out.cells[i]);
    if (s >= rise) return true;
    any = any || !std::isnan(s);
  }
  return !any;
}

// Joins the pieces of one object: a cluster most of whose cells touch one bigger cluster of
// another component is a fringe of it (a rack face's smear cut off by the height step); a cluster
// outside the pedestrian height band that touches one at least its size (piece_size_fraction) is
// a piece of it (a leg or a carried box below a person, a mast or a rack's upper shelves above).
// Smallest first, so a chain of pieces ends up in the big one. Regroups out.cells and relabels;
// cuboids are not computed yet.
void merge_pieces(const Dem& dem, const DemClusterOptions& o, DemClusters& out) {
  const int nc = static_cast<int>(out.clusters.size());
  if (nc < 2) return;
  const int cols = dem.cols(), rows = dem.rows();
  CuboidScratch& s = out.scratch;
  s.parent.resize(nc);
  for (int k = 0; k < nc; ++k) s.parent[k] = k;
  s.order.resize(nc);
  for (int k = 0; k < nc; ++k) s.order[k] = k;
  auto size_of = [&](int k) { return out.clusters[k].num_cells(); };
  std::sort(s.order.begin(), s.order.end(), [&](int a, int b) {
    return size_of(a) != size_of(b) ? size_of(a) < size_of(b) : a < b;
  });
  s.contacts.assign(nc, 0);        // a's cells touching each root of another component
  s.piece_contacts.assign(nc, 0);  // a's cells touching each root, any component
  s.size.resize(nc);
  for (int k = 0; k < nc; ++k) s.size[k] = size_of(k);
  std::vector<std::int32_t>& touched = s.parts;  // roots with contacts, for resetting
  bool merged = false;
  for (const int a : s.order) {
    const DemCluster& ca = out.clusters[a];
    const std::int32_t ra = find_root(s.parent, a);
    touched.clear();
    for (int i = ca.begin; i < ca.end; ++i) {
      const int cell = out.cells[i], c = dem.col_of(cell), r = dem.row_of(cell);
      // Each neighbouring root once per cell; `other` says whether it touches through a cluster
      // of another component (only those count for the sliver rule).
      std::array<std::pair<std::int32_t, bool>, 8> seen{};
      int n_seen = 0;
      for (int rr = std::max(0, r - 1); rr <= std::min(rows - 1, r + 1); ++rr)
        for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1); ++cc) {
          const std::int32_t l = out.label[rr * cols + cc];
          if (l < 0 || l == a) continue;  // most are a's own cells: no root to look up
          const std::int32_t root = find_root(s.parent, l);
          if (root == ra) continue;
          const bool other = s.component[l] != s.component[a];
          auto it = std::find_if(seen.begin(), seen.begin() + n_seen,
                                 [&](const auto& e) { return e.first == root; });
          if (it == seen.begin() + n_seen) {
            seen[n_seen++] = {root, other};
          } else {
            it->second = it->second || other;
          }
        }
      for (int k = 0; k < n_seen; ++k) {
        const auto [root, other] = seen[k];
        if (s.piece_contacts[root]++ == 0) touched.push_back(root);
        if (other) ++s.contacts[root];
      }
    }
    auto most_touched = [&](const std::vector<std::int32_t>& count) {
      std::int32_t best = -1;
      for (const std::int32_t t : touched)
        if (count[t] > 0 &&
            (best < 0 || count[t] > count[best] || (count[t] == count[best] && t < best)))
          best = t;
      return best;
    };
    const std::int32_t sliver_host = most_touched(s.contacts);
    const std::int32_t piece_host = most_touched(s.piece_contacts);
    const float top = out.clusters[ra].max_height_m;  // a root's top covers its pieces
    std::int32_t host = -1;
    if (o.sliver_contact_fraction > 0 && sliver_host >= 0 && s.size[sliver_host] > s.size[ra] &&
        s.contacts[sliver_host] >= o.sliver_contact_fraction * ca.num_cells()) {
      host = sliver_host;
    } else if (piece_host >= 0 && o.piece_size_fraction > 0) {
      // Below the band it joins a host that may be a person (a leg, a carried box), never a rack
      // or a mast: an obstacle at a rack's foot stays itself. Above the band it is no person, and
      // joins a host down to high_piece_host_fraction of its size (a forklift's overhead guard
      // and mast, cut by the height step from its load and chassis, are as big as they are).
      const double host_size = s.size[piece_host];
      // A plateau split off a taller part of its component stays apart from it.
      const bool split_off = s.plateau[a] && s.component[piece_host] == s.component[a];
      const bool low_piece = top < o.person_min_height_m && !split_off &&
                             o.in_person_band(out.clusters[piece_host].max_height_m) &&
                             s.size[ra] <= o.piece_size_fraction * host_size;
      const bool high_piece = o.person_max_height_m > 0 && top > o.person_max_height_m &&
                              can_host_high_piece(o, s.size[ra], host_size);
      if (low_piece || high_piece) host = piece_host;
    }
    if (host < 0 && o.high_piece_gap_cells > 0 && o.person_max_height_m > 0 &&
        top > o.person_max_height_m)
      host = nearby_high_host(dem, o, out, a, ra);
    if (host < 0 && o.low_piece_gap_cells > 0 && top < o.person_min_height_m)
      host = nearby_low_host(dem, o, out, a, ra);
    if (host >= 0) {
      s.parent[ra] = host;
      s.size[host] += s.size[ra];
      out.clusters[host].max_height_m =
          std::max(out.clusters[host].max_height_m, out.clusters[ra].max_height_m);
      merged = true;
    }
    for (const std::int32_t t : touched) s.contacts[t] = s.piece_contacts[t] = 0;
  }
  if (!merged) return;
  // Regroup the cells by root, roots in their original order.
  std::vector<std::int32_t>& cells = s.part_cells;
  cells.clear();
  std::vector<DemCluster> clusters;
  for (int root = 0; root < nc; ++root) {
    if (find_root(s.parent, root) != root) continue;
    DemCluster cl;
    cl.begin = static_cast<int>(cells.size());
    cl.max_height_m = out.clusters[root].max_height_m;
    for (int k = 0; k < nc; ++k) {
      if (find_root(s.parent, k) != root) continue;
      const DemCluster& ck = out.clusters[k];
      cells.insert(cells.end(), out.cells.begin() + ck.begin, out.cells.begin() + ck.end);
    }
    cl.end = static_cast<int>(cells.size());
    for (int i = cl.begin; i < cl.end; ++i)
      out.label[cells[i]] = static_cast<std::int32_t>(clusters.size());
    clusters.push_back(cl);
  }
  out.cells.assign(cells.begin(), cells.end());
  out.clusters = std::move(clusters);
}

// Whether a cluster smaller than min_cells (count cells, top m) rises clear of the noise: at
// least small_min_cells cells and a top small_min_margins times the largest of its cells'
// obstacle margins above the ground.
bool stands_out(const Dem& dem, const DemClusterOptions& o, const std::int32_t* cells, int count,
                float top) {
  if (o.small_min_cells <= 0 || count < o.small_min_cells) return false;
  double margin = 0;
  for (int k = 0; k < count; ++k) margin = std::max(margin, dem.obstacle_margin(cells[k]));
  return top >= o.small_min_margins * margin;
}

}  // namespace

void cluster_dem(const Dem& dem, const DemClusterOptions& options, DemClusters& out) {
  const int n = dem.num_cells(), cols = dem.cols(), rows = dem.rows();
  out.label.assign(n, -1);
  out.cells.clear();
  out.clusters.clear();
  const int reach = options.gap_tolerance_cells + 1;
  const float max_step = static_cast<float>(options.max_height_step_m);
  const bool split = options.split_prominence_m > 0;
  const bool plateau = options.plateau_drop_m > 0;
  // split_summits and split_plateau put every cell they mark back to -1: the fill is needed when
  // the grid changes.
  if ((split || plateau) && out.scratch.local.size() != static_cast<std::size_t>(n))
    out.scratch.local.assign(n, -1);
  constexpr std::int32_t kDropped = -2;
  std::vector<int>& part_ends = out.scratch.part_ends;
  out.scratch.component.clear();
  out.scratch.plateau.clear();
  std::vector<std::uint8_t>& part_plateau = out.scratch.part_plateau;
  std::vector<std::int32_t>& dropped = out.scratch.dropped;
  dropped.clear();
  std::int32_t component = -1;
  const CellState* state = dem.states().data();
  for (int seed = 0; seed < n; ++seed) {
    // Obstacle cells are a minority: memchr skips to the next one many cells at a time.
    const void* next = std::memchr(state + seed, static_cast<int>(CellState::kObstacle), n - seed);
    if (!next) break;
    seed = static_cast<int>(static_cast<const CellState*>(next) - state);
    if (out.label[seed] != -1) continue;
    ++component;
    // Breadth-first search over one connected component; out.cells doubles as the queue.
    const int begin = static_cast<int>(out.cells.size());
    out.cells.push_back(seed);
    out.label[seed] = kDropped;  // "reached"; the parts below get their labels
    for (std::size_t q = begin; q < out.cells.size(); ++q) {
      const int cell = out.cells[q];
      const int c = cell % cols, r = cell / cols;
      const int r0 = std::max(0, r - reach), r1 = std::min(rows - 1, r + reach);
      const int c0 = std::max(0, c - reach), c1 = std::min(cols - 1, c + reach);
      for (int rr = r0; rr <= r1; ++rr) {
        for (int cc = c0; cc <= c1; ++cc) {
          const int j = rr * cols + cc;
          if (out.label[j] != -1 || dem.state(j) != CellState::kObstacle) continue;
          if (max_step > 0 && std::abs(dem.height(j) - dem.height(cell)) > max_step) continue;
          // The context margin is clustered apart: it only takes in the area's fringes (slivers
          // below), so a person near the border is not joined to a rack face beyond it.
          if (dem.in_aoi(j) != dem.in_aoi(cell)) continue;
          out.label[j] = kDropped;
          out.cells.push_back(j);
        }
      }
    }
    const int size = static_cast<int>(out.cells.size()) - begin;
    if (split && size >= 2 * options.split_min_cells) {
      split_summits(dem, out.cells.data() + begin, size, reach, options, out.scratch, part_ends);
      std::copy(out.scratch.part_cells.begin(), out.scratch.part_cells.begin() + size,
                out.cells.begin() + begin);
    } else {
      part_ends.assign(1, size);
    }
    part_plateau.assign(part_ends.size(), 0);
    if (plateau) {
      std::vector<int>& ends = out.scratch.plateau_ends;
      ends.clear();
      part_plateau.clear();
      int part_begin = 0;
      for (const int part_end : part_ends) {
        if (!split_plateau(dem, out.cells.data() + begin + part_begin, part_end - part_begin, reach,
                           options, out.scratch, part_begin, ends, part_plateau)) {
          ends.push_back(part_end);
          part_plateau.push_back(0);
        }
        part_begin = part_end;
      }
      part_ends.swap(ends);
    }
    // Keep the parts that are large and high enough, compacted in place.
    int write = begin, read = begin;
    for (std::size_t p = 0; p < part_ends.size(); ++p) {
      const int part_end = part_ends[p];
      const int part_begin = read, count = begin + part_end - part_begin;
      read = begin + part_end;
      float top = 0.0f;
      for (int k = part_begin; k < read; ++k) top = std::max(top, dem.height(out.cells[k]));
      if (top < options.min_height_m || (count < options.min_cells &&
                                          !stands_out(dem, options, out.cells.data() + part_begin,
                                                      count, top))) {
        dropped.insert(dropped.end(), out.cells.begin() + part_begin, out.cells.begin() + read);
        continue;
      }
      const std::int32_t id = static_cast<std::int32_t>(out.clusters.size());
      out.scratch.component.push_back(component);
      out.scratch.plateau.push_back(part_plateau[p]);
      std::copy(out.cells.begin() + part_begin, out.cells.begin() + read,
                out.cells.begin() + write);
      DemCluster cl;
      cl.begin = write;
      cl.end = write + count;
      cl.max_height_m = top;
      for (int k = cl.begin; k < cl.end; ++k) out.label[out.cells[k]] = id;
      write = cl.end;
      out.clusters.push_back(cl);
    }
    out.cells.resize(write);
  }
  for (const std::int32_t cell : dropped) out.label[cell] = -1;
  merge_pieces(dem, options, out);

  // Cuboids; a cluster wholly in the context margin, or never clearly seen, is not reported.
  std::size_t kept = 0;
  for (std::size_t k = 0; k < out.clusters.size(); ++k) {
    DemCluster cl = out.clusters[k];
    bool in_aoi = false;
    for (int i = cl.begin; i < cl.end && !in_aoi; ++i) in_aoi = dem.in_aoi(out.cells[i]);
    const bool reported = in_aoi && seen_clearly(dem, options, out, cl);
    const std::int32_t id = reported ? static_cast<std::int32_t>(kept) : -1;
    for (int i = cl.begin; i < cl.end; ++i) out.label[out.cells[i]] = id;
    if (!reported) continue;
    cl.cuboid = cells_cuboid(dem, out.cells.data() + cl.begin, cl.num_cells(), cl.max_height_m,
                             out.scratch);
    const double min_side = dem.cell_size();
    for (int a = 0; a < 2; ++a) {
      double& side = cl.cuboid.size[a];
      side = std::max(std::min(side, min_side), side - 2 * options.footprint_inset_m);
    }
    out.clusters[kept++] = cl;
  }
  out.clusters.resize(kept);

  // Clipped clusters: a cell on the classified region's outer edge, or beside a cell across the
  // area's boundary that is an obstacle it would have joined (within the height step) but that is
  // not its own, or unknown: the object may go on where the DEM no longer clusters it with this
  // part (only observed ground there says it ends).
  for (std::size_t k = 0; k < out.clusters.size(); ++k) {
    DemCluster& cl = out.clusters[k];
    cl.clipped = false;
    for (int i = cl.begin; i < cl.end && !cl.clipped; ++i) {
      const int cell = out.cells[i];
      if (dem.at_outer_edge(cell)) {
        cl.clipped = true;
        break;
      }
      const int c = cell % cols, r = cell / cols;
      for (int rr = std::max(0, r - 1); rr <= std::min(rows - 1, r + 1) && !cl.clipped; ++rr)
        for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1) && !cl.clipped; ++cc) {
          const int j = rr * cols + cc;
          if (dem.in_aoi(j) == dem.in_aoi(cell) || !dem.classified(j)) continue;
          const CellState sj = dem.state(j);
          cl.clipped = sj == CellState::kUnknown ||
                       (sj == CellState::kObstacle && out.label[j] != static_cast<std::int32_t>(k) &&
                        (max_step <= 0 || std::abs(dem.height(j) - dem.height(cell)) <= max_step));
        }
    }
  }
}

}  // namespace omni
