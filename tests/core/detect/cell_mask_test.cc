#include "core/detect/cell_mask.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vantage::detect {
namespace {

CellMask Rect(int w, int h, int i0, int j0, int i1, int j1) {
  CellMask m(w, h, {10, 20}, 0.5);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) m.set(i, j);
  }
  return m;
}

double RingsArea(const std::vector<geometry::Ring2>& rings) {
  double a = 0;
  for (const auto& r : rings) a += geometry::SignedArea(r);
  return a;
}

TEST(CellMask, OpeningRemovesSpecklesAndKeepsBlocks) {
  CellMask m = Rect(20, 20, 2, 2, 7, 7);  // 6 x 6 block
  m.set(15, 15);                          // speckle
  m.set(12, 3);
  m.set(13, 3);  // 2-cell seam
  const CellMask o = Open(m, 1);
  EXPECT_EQ(o.Count(), 36);
  EXPECT_FALSE(o.at(15, 15));
  EXPECT_TRUE(o.at(2, 2));
}

// 2 x 2 squares: a 2-cell-wide strip stays whole, a 1-cell line goes; the
// closing fills a one-cell gap and, at the grid's border, keeps the border
// cells (an error on the eaves where a roof's raster starts).
TEST(CellMask, EvenSquareOpeningAndClosing) {
  CellMask m = Rect(12, 12, 3, 2, 4, 9);  // 2 x 8 strip
  m.set(8, 2);
  m.set(8, 3);
  m.set(8, 4);  // 1-wide line
  const CellMask o = OpenSquare(m, 2);
  EXPECT_EQ(o.Count(), 16);
  EXPECT_FALSE(o.at(8, 3));
  EXPECT_EQ(OpenSquare(m, 1).Count(), m.Count());
  CellMask gap = Rect(12, 12, 3, 2, 4, 9);
  gap.set(4, 5, false);
  EXPECT_TRUE(CloseSquare(gap, 2).at(4, 5));
  const CellMask edge = Rect(12, 12, 0, 0, 1, 11);  // on the west border
  const CellMask c = CloseSquare(edge, 2);
  EXPECT_EQ(c.Count(), edge.Count());
  EXPECT_TRUE(c.at(0, 0));
  EXPECT_TRUE(c.at(0, 11));
  EXPECT_EQ(OpenSquare(c, 2).Count(), edge.Count());
}

TEST(CellMask, ConnectedComponentsUseEightNeighbours) {
  CellMask m(10, 10, {0, 0}, 1);
  m.set(1, 1);
  m.set(2, 2);  // diagonal: same component
  m.set(6, 6);
  const auto comps = ConnectedComponents(m);
  ASSERT_EQ(comps.size(), 2u);
  EXPECT_EQ(comps[0].Count() + comps[1].Count(), 3);
}

TEST(CellMask, OutlineAreaMatchesTheCells) {
  CellMask m = Rect(20, 20, 2, 2, 9, 9);
  for (int j = 4; j <= 6; ++j) {
    for (int i = 4; i <= 6; ++i) m.set(i, j, false);  // a hole
  }
  m.set(10, 5);  // a bump
  const auto rings = TraceOutline(m);
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_NEAR(RingsArea(rings), m.Area(), 1e-9);
  // Outer counter-clockwise, hole clockwise.
  EXPECT_TRUE((geometry::SignedArea(rings[0]) > 0) !=
              (geometry::SignedArea(rings[1]) > 0));
  EXPECT_TRUE(geometry::Contains(rings, m.Center(3, 3)));
  EXPECT_FALSE(geometry::Contains(rings, m.Center(5, 5)));
  EXPECT_FALSE(geometry::Contains(rings, m.Center(15, 15)));
}

TEST(CellMask, DiskDilationGrowsByTheRadius) {
  CellMask m(5, 5, {0, 0}, 0.5);
  m.set(2, 2);
  const CellMask d = DilateDisk(m, 1.5);
  // Cells within 3 cells (centre to centre) of the seed: 29 of a 7 x 7 box.
  EXPECT_EQ(d.Count(), 29);
  EXPECT_GT(d.width(), m.width());
  EXPECT_TRUE(d.at(2 + 3 + 3, 2 + 3));
}

TEST(CellMask, UpsampleKeepsTheArea) {
  const CellMask m = Rect(8, 8, 1, 1, 3, 4);
  const CellMask u = Upsample(m, 2);
  EXPECT_NEAR(u.Area(), m.Area(), 1e-12);
  EXPECT_EQ(u.width(), 16);
}

}  // namespace
}  // namespace vantage::detect
