#include "ImageCompare.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

namespace apvReference
{

ErrorFigures Compare(
  const ColorImage& reference, const ColorImage& image, int dx, int dy, int margin)
{
  if (reference.Width != image.Width || reference.Height != image.Height)
  {
    throw std::invalid_argument("the images differ in size: " + std::to_string(reference.Width) +
      "x" + std::to_string(reference.Height) + " against " + std::to_string(image.Width) + "x" +
      std::to_string(image.Height));
  }
  if (std::abs(dx) > margin || std::abs(dy) > margin)
  {
    throw std::invalid_argument("the shift exceeds the margin");
  }
  ErrorFigures f;
  double sum = 0.0, squares = 0.0;
  for (int y = margin; y < reference.Height - margin; ++y)
  {
    for (int x = margin; x < reference.Width - margin; ++x)
    {
      const double* r = reference.Pixel(x, y);
      const double* p = image.Pixel(x + dx, y + dy);
      for (int c = 0; c < 3; ++c)
      {
        const double e = p[c] - r[c];
        sum += e;
        squares += e * e;
        f.Max = std::max(f.Max, std::abs(e));
      }
      f.Values += 3;
    }
  }
  if (f.Values == 0)
  {
    throw std::invalid_argument("no pixel to compare");
  }
  f.MSE = squares / static_cast<double>(f.Values);
  f.RMSE = std::sqrt(f.MSE);
  f.Mean = sum / static_cast<double>(f.Values);
  f.PSNR = f.MSE > 0.0 ? 10.0 * std::log10(1.0 / f.MSE) : std::numeric_limits<double>::infinity();
  return f;
}

ShiftSearch SearchShift(const ColorImage& reference, const ColorImage& image, int k)
{
  ShiftSearch s;
  k = std::max(0, std::min(k, (std::min(reference.Width, reference.Height) - 1) / 2));
  s.Margin = k;
  const int n = 2 * k + 1;
  std::vector<double> mse(static_cast<std::size_t>(n) * n);
  double best = std::numeric_limits<double>::infinity();
  for (int dy = -k; dy <= k; ++dy)
  {
    for (int dx = -k; dx <= k; ++dx)
    {
      const ErrorFigures f = Compare(reference, image, dx, dy, k);
      mse[static_cast<std::size_t>(dy + k) * n + (dx + k)] = f.MSE;
      const bool closer = std::abs(dx) + std::abs(dy) < std::abs(s.Dx) + std::abs(s.Dy);
      if (f.MSE < best || (f.MSE == best && closer))
      {
        best = f.MSE;
        s.Dx = dx;
        s.Dy = dy;
        s.AtBest = f;
      }
    }
  }
  s.AtZero = Compare(reference, image, 0, 0, k);
  // Vertex of the parabola through three MSE values along one axis.
  auto vertex = [&](int along, int at) -> double
  {
    auto m = [&](int d)
    {
      const int dx = along == 0 ? d : s.Dx, dy = along == 0 ? s.Dy : d;
      return mse[static_cast<std::size_t>(dy + k) * n + (dx + k)];
    };
    if (at - 1 < -k || at + 1 > k)
    {
      return at;
    }
    const double a = m(at - 1), b = m(at), c = m(at + 1);
    const double curvature = a - 2.0 * b + c;
    return curvature > 0.0 ? at + 0.5 * (a - c) / curvature : at;
  };
  s.SubpixelDx = vertex(0, s.Dx);
  s.SubpixelDy = vertex(1, s.Dy);
  return s;
}

} // namespace apvReference
