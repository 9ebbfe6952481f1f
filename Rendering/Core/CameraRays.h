// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file CameraRays.h
 * @brief The rays of an image: one per pixel centre, from the near to the
 * far plane, in the volume's index space with t in world units; the pixels
 * a box of the volume can cover; and the image tiles.
 *
 * Every process of a distributed frame builds its rays here from the same
 * matrices, so that they are bit-identical on every rank: a package sampled
 * on one process and composited on another belongs to the same ray.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_CameraRays_h
#define apv_CameraRays_h

#include "Sample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace apv
{

/// A row-major 4 x 4 homogeneous matrix.
using Matrix4 = std::array<double, 16>;

/// Applies `m` to (x, y, z, 1) and divides by w. Returns false when w is not
/// positive (a point behind the eye).
inline bool ProjectPoint(const Matrix4& m, double x, double y, double z, std::array<double, 3>& out)
{
  double r[4];
  for (int i = 0; i < 4; ++i)
  {
    r[i] = m[4 * i] * x + m[4 * i + 1] * y + m[4 * i + 2] * z + m[4 * i + 3];
  }
  if (!(r[3] > 0.0))
  {
    return false;
  }
  out = { r[0] / r[3], r[1] / r[3], r[2] / r[3] };
  return true;
}

/// The longest chord of the index box [0, cells] in world space under the
/// affine `indexToWorld`: the longest of its four main diagonals (every
/// point-to-point distance of a parallelepiped is at most one of them). The
/// table's depths are normalised by it, so a rotation of the volume leaves
/// the table as it is (the world box of the rotated corners would not:
/// found by the invariance test, 3.5e-5 of colour from a 30 degree turn).
inline double BoxDiameter(const Matrix4& indexToWorld, const std::array<int, 3>& cells)
{
  double longest = 0.0;
  for (int signs = 0; signs < 4; ++signs)
  {
    const double d[3] = { double(cells[0]), (signs & 1) ? -double(cells[1]) : double(cells[1]),
      (signs & 2) ? -double(cells[2]) : double(cells[2]) };
    double squared = 0.0;
    for (int r = 0; r < 3; ++r)
    {
      const double w = indexToWorld[4 * r] * d[0] + indexToWorld[4 * r + 1] * d[1] +
        indexToWorld[4 * r + 2] * d[2];
      squared += w * w;
    }
    longest = std::max(longest, std::sqrt(squared));
  }
  return longest;
}

/// A rectangle of pixels [X0, X1) x [Y0, Y1).
struct PixelRect
{
  int X0 = 0, Y0 = 0, X1 = 0, Y1 = 0;
  bool Empty() const { return !(this->X0 < this->X1 && this->Y0 < this->Y1); }
};

/// Where an index-space box lands in the image.
struct Footprint
{
  /// The pixels it can cover: its projected corners' box, one pixel wider
  /// on every side, or the whole image when a corner is behind the eye.
  PixelRect Pixels;
  /// Whether every corner is in front of the eye.
  bool AllInFront = false;
  /// The smallest NDC depth of its corners (meaningful when AllInFront).
  double NearestZ = 1.0;
};

/**
 * @class CameraRays
 * @brief The per-pixel rays of one view.
 */
class CameraRays
{
public:
  /// `ndcToWorld` inverts the camera's composite projection, `ndcToIndex`
  /// maps NDC to the continuous index space of the volume (the whole
  /// volume's, in a distributed frame), `indexToNDC` is its inverse.
  CameraRays(const Matrix4& ndcToWorld, const Matrix4& ndcToIndex, const Matrix4& indexToNDC,
    int width, int height)
    : ToWorld(ndcToWorld)
    , ToIndex(ndcToIndex)
    , FromIndex(indexToNDC)
    , Width(width)
    , Height(height)
  {
  }

  int GetWidth() const { return this->Width; }
  int GetHeight() const { return this->Height; }

  /// The ray of pixel (x, y) through its centre: origin on the near plane,
  /// direction the index displacement per world unit, and `length` the
  /// world distance to the far plane. False when the pixel has no ray (a
  /// plane behind the eye, or a degenerate projection).
  bool Ray(int x, int y, IndexRay& ray, double& length) const
  {
    const double ndcX = 2.0 * (x + 0.5) / this->Width - 1.0;
    const double ndcY = 2.0 * (y + 0.5) / this->Height - 1.0;
    std::array<double, 3> nearWorld, farWorld, nearIndex, farIndex;
    if (!ProjectPoint(this->ToWorld, ndcX, ndcY, -1.0, nearWorld) ||
      !ProjectPoint(this->ToWorld, ndcX, ndcY, 1.0, farWorld) ||
      !ProjectPoint(this->ToIndex, ndcX, ndcY, -1.0, nearIndex) ||
      !ProjectPoint(this->ToIndex, ndcX, ndcY, 1.0, farIndex))
    {
      return false;
    }
    length = std::sqrt((farWorld[0] - nearWorld[0]) * (farWorld[0] - nearWorld[0]) +
      (farWorld[1] - nearWorld[1]) * (farWorld[1] - nearWorld[1]) +
      (farWorld[2] - nearWorld[2]) * (farWorld[2] - nearWorld[2]));
    if (!(length > 0.0) || !std::isfinite(length))
    {
      return false;
    }
    for (int a = 0; a < 3; ++a)
    {
      ray.origin[a] = nearIndex[a];
      ray.direction[a] = (farIndex[a] - nearIndex[a]) / length;
    }
    return true;
  }

  /// The world distance along pixel (x, y)'s ray (as Ray gives it) from
  /// its origin on the near plane to NDC depth `ndcZ` in [-1, 1]: where an
  /// opaque surface that the depth buffer holds stops the ray. False when
  /// the point has no such distance (behind the eye, degenerate).
  bool DistanceToDepth(int x, int y, double ndcZ, double& distance) const
  {
    const double ndcX = 2.0 * (x + 0.5) / this->Width - 1.0;
    const double ndcY = 2.0 * (y + 0.5) / this->Height - 1.0;
    std::array<double, 3> nearWorld, atWorld;
    if (!ProjectPoint(this->ToWorld, ndcX, ndcY, -1.0, nearWorld) ||
      !ProjectPoint(this->ToWorld, ndcX, ndcY, ndcZ, atWorld))
    {
      return false;
    }
    distance = std::sqrt((atWorld[0] - nearWorld[0]) * (atWorld[0] - nearWorld[0]) +
      (atWorld[1] - nearWorld[1]) * (atWorld[1] - nearWorld[1]) +
      (atWorld[2] - nearWorld[2]) * (atWorld[2] - nearWorld[2]));
    return std::isfinite(distance);
  }

  /// How far pixel (x, y)'s ray may run from its origin on the near plane
  /// (in Ray's length units) before the opaque surface that the depth
  /// buffer holds there, at window depth `depth` in [0, 1], stops it:
  /// +infinity where the buffer holds no surface (depth 1, the far plane)
  /// or the point has no distance.
  double StopDistance(int x, int y, float depth) const
  {
    double distance;
    return depth < 1.0f && this->DistanceToDepth(x, y, 2.0 * depth - 1.0, distance)
      ? distance
      : std::numeric_limits<double>::infinity();
  }

  /// The footprint of the index-space box [lo, hi].
  Footprint Cover(const std::array<double, 3>& lo, const std::array<double, 3>& hi) const
  {
    Footprint f;
    double minimum[2] = { std::numeric_limits<double>::max(), std::numeric_limits<double>::max() };
    double maximum[2] = { -std::numeric_limits<double>::max(),
      -std::numeric_limits<double>::max() };
    f.AllInFront = true;
    for (int c = 0; c < 8 && f.AllInFront; ++c)
    {
      std::array<double, 3> p = { 0.0, 0.0, 0.0 };
      f.AllInFront = ProjectPoint(this->FromIndex, (c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1],
        (c & 4) ? hi[2] : lo[2], p);
      if (f.AllInFront)
      {
        for (int a = 0; a < 2; ++a)
        {
          minimum[a] = std::min(minimum[a], p[a]);
          maximum[a] = std::max(maximum[a], p[a]);
        }
        f.NearestZ = std::min(f.NearestZ, p[2]);
      }
    }
    f.Pixels = { 0, 0, this->Width, this->Height };
    if (f.AllInFront)
    {
      // Clamped in double before the conversion: a box far outside the
      // view projects beyond the range of int.
      auto clamp = [](double p, int size)
      { return static_cast<int>(std::min(double(size), std::max(0.0, p))); };
      f.Pixels.X0 = clamp(std::floor((minimum[0] + 1.0) * 0.5 * this->Width) - 1.0, this->Width);
      f.Pixels.X1 = clamp(std::ceil((maximum[0] + 1.0) * 0.5 * this->Width) + 1.0, this->Width);
      f.Pixels.Y0 = clamp(std::floor((minimum[1] + 1.0) * 0.5 * this->Height) - 1.0, this->Height);
      f.Pixels.Y1 = clamp(std::ceil((maximum[1] + 1.0) * 0.5 * this->Height) + 1.0, this->Height);
    }
    return f;
  }

private:
  Matrix4 ToWorld;
  Matrix4 ToIndex;
  Matrix4 FromIndex;
  int Width;
  int Height;
};

/**
 * @class TileGrid
 * @brief A rectangle of pixels cut into square tiles, numbered row by row.
 * Tiles are dealt to processes round robin (tile t to rank t mod K): a
 * volume's cost is concentrated where it projects, and interleaving
 * spreads each region over every process.
 */
class TileGrid
{
public:
  TileGrid(const PixelRect& area, int tileSize)
    : Area(area)
    , Size(std::max(1, tileSize))
  {
    if (!area.Empty())
    {
      this->CountX = (area.X1 - area.X0 + this->Size - 1) / this->Size;
      this->CountY = (area.Y1 - area.Y0 + this->Size - 1) / this->Size;
    }
  }

  std::size_t NumberOfTiles() const { return std::size_t(this->CountX) * this->CountY; }
  int GetCountX() const { return this->CountX; }
  const PixelRect& GetArea() const { return this->Area; }

  PixelRect Tile(std::size_t tile) const
  {
    const int tx = static_cast<int>(tile % std::size_t(this->CountX));
    const int ty = static_cast<int>(tile / std::size_t(this->CountX));
    PixelRect r;
    r.X0 = this->Area.X0 + tx * this->Size;
    r.Y0 = this->Area.Y0 + ty * this->Size;
    r.X1 = std::min(r.X0 + this->Size, this->Area.X1);
    r.Y1 = std::min(r.Y0 + this->Size, this->Area.Y1);
    return r;
  }

  /// The tile that holds pixel (x, y), which must be inside the area.
  std::size_t TileOf(int x, int y) const
  {
    return std::size_t((y - this->Area.Y0) / this->Size) * std::size_t(this->CountX) +
      std::size_t((x - this->Area.X0) / this->Size);
  }

  static int Owner(std::size_t tile, int ranks)
  {
    return static_cast<int>(tile % std::size_t(ranks));
  }

private:
  PixelRect Area;
  int Size;
  int CountX = 0;
  int CountY = 0;
};

} // namespace apv

#endif
