#include "core/detect/cell_mask.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace vantage::detect {

int CellMask::Count() const {
  int n = 0;
  for (const uint8_t b : bits_) n += b;
  return n;
}

CellMask Erode(const CellMask& m, int r) {
  CellMask out(m.width(), m.height(), m.origin(), m.cell());
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (!m.at(i, j)) continue;
      bool all = true;
      for (int dj = -r; dj <= r && all; ++dj) {
        for (int di = -r; di <= r && all; ++di) all = m.at(i + di, j + dj);
      }
      out.set(i, j, all);
    }
  }
  return out;
}

CellMask Dilate(const CellMask& m, int r) {
  CellMask out(m.width(), m.height(), m.origin(), m.cell());
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (!m.at(i, j)) continue;
      for (int dj = -r; dj <= r; ++dj) {
        for (int di = -r; di <= r; ++di) out.set(i + di, j + dj);
      }
    }
  }
  return out;
}

namespace {

// out(x) = all (or any) of m(x + sign * d) over d in the k x k square
// [a, a + k - 1]^2, a = -(k - 1) / 2; cells beyond the grid read as
// `outside`.
CellMask SquareReduce(const CellMask& m, int k, bool all, int sign,
                      bool outside = false) {
  const int a = -(k - 1) / 2, b = a + k - 1;
  CellMask out(m.width(), m.height(), m.origin(), m.cell());
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      bool v = all;
      for (int dj = a; dj <= b && v == all; ++dj) {
        for (int di = a; di <= b && v == all; ++di) {
          const int x = i + sign * di, y = j + sign * dj;
          v = m.in(x, y) ? m.at(x, y) : outside;
        }
      }
      if (v) out.set(i, j, true);
    }
  }
  return out;
}

}  // namespace

// Opening: the union of the squares B + x inside m (erode, then dilate
// with the reflected square). Closing: the complement of the opening of
// the complement (dilate, then erode with the reflected square).
CellMask OpenSquare(const CellMask& m, int k) {
  if (k <= 1) return m;
  return SquareReduce(SquareReduce(m, k, true, +1), k, false, -1);
}

CellMask CloseSquare(const CellMask& m, int k) {
  if (k <= 1) return m;
  // Beyond the grid counts as set in the erosion: closing must not eat the
  // border cells (an error on the eaves of a roof whose raster starts
  // there).
  return SquareReduce(SquareReduce(m, k, false, +1), k, true, -1,
                      /*outside=*/true);
}

CellMask DilateDisk(const CellMask& m, double radius_m) {
  const int r = static_cast<int>(std::ceil(radius_m / m.cell()));
  // Grow the raster so the buffer is not clipped at its border.
  CellMask out(m.width() + 2 * r, m.height() + 2 * r,
               m.origin() - Eigen::Vector2d::Constant(r * m.cell()), m.cell());
  const double r2 = (radius_m / m.cell()) * (radius_m / m.cell()) + 1e-9;
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (!m.at(i, j)) continue;
      for (int dj = -r; dj <= r; ++dj) {
        for (int di = -r; di <= r; ++di) {
          if (di * di + dj * dj <= r2) out.set(i + di + r, j + dj + r);
        }
      }
    }
  }
  return out;
}

CellMask And(const CellMask& a, const CellMask& b) {
  CellMask out(a.width(), a.height(), a.origin(), a.cell());
  for (int j = 0; j < a.height(); ++j) {
    for (int i = 0; i < a.width(); ++i) out.set(i, j, a.at(i, j) && b.at(i, j));
  }
  return out;
}

CellMask Upsample(const CellMask& m, int factor) {
  CellMask out(m.width() * factor, m.height() * factor, m.origin(),
               m.cell() / factor);
  for (int j = 0; j < out.height(); ++j) {
    for (int i = 0; i < out.width(); ++i)
      out.set(i, j, m.at(i / factor, j / factor));
  }
  return out;
}

std::vector<CellMask> ConnectedComponents(const CellMask& m) {
  std::vector<CellMask> out;
  std::vector<int> label(
      static_cast<size_t>(m.width()) * static_cast<size_t>(m.height()), -1);
  std::vector<std::pair<int, int>> stack;
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (!m.at(i, j) || label[m.Index(i, j)] >= 0) continue;
      const int id = static_cast<int>(out.size());
      out.emplace_back(m.width(), m.height(), m.origin(), m.cell());
      stack.assign(1, {i, j});
      label[m.Index(i, j)] = id;
      while (!stack.empty()) {
        const auto [ci, cj] = stack.back();
        stack.pop_back();
        out.back().set(ci, cj);
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int ni = ci + di, nj = cj + dj;
            if (m.at(ni, nj) && label[m.Index(ni, nj)] < 0) {
              label[m.Index(ni, nj)] = id;
              stack.emplace_back(ni, nj);
            }
          }
        }
      }
    }
  }
  return out;
}

std::vector<geometry::Ring2> TraceOutline(const CellMask& m) {
  // Directed boundary edges between grid corners, interior on the left.
  using Corner = std::pair<int, int>;
  std::multimap<Corner, Corner> edges;
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (!m.at(i, j)) continue;
      if (!m.at(i, j - 1))
        edges.emplace(Corner{i, j}, Corner{i + 1, j});  // bottom, +x
      if (!m.at(i + 1, j))
        edges.emplace(Corner{i + 1, j}, Corner{i + 1, j + 1});  // right, +y
      if (!m.at(i, j + 1))
        edges.emplace(Corner{i + 1, j + 1}, Corner{i, j + 1});  // top, -x
      if (!m.at(i - 1, j))
        edges.emplace(Corner{i, j + 1}, Corner{i, j});  // left, -y
    }
  }
  std::vector<geometry::Ring2> rings;
  while (!edges.empty()) {
    auto it = edges.begin();
    const Corner start = it->first;
    Corner prev = start;
    Corner cur = it->second;
    edges.erase(it);
    std::vector<Corner> corners = {start};
    while (cur != start) {
      corners.push_back(cur);
      // At a corner touched by two diagonal cells, turn left (keep the
      // interior on the left): prefer the outgoing edge that turns most to
      // the left of the incoming direction.
      auto range = edges.equal_range(cur);
      auto pick = range.first;
      if (std::distance(range.first, range.second) > 1) {
        const int dx = cur.first - prev.first, dy = cur.second - prev.second;
        for (auto e = range.first; e != range.second; ++e) {
          const int ex = e->second.first - cur.first,
                    ey = e->second.second - cur.second;
          if (dx * ey - dy * ex > 0) pick = e;  // left turn
        }
      }
      prev = cur;
      cur = pick->second;
      edges.erase(pick);
    }
    // Drop collinear corners.
    geometry::Ring2 ring;
    const size_t n = corners.size();
    for (size_t k = 0; k < n; ++k) {
      const Corner& a = corners[(k + n - 1) % n];
      const Corner& b = corners[k];
      const Corner& c = corners[(k + 1) % n];
      const int cross = (b.first - a.first) * (c.second - b.second) -
                        (b.second - a.second) * (c.first - b.first);
      if (cross != 0) {
        ring.push_back(m.origin() + Eigen::Vector2d(b.first * m.cell(),
                                                    b.second * m.cell()));
      }
    }
    if (ring.size() >= 3) rings.push_back(std::move(ring));
  }
  return rings;
}

}  // namespace vantage::detect
