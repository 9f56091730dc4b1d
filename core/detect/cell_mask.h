#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/polygon.h"

namespace vantage::detect {

// A boolean raster over a plan rectangle: cell (i, j) covers
// [origin.x + i*cell, origin.x + (i+1)*cell) x [origin.y + j*cell, ...).
// Small value type; not thread safe for writes.
class CellMask {
 public:
  CellMask() = default;
  CellMask(int width, int height, Eigen::Vector2d origin, double cell)
      : w_(width),
        h_(height),
        origin_(origin),
        cell_(cell),
        bits_(static_cast<size_t>(width) * static_cast<size_t>(height), 0) {}

  int width() const { return w_; }
  int height() const { return h_; }
  double cell() const { return cell_; }
  const Eigen::Vector2d& origin() const { return origin_; }
  bool in(int i, int j) const { return i >= 0 && j >= 0 && i < w_ && j < h_; }
  bool at(int i, int j) const { return in(i, j) && bits_[Index(i, j)] != 0; }
  void set(int i, int j, bool v = true) {
    if (in(i, j)) bits_[Index(i, j)] = v ? 1 : 0;
  }
  size_t Index(int i, int j) const {
    return static_cast<size_t>(j) * static_cast<size_t>(w_) +
           static_cast<size_t>(i);
  }
  Eigen::Vector2d Center(int i, int j) const {
    return origin_ + Eigen::Vector2d((i + 0.5) * cell_, (j + 0.5) * cell_);
  }
  int Count() const;
  double Area() const { return Count() * cell_ * cell_; }

 private:
  int w_ = 0, h_ = 0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double cell_ = 1.0;
  std::vector<uint8_t> bits_;
};

// Binary morphology with a (2r+1) x (2r+1) square.
CellMask Erode(const CellMask& m, int r);
CellMask Dilate(const CellMask& m, int r);
// Dilation with a disk of `radius_m` metres (cells whose centre is within
// the radius of a set cell's centre).
CellMask DilateDisk(const CellMask& m, double radius_m);
CellMask And(const CellMask& a, const CellMask& b);
// The same region on a raster `factor` times finer.
CellMask Upsample(const CellMask& m, int factor);
// Erode then dilate: removes parts narrower than 2r+1 cells.
inline CellMask Open(const CellMask& m, int r) {
  return Dilate(Erode(m, r), r);
}
// Opening with a k x k square (k may be even): the union of the k x k
// squares that fit inside the set, so parts narrower than k cells vanish
// and parts k cells wide stay whole. k <= 1 returns `m`.
CellMask OpenSquare(const CellMask& m, int k);
// Closing with the same square: fills gaps narrower than k cells.
CellMask CloseSquare(const CellMask& m, int k);

// 8-connected components; each is returned as its own mask.
std::vector<CellMask> ConnectedComponents(const CellMask& m);

// The boundary of the set cells as rings (outer counter-clockwise, holes
// clockwise), along cell edges, collinear vertices removed.
std::vector<geometry::Ring2> TraceOutline(const CellMask& m);

// Signed area (counter-clockwise positive) and point-in-polygon (even-odd
// over all rings) for plan rings.

}  // namespace vantage::detect
