#include "common/polyline_contact.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pitwall {
namespace {

using Vec = Eigen::Vector2d;

double orient(const Vec& a, const Vec& b, const Vec& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

int sign(double v) { return (v > 0) - (v < 0); }

// c, collinear with a and b, lies on [a, b].
bool within(const Vec& a, const Vec& b, const Vec& c) {
  return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= c.y() &&
         c.y() <= std::max(a.y(), b.y());
}

struct Segment {
  Vec a, b;
  SegmentRef ref;
  size_t line_size = 0;
};

// Segments i and i + 1 of one polyline share a vertex by construction.
bool neighbours(const Segment& s, const Segment& t) {
  if (s.ref.line != t.ref.line) return false;
  const size_t n = s.line_size;
  return s.ref.index == t.ref.index || (s.ref.index + 1) % n == t.ref.index || (t.ref.index + 1) % n == s.ref.index;
}

bool boxes_overlap(const Segment& s, const Segment& t) {
  return std::max(s.a.x(), s.b.x()) >= std::min(t.a.x(), t.b.x()) &&
         std::max(t.a.x(), t.b.x()) >= std::min(s.a.x(), s.b.x()) &&
         std::max(s.a.y(), s.b.y()) >= std::min(t.a.y(), t.b.y()) &&
         std::max(t.a.y(), t.b.y()) >= std::min(s.a.y(), s.b.y());
}

std::vector<Segment> segments_of(const std::vector<std::vector<Vec>>& lines) {
  std::vector<Segment> out;
  size_t total = 0;
  for (const auto& line : lines) total += line.size();
  out.reserve(total);
  for (size_t l = 0; l < lines.size(); ++l) {
    const auto& p = lines[l];
    for (size_t i = 0; i < p.size(); ++i) out.push_back({p[i], p[(i + 1) % p.size()], {l, i}, p.size()});
  }
  return out;
}

struct Entry {
  uint64_t cell = 0;
  uint32_t segment = 0;
  bool operator<(const Entry& o) const { return cell != o.cell ? cell < o.cell : segment < o.segment; }
};

// Every grid cell each segment passes through (the cells of the bounding
// boxes of its pieces no longer than a cell), sorted by cell. The cell side is
// the mean segment length, so there are at most 8 entries a segment on average.
std::vector<Entry> grid_entries(const std::vector<Segment>& segs) {
  double total = 0, x0 = HUGE_VAL, y0 = HUGE_VAL;
  for (const auto& s : segs) {
    total += (s.b - s.a).norm();
    x0 = std::min({x0, s.a.x(), s.b.x()});
    y0 = std::min({y0, s.a.y(), s.b.y()});
  }
  const double h = std::max(1e-9, total / static_cast<double>(std::max<size_t>(1, segs.size())));
  // A closed polyline of length L spans at most L / h cells a side.
  const auto cell = [&](double v, double v0) { return static_cast<uint64_t>(std::floor((v - v0) / h)); };
  std::vector<Entry> out;
  for (uint32_t k = 0; k < segs.size(); ++k) {
    const Segment& s = segs[k];
    const int pieces = std::max(1, static_cast<int>(std::ceil((s.b - s.a).norm() / h)));
    for (int q = 0; q < pieces; ++q) {
      const Vec p0 = s.a + (s.b - s.a) * (static_cast<double>(q) / pieces);
      const Vec p1 = s.a + (s.b - s.a) * (static_cast<double>(q + 1) / pieces);
      const uint64_t ix1 = cell(std::max(p0.x(), p1.x()), x0), iy1 = cell(std::max(p0.y(), p1.y()), y0);
      for (uint64_t ix = cell(std::min(p0.x(), p1.x()), x0); ix <= ix1; ++ix)
        for (uint64_t iy = cell(std::min(p0.y(), p1.y()), y0); iy <= iy1; ++iy) out.push_back({ix << 32 | iy, k});
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(),
                        [](const Entry& a, const Entry& b) { return a.cell == b.cell && a.segment == b.segment; }),
            out.end());
  return out;
}

}  // namespace

bool segments_touch(const Vec& a, const Vec& b, const Vec& c, const Vec& d) {
  const int d1 = sign(orient(c, d, a)), d2 = sign(orient(c, d, b));
  const int d3 = sign(orient(a, b, c)), d4 = sign(orient(a, b, d));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;  // a proper crossing
  return (d1 == 0 && within(c, d, a)) || (d2 == 0 && within(c, d, b)) || (d3 == 0 && within(a, b, c)) ||
         (d4 == 0 && within(a, b, d));
}

std::optional<Contact> first_contact(const std::vector<std::vector<Vec>>& lines) {
  const std::vector<Segment> segs = segments_of(lines);
  const std::vector<Entry> grid = grid_entries(segs);
  for (size_t begin = 0; begin < grid.size();) {
    size_t end = begin;
    while (end < grid.size() && grid[end].cell == grid[begin].cell) ++end;
    for (size_t j = begin; j < end; ++j)
      for (size_t k = j + 1; k < end; ++k) {
        const Segment& s = segs[grid[j].segment];
        const Segment& t = segs[grid[k].segment];
        if (boxes_overlap(s, t) && !neighbours(s, t) && segments_touch(s.a, s.b, t.a, t.b))
          return Contact{s.ref, t.ref};
      }
    begin = end;
  }
  return std::nullopt;
}

namespace {

// The pass of point i through the circle of radius r around it: the indices
// reached from i forwards (fwd) and backwards (back) while every point stays
// inside, at most n - 1 steps in all.
struct Pass {
  size_t fwd = 0, back = 0;
};

Pass pass_of(const std::vector<Vec>& p, size_t i, double r2) {
  const size_t n = p.size();
  Pass pass;
  while (pass.fwd + 1 < n && (p[(i + pass.fwd + 1) % n] - p[i]).squaredNorm() < r2) ++pass.fwd;
  while (pass.fwd + pass.back + 1 < n && (p[(i + n - pass.back - 1) % n] - p[i]).squaredNorm() < r2) ++pass.back;
  return pass;
}

// j lies on the pass of i.
bool on_pass(const Pass& pass, size_t i, size_t j, size_t n) {
  const size_t ahead = (j + n - i) % n;
  return ahead <= pass.fwd || n - ahead <= pass.back;
}

// Points by the square cell of side `radius` they lie in (counted from the
// lowest x and y of all of them), sorted by cell.
class PointGrid {
 public:
  PointGrid(const std::vector<Vec>& points, double radius) : radius_(radius) {
    for (const Vec& q : points) x0_ = std::min(x0_, q.x()), y0_ = std::min(y0_, q.y());
    entries_.reserve(points.size());
    for (uint32_t k = 0; k < points.size(); ++k) {
      const auto [cx, cy] = cell(points[k]);
      entries_.push_back({static_cast<uint64_t>(cx) << 32 | static_cast<uint64_t>(cy), k});
    }
    std::sort(entries_.begin(), entries_.end());
  }

  // Calls f(j) for every point j in the cell of q and the eight around it.
  template <class F>
  void visit_near(const Vec& q, F&& f) const {
    const auto [cx, cy] = cell(q);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        if (cx + dx < 0 || cy + dy < 0) continue;
        const uint64_t key = static_cast<uint64_t>(cx + dx) << 32 | static_cast<uint64_t>(cy + dy);
        for (auto it = std::lower_bound(entries_.begin(), entries_.end(), Entry{key, 0});
             it != entries_.end() && it->cell == key; ++it)
          f(static_cast<size_t>(it->segment));
      }
  }

 private:
  std::pair<int64_t, int64_t> cell(const Vec& q) const {
    return {static_cast<int64_t>(std::floor((q.x() - x0_) / radius_)),
            static_cast<int64_t>(std::floor((q.y() - y0_) / radius_))};
  }

  double radius_, x0_ = HUGE_VAL, y0_ = HUGE_VAL;
  std::vector<Entry> entries_;
};

}  // namespace

std::optional<ClosePair> closest_other_pass(const std::vector<Vec>& points, double radius) {
  const size_t n = points.size();
  if (n < 3 || !(radius > 0)) return std::nullopt;
  const PointGrid grid(points, radius);
  const double r2 = radius * radius;
  std::optional<ClosePair> best;
  for (size_t i = 0; i < n; ++i) {
    std::optional<Pass> pass;  // walked only when a near point is found
    grid.visit_near(points[i], [&](size_t j) {
      if (j <= i) return;
      const double d2 = (points[j] - points[i]).squaredNorm();
      if (d2 >= r2 || (best && d2 >= best->distance * best->distance)) return;
      if (!pass) pass = pass_of(points, i, r2);
      if (!on_pass(*pass, i, j, n)) best = ClosePair{i, j, std::sqrt(d2)};
    });
  }
  return best;
}

}  // namespace pitwall
