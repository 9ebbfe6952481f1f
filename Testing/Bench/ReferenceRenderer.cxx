#include "ReferenceRenderer.h"

#include "SceneFile.h"

#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkType.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace apvReference
{

namespace
{

/// The index of the first point whose x is greater than s (the points are
/// sorted by x): the segment [k - 1, k] holds s for 0 < k < size.
template <std::size_t N>
std::size_t SegmentAfter(const std::vector<std::array<double, N>>& points, double s)
{
  return static_cast<std::size_t>(
    std::upper_bound(points.begin(), points.end(), s,
      [](double value, const std::array<double, N>& p) { return value < p[0]; }) -
    points.begin());
}

/// Channel `c` of the piecewise-linear function through `points` at s,
/// clamped to the end values outside the points.
template <std::size_t N>
double Interpolate(const std::vector<std::array<double, N>>& points, double s, std::size_t k, int c)
{
  if (k == 0)
  {
    return points.front()[c];
  }
  if (k == points.size())
  {
    return points.back()[c];
  }
  const std::array<double, N>& a = points[k - 1];
  const std::array<double, N>& b = points[k];
  // b[0] > s >= a[0], so b[0] > a[0]: no division by zero at a step.
  const double w = (s - a[0]) / (b[0] - a[0]);
  return a[c] + w * (b[c] - a[c]);
}

template <std::size_t N>
void CheckPoints(const std::vector<std::array<double, N>>& points, const char* what)
{
  if (points.empty())
  {
    throw std::invalid_argument(std::string("the ") + what + " has no points");
  }
  for (std::size_t k = 1; k < points.size(); ++k)
  {
    if (!(points[k][0] >= points[k - 1][0]))
    {
      throw std::invalid_argument(std::string("the ") + what + "'s points are not sorted by x");
    }
  }
}

double Clamp(double v, double lo, double hi)
{
  return std::min(hi, std::max(lo, v));
}

/// The trilinear interpolant of the point scalars at a continuous index
/// (i, j, k) of the stored array, clamped to the grid.
template <typename T>
struct TrilinearField
{
  const T* Values;
  std::array<int, 3> Dims;
  std::array<std::ptrdiff_t, 3> Strides;

  double operator()(const std::array<double, 3>& q) const
  {
    std::ptrdiff_t offset = 0;
    double f[3];
    for (int a = 0; a < 3; ++a)
    {
      const double x = Clamp(q[a], 0.0, Dims[a] - 1.0);
      const int cell = std::min(static_cast<int>(x), Dims[a] - 2);
      f[a] = x - cell;
      offset += cell * Strides[a];
    }
    const T* p = Values + offset;
    const std::ptrdiff_t sx = Strides[0], sy = Strides[1], sz = Strides[2];
    const double c00 = p[0] + f[0] * (double(p[sx]) - double(p[0]));
    const double c10 = p[sy] + f[0] * (double(p[sy + sx]) - double(p[sy]));
    const double c01 = p[sz] + f[0] * (double(p[sz + sx]) - double(p[sz]));
    const double c11 = p[sz + sy] + f[0] * (double(p[sz + sy + sx]) - double(p[sz + sy]));
    const double c0 = c00 + f[1] * (c10 - c00);
    const double c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }
};

/// The gradient of the point scalars (index units) at grid point q:
/// central differences, one-sided on the faces.
template <typename T>
std::array<double, 3> PointGradient(const TrilinearField<T>& f, const std::array<int, 3>& q)
{
  std::array<double, 3> g{ 0.0, 0.0, 0.0 };
  std::ptrdiff_t at = 0;
  for (int a = 0; a < 3; ++a)
  {
    at += q[a] * f.Strides[a];
  }
  for (int a = 0; a < 3; ++a)
  {
    const int lo = std::max(q[a] - 1, 0), hi = std::min(q[a] + 1, f.Dims[a] - 1);
    if (hi == lo)
    {
      continue;
    }
    const double vHi = f.Values[at + (hi - q[a]) * f.Strides[a]];
    const double vLo = f.Values[at + (lo - q[a]) * f.Strides[a]];
    g[a] = (vHi - vLo) / (hi - lo);
  }
  return g;
}

/// The grid points' gradients interpolated trilinearly at continuous index
/// q (clamped to the grid), in index units.
template <typename T>
std::array<double, 3> InterpolatedGradient(
  const TrilinearField<T>& f, const std::array<double, 3>& q)
{
  std::array<int, 3> cell;
  std::array<double, 3> frac;
  for (int a = 0; a < 3; ++a)
  {
    const double x = Clamp(q[a], 0.0, f.Dims[a] - 1.0);
    cell[a] = std::min(static_cast<int>(x), f.Dims[a] - 2);
    frac[a] = x - cell[a];
  }
  std::array<double, 3> g{ 0.0, 0.0, 0.0 };
  for (int dz = 0; dz < 2; ++dz)
  {
    for (int dy = 0; dy < 2; ++dy)
    {
      for (int dx = 0; dx < 2; ++dx)
      {
        const double w = (dx ? frac[0] : 1.0 - frac[0]) * (dy ? frac[1] : 1.0 - frac[1]) *
          (dz ? frac[2] : 1.0 - frac[2]);
        if (w == 0.0)
        {
          continue;
        }
        const std::array<double, 3> p =
          PointGradient(f, { cell[0] + dx, cell[1] + dy, cell[2] + dz });
        for (int a = 0; a < 3; ++a)
        {
          g[a] += w * p[a];
        }
      }
    }
  }
  return g;
}

/// The grid geometry of a volume: world position of the first stored point,
/// spacing, number of points; checked to be what the model assumes.
struct Geometry
{
  std::array<double, 3> First, Spacing, Lo, Hi;
  std::array<int, 3> Dims;
};

Geometry GetGeometry(vtkImageData* volume)
{
  Geometry g;
  int extent[6];
  volume->GetExtent(extent);
  double origin[3], spacing[3];
  volume->GetOrigin(origin);
  volume->GetSpacing(spacing);
  vtkMatrix3x3* direction = volume->GetDirectionMatrix();
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      if (direction && direction->GetElement(r, c) != (r == c ? 1.0 : 0.0))
      {
        throw std::invalid_argument("the volume has a direction matrix; the reference renders "
                                    "axis-aligned grids only");
      }
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    g.Dims[a] = extent[2 * a + 1] - extent[2 * a] + 1;
    g.Spacing[a] = spacing[a];
    if (g.Dims[a] < 2 || !(spacing[a] > 0.0))
    {
      throw std::invalid_argument("the volume needs at least 2 points and a positive spacing "
                                  "along every axis");
    }
    g.First[a] = origin[a] + extent[2 * a] * spacing[a];
    g.Lo[a] = g.First[a];
    g.Hi[a] = g.First[a] + (g.Dims[a] - 1) * spacing[a];
  }
  return g;
}

template <typename T>
Image RenderTyped(const T* values, const Geometry& g, const TransferFunction& tf,
  const PixelRays& rays, const RenderSettings& settings, const Lighting& light)
{
  const double meanSpacing = (g.Spacing[0] + g.Spacing[1] + g.Spacing[2]) / 3.0;
  const TrilinearField<T> field{ values, g.Dims,
    { 1, g.Dims[0], static_cast<std::ptrdiff_t>(g.Dims[0]) * g.Dims[1] } };
  Image image;
  image.Width = settings.Width;
  image.Height = settings.Height;
  image.RGBA.assign(4 * static_cast<std::size_t>(image.Width) * image.Height, 0.0);

  std::atomic<int> nextRow{ 0 };
  std::atomic<std::int64_t> samples{ 0 };
  auto work = [&]()
  {
    std::int64_t count = 0;
    for (int y = nextRow++; y < image.Height; y = nextRow++)
    {
      for (int x = 0; x < image.Width; ++x)
      {
        std::array<double, 3> nearPoint, farPoint, direction;
        if (!rays.Ray(x, y, nearPoint, farPoint))
        {
          continue;
        }
        double length2 = 0.0;
        for (int a = 0; a < 3; ++a)
        {
          direction[a] = farPoint[a] - nearPoint[a];
          length2 += direction[a] * direction[a];
        }
        const double length = std::sqrt(length2);
        if (!(length > 0.0))
        {
          continue;
        }
        for (double& d : direction)
        {
          d /= length;
        }
        double t0, t1;
        if (!ClipToBox(nearPoint, direction, g.Lo, g.Hi, 0.0, length, t0, t1))
        {
          continue;
        }
        // Continuous index along the ray: q(t) = base + t slope.
        std::array<double, 3> base, slope;
        for (int a = 0; a < 3; ++a)
        {
          base[a] = (nearPoint[a] - g.First[a]) / g.Spacing[a];
          slope[a] = direction[a] / g.Spacing[a];
        }
        auto at = [&](double t)
        {
          const std::array<double, 3> q = { base[0] + t * slope[0], base[1] + t * slope[1],
            base[2] + t * slope[2] };
          const double s = field(q);
          Emission e;
          e.Tau = tf.Extinction(s);
          if (!(e.Tau > 0.0))
          {
            return e;
          }
          e.Color = tf.Color(s);
          if (!light.NeedsGradients())
          {
            return e;
          }
          std::array<double, 3> grad = InterpolatedGradient(field, q);
          for (int a = 0; a < 3; ++a)
          {
            grad[a] /= g.Spacing[a];
          }
          const double magnitude =
            std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
          if (!light.GradientOpacityPoints.empty())
          {
            const auto& points = light.GradientOpacityPoints;
            const double m = magnitude * meanSpacing;
            e.Tau *= Clamp(Interpolate(points, m, SegmentAfter(points, m), 1), 0.0, 1.0);
          }
          if (light.Shade)
          {
            double diffuse = light.Ambient, specular = 0.0;
            if (magnitude > 0.0)
            {
              std::array<double, 3> n;
              double nv = 0.0;
              for (int a = 0; a < 3; ++a)
              {
                n[a] = -grad[a] / magnitude;
                nv += n[a] * direction[a];
              }
              if (nv > 0.0)
              {
                for (double& c : n)
                {
                  c = -c;
                }
              }
              std::array<double, 3> h;
              double hh = 0.0, nl = 0.0;
              for (int a = 0; a < 3; ++a)
              {
                h[a] = light.ToLight[a] - direction[a];
                hh += h[a] * h[a];
                nl += n[a] * light.ToLight[a];
              }
              if (nl > 0.0)
              {
                diffuse += light.Diffuse * nl;
                const double nh =
                  hh > 0.0 ? (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / std::sqrt(hh) : 0.0;
                if (nh > 0.001)
                {
                  specular = light.Specular * std::pow(nh, light.SpecularPower);
                }
              }
            }
            for (double& c : e.Color)
            {
              c = c * diffuse + specular;
            }
          }
          return e;
        };
        const RaySum sum = IntegrateMidpoint(at, t0, t1, settings.Step);
        count += sum.Samples;
        const std::size_t pixel = static_cast<std::size_t>(y) * image.Width + x;
        std::copy(sum.RGBA.begin(), sum.RGBA.end(), image.RGBA.begin() + 4 * pixel);
      }
    }
    samples += count;
  };
  int threads =
    settings.Threads > 0 ? settings.Threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, image.Height));
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k)
  {
    pool.emplace_back(work);
  }
  work();
  for (std::thread& t : pool)
  {
    t.join();
  }
  image.Samples = samples;
  return image;
}

} // namespace

//------------------------------------------------------------------------------
TransferFunction::TransferFunction(std::vector<std::array<double, 2>> opacityPoints,
  std::vector<std::array<double, 4>> colorPoints, double unitDistance)
  : OpacityPoints(std::move(opacityPoints))
  , ColorPoints(std::move(colorPoints))
  , UnitDistance(unitDistance)
{
  CheckPoints(this->OpacityPoints, "opacity function");
  CheckPoints(this->ColorPoints, "colour function");
  if (!(unitDistance > 0.0))
  {
    throw std::invalid_argument("the scalar opacity unit distance must be positive");
  }
}

TransferFunction TransferFunction::FromScene(const apvScenes::TransferFunctionDescription& d)
{
  return TransferFunction(d.OpacityPoints, d.ColorPoints, d.ScalarOpacityUnitDistance);
}

double TransferFunction::Opacity(double s) const
{
  const std::size_t k = SegmentAfter(this->OpacityPoints, s);
  return Clamp(Interpolate(this->OpacityPoints, s, k, 1), 0.0, MaximumOpacity);
}

std::array<double, 3> TransferFunction::Color(double s) const
{
  const std::size_t k = SegmentAfter(this->ColorPoints, s);
  std::array<double, 3> rgb;
  for (int c = 0; c < 3; ++c)
  {
    rgb[c] = Clamp(Interpolate(this->ColorPoints, s, k, c + 1), 0.0, 1.0);
  }
  return rgb;
}

//------------------------------------------------------------------------------
PixelRays::PixelRays(vtkCamera* camera, int width, int height)
  : Width(width)
  , Height(height)
{
  if (width <= 0 || height <= 0)
  {
    throw std::invalid_argument("the image size must be positive");
  }
  vtkNew<vtkMatrix4x4> worldToNDC;
  worldToNDC->DeepCopy(
    camera->GetCompositeProjectionTransformMatrix(double(width) / height, -1.0, 1.0));
  vtkNew<vtkMatrix4x4> inverse;
  vtkMatrix4x4::Invert(worldToNDC, inverse);
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      this->NDCToWorld[r][c] = inverse->GetElement(r, c);
    }
  }
}

bool PixelRays::Ray(
  int x, int y, std::array<double, 3>& nearPoint, std::array<double, 3>& farPoint) const
{
  const double ndc[2] = { (x + 0.5) * 2.0 / this->Width - 1.0,
    (y + 0.5) * 2.0 / this->Height - 1.0 };
  for (int plane = 0; plane < 2; ++plane)
  {
    const double z = plane == 0 ? -1.0 : 1.0;
    double p[4];
    for (int r = 0; r < 4; ++r)
    {
      p[r] = this->NDCToWorld[r][0] * ndc[0] + this->NDCToWorld[r][1] * ndc[1] +
        this->NDCToWorld[r][2] * z + this->NDCToWorld[r][3];
    }
    if (p[3] == 0.0)
    {
      return false;
    }
    std::array<double, 3>& out = plane == 0 ? nearPoint : farPoint;
    for (int a = 0; a < 3; ++a)
    {
      out[a] = p[a] / p[3];
    }
  }
  return true;
}

//------------------------------------------------------------------------------
bool ClipToBox(const std::array<double, 3>& origin, const std::array<double, 3>& direction,
  const std::array<double, 3>& lo, const std::array<double, 3>& hi, double tMin, double tMax,
  double& t0, double& t1)
{
  t0 = tMin;
  t1 = tMax;
  for (int a = 0; a < 3; ++a)
  {
    if (direction[a] == 0.0)
    {
      if (origin[a] < lo[a] || origin[a] > hi[a])
      {
        return false;
      }
      continue;
    }
    double ta = (lo[a] - origin[a]) / direction[a];
    double tb = (hi[a] - origin[a]) / direction[a];
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0;
}

//------------------------------------------------------------------------------
Lighting Lighting::FromScene(const apvScenes::TransferFunctionDescription& d, vtkCamera* camera)
{
  Lighting l;
  l.Shade = d.Shade;
  l.Ambient = d.Ambient;
  l.Diffuse = d.Diffuse;
  l.Specular = d.Specular;
  l.SpecularPower = d.SpecularPower;
  l.GradientOpacityPoints = d.GradientOpacityPoints;
  double position[3], focal[3];
  camera->GetPosition(position);
  camera->GetFocalPoint(focal);
  double norm = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    l.ToLight[a] = position[a] - focal[a];
    norm += l.ToLight[a] * l.ToLight[a];
  }
  norm = std::sqrt(norm);
  if (!(norm > 0.0))
  {
    throw std::invalid_argument("the camera's position equals its focal point: no headlight");
  }
  for (double& c : l.ToLight)
  {
    c /= norm;
  }
  return l;
}

//------------------------------------------------------------------------------
Image Render(vtkImageData* volume, const TransferFunction& tf, vtkCamera* camera,
  const RenderSettings& settings, const Lighting& lighting)
{
  if (!(settings.Step > 0.0))
  {
    throw std::invalid_argument("the step must be positive");
  }
  const Geometry geometry = GetGeometry(volume);
  vtkDataArray* scalars = volume->GetPointData()->GetScalars();
  if (!scalars || scalars->GetNumberOfComponents() != 1)
  {
    throw std::invalid_argument("the volume needs one-component point scalars");
  }
  if (scalars->GetNumberOfTuples() !=
    static_cast<vtkIdType>(geometry.Dims[0]) * geometry.Dims[1] * geometry.Dims[2])
  {
    throw std::invalid_argument("the volume's scalars do not match its extent");
  }
  const PixelRays rays(camera, settings.Width, settings.Height);
  const auto start = std::chrono::steady_clock::now();
  Image image;
  switch (scalars->GetDataType())
  {
    vtkTemplateMacro(image = RenderTyped(static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)),
                       geometry, tf, rays, settings, lighting));
    default:
      throw std::invalid_argument(
        std::string("unsupported scalar type ") + scalars->GetDataTypeAsString());
  }
  image.Seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return image;
}

//------------------------------------------------------------------------------
Difference CompareRGB(const Image& a, const Image& b)
{
  if (a.Width != b.Width || a.Height != b.Height || a.RGBA.size() != b.RGBA.size())
  {
    throw std::invalid_argument("the images differ in size");
  }
  Difference d;
  double sum = 0.0;
  const std::size_t pixels = a.RGBA.size() / 4;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double e = a.RGBA[4 * p + c] - b.RGBA[4 * p + c];
      sum += e * e;
      d.Max = std::max(d.Max, std::abs(e));
    }
  }
  d.RMS = pixels ? std::sqrt(sum / (3.0 * pixels)) : 0.0;
  return d;
}

} // namespace apvReference
