/**
 * @file ReferenceRenderer.h
 * @brief The converged reference image of a scene: emission-absorption
 * along VTK's pixel rays, by the midpoint rule at a small step, written
 * independently of the project's numerical core (no Rendering/Core header,
 * no apv:: class), so that the core's errors are not hidden in the
 * reference. Used by apvReference (the command-line tool) and its tests.
 *
 * The model (VTK's meaning, ../shared/docs/SCENES.md):
 * - the scalar field s(x) is the trilinear interpolant of the point scalars
 *   of an axis-aligned grid (origin, spacing; no direction matrix);
 * - the opacity o(s) and the colour c(s) are the piecewise-linear functions
 *   through the scene's points, clamped to their end values outside them,
 *   evaluated exactly from the points (no sampled table); o is clamped to
 *   [0, 1 - 2^-20] and each colour channel to [0, 1] (VTK clamps both);
 * - o is the opacity of a slab of `scalar_opacity_unit_distance` u world
 *   units, so the extinction is tau(s) = -ln(1 - o(s)) / u per world unit.
 *   The clamp of o keeps tau finite: at most 20 ln 2 / u = 13.9 / u, i.e.
 *   a slab of one unit distance lets 2^-20 through instead of nothing;
 * - I = integral c(s(t)) tau(s(t)) T(t) dt with T(t) = exp(-integral_0^t
 *   tau): premultiplied RGB, A = 1 - T(end), over black.
 * - Lighting (Lighting below), vtkVolumeProperty's and
 *   vtkFixedPointVolumeRayCastMapper's meaning: the gradient g is the
 *   central difference at each grid point (one-sided on the faces), in
 *   world units, interpolated trilinearly; the normal n = -g / |g|, turned
 *   to the eye (two-sided lighting, VTK's default); one headlight, l the
 *   direction from the focal point to the camera, h = (l - v) / |l - v| with
 *   v the ray's direction. The emitted colour becomes c (Ka + Kd max(n.l,
 *   0)) + Ks (n.h)^p (the specular part where n.l > 0 and n.h > 0.001;
 *   ambient only where g = 0), and the gradient opacity G scales the
 *   extinction: tau G(|g| times the mean spacing).
 */
#ifndef apvReference_ReferenceRenderer_h
#define apvReference_ReferenceRenderer_h

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

class vtkCamera;
class vtkImageData;

namespace apvScenes
{
struct TransferFunctionDescription;
}

namespace apvReference
{

/// The largest opacity used: 1 - 2^-20 (see the file comment).
constexpr double MaximumOpacity = 1.0 - 1.0 / 1048576.0;

/// A ray stops once its transmittance is below this (what is left cannot
/// change any channel by more than 1e-12).
constexpr double NegligibleTransmittance = 1e-12;

/// Piecewise-linear opacity and RGB colour through their points, clamped
/// outside them, and the unit distance of the opacity.
class TransferFunction
{
public:
  /// Points must have increasing x (equal x make a step: the right value
  /// holds at the step); both lists must be non-empty; unitDistance > 0.
  /// Throws std::invalid_argument otherwise.
  TransferFunction(std::vector<std::array<double, 2>> opacityPoints,
    std::vector<std::array<double, 4>> colorPoints, double unitDistance);

  static TransferFunction FromScene(const apvScenes::TransferFunctionDescription& description);

  /// o(s), clamped to [0, MaximumOpacity].
  double Opacity(double s) const;
  /// c(s), each channel clamped to [0, 1].
  std::array<double, 3> Color(double s) const;
  /// tau(s) = -ln(1 - o(s)) / u, per world unit.
  double Extinction(double s) const { return -std::log1p(-this->Opacity(s)) / this->UnitDistance; }
  double GetUnitDistance() const { return this->UnitDistance; }

private:
  std::vector<std::array<double, 2>> OpacityPoints;
  std::vector<std::array<double, 4>> ColorPoints;
  double UnitDistance;
};

/// What the medium emits and absorbs at one point.
struct Emission
{
  double Tau = 0.0;                       ///< extinction per world unit
  std::array<double, 3> Color{ 0, 0, 0 }; ///< emitted colour (per unit of extinction)
};

/// Premultiplied RGBA of one ray and its number of sampling points.
struct RaySum
{
  std::array<double, 4> RGBA{ 0, 0, 0, 0 };
  std::int64_t Samples = 0;
};

/**
 * Integrates emission-absorption over [t0, t1] by the midpoint rule: steps
 * of `step` from t0, the last partial step with its own length, each
 * evaluated at its midpoint t_m: alpha = 1 - exp(-tau(t_m) l), C += T c
 * alpha, T *= 1 - alpha. Exact for a medium constant over each step;
 * second order in the step otherwise. Stops once T < NegligibleTransmittance.
 * `at(t)` returns the Emission at parameter t.
 */
template <typename EmissionAt>
RaySum IntegrateMidpoint(const EmissionAt& at, double t0, double t1, double step)
{
  RaySum sum;
  if (!(t1 > t0) || !(step > 0.0))
  {
    return sum;
  }
  const double length = t1 - t0;
  const auto full = static_cast<std::int64_t>(std::floor(length / step));
  const double rest = length - static_cast<double>(full) * step;
  double transmittance = 1.0;
  auto add = [&](double middle, double l)
  {
    const Emission e = at(middle);
    ++sum.Samples;
    if (e.Tau > 0.0)
    {
      const double alpha = -std::expm1(-e.Tau * l);
      for (int c = 0; c < 3; ++c)
      {
        sum.RGBA[c] += transmittance * alpha * e.Color[c];
      }
      transmittance *= 1.0 - alpha;
    }
  };
  for (std::int64_t k = 0; k < full && transmittance >= NegligibleTransmittance; ++k)
  {
    add(t0 + (static_cast<double>(k) + 0.5) * step, step);
  }
  // A remainder below 1e-9 steps changes nothing but the sample count.
  if (rest > 1e-9 * step && transmittance >= NegligibleTransmittance)
  {
    add(t0 + static_cast<double>(full) * step + 0.5 * rest, rest);
  }
  sum.RGBA[3] = 1.0 - transmittance;
  return sum;
}

/// VTK's pixel rays of a camera: pixel (x, y) (y = 0 the bottom row) is the
/// NDC point ((x + 0.5) 2 / W - 1, (y + 0.5) 2 / H - 1), unprojected at
/// NDC z = -1 (near plane) and z = +1 (far plane) through the inverse of
/// camera->GetCompositeProjectionTransformMatrix(W / H, -1, 1).
class PixelRays
{
public:
  PixelRays(vtkCamera* camera, int width, int height);
  /// The near- and far-plane points of pixel (x, y); false if the
  /// unprojection degenerates (w = 0).
  bool Ray(int x, int y, std::array<double, 3>& nearPoint, std::array<double, 3>& farPoint) const;
  int GetWidth() const { return this->Width; }
  int GetHeight() const { return this->Height; }

private:
  int Width, Height;
  double NDCToWorld[4][4];
};

/// The parameter interval [t0, t1] of origin + t direction inside the
/// axis-aligned box [lo, hi], intersected with [tMin, tMax]; false if empty.
bool ClipToBox(const std::array<double, 3>& origin, const std::array<double, 3>& direction,
  const std::array<double, 3>& lo, const std::array<double, 3>& hi, double tMin, double tMax,
  double& t0, double& t1);

/// Lighting and gradient opacity (see the file comment); the default does
/// neither.
struct Lighting
{
  bool Shade = false;
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  std::array<double, 3> ToLight{ 0.0, 0.0, 1.0 }; ///< unit, towards the headlight
  /// (magnitude per voxel, factor) points, increasing; empty: none.
  std::vector<std::array<double, 2>> GradientOpacityPoints;

  bool NeedsGradients() const { return this->Shade || !this->GradientOpacityPoints.empty(); }
  /// The scene's lighting keys, lit by VTK's headlight of `camera`.
  static Lighting FromScene(
    const apvScenes::TransferFunctionDescription& description, vtkCamera* camera);
};

struct RenderSettings
{
  int Width = 0;
  int Height = 0;
  double Step = 0.0; ///< world units
  int Threads = 0;   ///< 0: all cores
};

/// An image of premultiplied RGBA, 4 doubles per pixel, bottom row first
/// (VTK's order).
struct Image
{
  int Width = 0;
  int Height = 0;
  std::vector<double> RGBA;
  std::int64_t Samples = 0; ///< sampling points over all rays
  double Seconds = 0.0;     ///< wall-clock time of the render
};

/// Renders a one-component point-scalar volume (any VTK numeric type; axis
/// aligned: throws std::invalid_argument for a non-identity direction
/// matrix, fewer than 2 points along an axis or a non-positive spacing).
/// Rows are handed out dynamically to `Threads` std::threads.
Image Render(vtkImageData* volume, const TransferFunction& tf, vtkCamera* camera,
  const RenderSettings& settings, const Lighting& lighting = {});

/// RMS and maximum absolute difference of the RGB channels of two images
/// of the same size (throws std::invalid_argument otherwise).
struct Difference
{
  double RMS = 0.0;
  double Max = 0.0;
};
Difference CompareRGB(const Image& a, const Image& b);

} // namespace apvReference

#endif
