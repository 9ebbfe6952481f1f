// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file Shading.h
 * @brief Lighting and gradient opacity of the samples of a ray, as VTK's
 * volume property defines them: what a sample's gradient does to its colour
 * (diffuse and specular light) and to its opacity.
 *
 * Gradients are central differences on the grid, interpolated trilinearly
 * at the sample (which equals the central difference of the trilinear field
 * over one voxel at the sample). Not the analytic gradient of the trilinear
 * field: that one jumps at every cell face, so lit surfaces would show the
 * cells as facets, and it follows the noise of scanned data where a
 * difference over two voxels smooths it. Central differences are what
 * vtkFixedPointVolumeRayCastMapper and the GPU ray caster use, so lit
 * images compare with theirs. At the volume's faces the difference is
 * one-sided.
 *
 * The lighting model is vtkFixedPointVolumeRayCastMapper's
 * (vtkEncodedGradientShader): every light is directional, from its position
 * towards its focal point; each switched-on light adds Ambient times its
 * ambient colour, Diffuse times n.l times its diffuse colour where n.l > 0,
 * and there Specular times (n.h)^SpecularPower times its specular colour
 * where n.h > 0.001 (h halfway between the light and the eye). The normal
 * is the negative gradient; with two-sided lighting it is turned towards the
 * eye. A zero gradient gets the ambient light only. Unlike that mapper, the
 * direction to the eye is the ray's own (exact in perspective), not the
 * view's centre. A sample of colour c and opacity a then emits
 * a (c * D + S), D and S being the diffuse and specular factors.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_Shading_h
#define apv_Shading_h

#include "Sample.h"

#include <array>
#include <cstdint>
#include <vector>

namespace apv
{

/// A light as the shading sees it: a direction, and its colours already
/// multiplied by its intensity.
struct DirectionalLight
{
  /// Unit vector in world space from the lit point towards the light.
  std::array<double, 3> ToLight{ 0.0, 0.0, 1.0 };
  std::array<double, 3> Ambient{ 1.0, 1.0, 1.0 };
  std::array<double, 3> Diffuse{ 1.0, 1.0, 1.0 };
  std::array<double, 3> Specular{ 1.0, 1.0, 1.0 };

  bool operator==(const DirectionalLight& o) const
  {
    return ToLight == o.ToLight && Ambient == o.Ambient && Diffuse == o.Diffuse &&
      Specular == o.Specular;
  }
};

/// Gradient opacity: a factor on each sample's optical depth, a piecewise
/// linear function of the gradient magnitude (ShadingModel::
/// GradientMagnitudeScale says in which unit), sampled at Values.size()
/// points evenly over [Minimum, Maximum] and clamped outside.
struct GradientOpacityFunction
{
  double Minimum = 0.0;
  double Maximum = 1.0;
  std::vector<double> Values;

  bool Enabled() const { return !this->Values.empty(); }
  double operator()(double magnitude) const;
  bool operator==(const GradientOpacityFunction& o) const
  {
    return Minimum == o.Minimum && Maximum == o.Maximum && Values == o.Values;
  }
};

/// Everything the gradients of a frame are used for. Default: nothing (no
/// gradient is computed).
struct ShadingModel
{
  /// Lighting on (vtkVolumeProperty::Shade).
  bool Shade = false;
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  bool TwoSidedLighting = true;
  std::vector<DirectionalLight> Lights;
  GradientOpacityFunction GradientOpacity;
  /// The gradient opacity function sees the world gradient's magnitude
  /// times this. The mapper sets the mean voxel spacing, so the function
  /// reads scalar units per voxel, as in vtkFixedPointVolumeRayCastMapper
  /// (whose gradients are differences over the mean spacing).
  double GradientMagnitudeScale = 1.0;
  /// The linear part of index space -> world space, row-major (a
  /// direction's index displacement to its world displacement).
  std::array<double, 9> IndexToWorld{ 1, 0, 0, 0, 1, 0, 0, 0, 1 };

  /// Whether any sample needs its gradient.
  bool NeedsGradients() const { return this->Shade || this->GradientOpacity.Enabled(); }

  bool operator==(const ShadingModel& o) const
  {
    return Shade == o.Shade && Ambient == o.Ambient && Diffuse == o.Diffuse &&
      Specular == o.Specular && SpecularPower == o.SpecularPower &&
      TwoSidedLighting == o.TwoSidedLighting && Lights == o.Lights &&
      GradientOpacity == o.GradientOpacity && GradientMagnitudeScale == o.GradientMagnitudeScale &&
      IndexToWorld == o.IndexToWorld;
  }
  bool operator!=(const ShadingModel& o) const { return !(*this == o); }
};

/// What the gradient does to one sample: it emits a (c * Diffuse + Specular)
/// instead of a c, and its opacity a becomes 1 - (1 - a)^Opacity along a
/// segment (Opacity scales the optical depth, which for a thin segment is
/// the opacity's factor, as VTK's mappers apply it per sample).
struct SampleShade
{
  std::array<float, 3> Diffuse{ 1.0f, 1.0f, 1.0f };
  std::array<float, 3> Specular{ 0.0f, 0.0f, 0.0f };
  float Opacity = 1.0f;
};

/// The shade of a ray's samples by depth, for the compositor. The
/// compositor asks only for the ends of segments with some opacity, each
/// sample at most once.
class RayShader
{
public:
  virtual ~RayShader() = default;
  virtual SampleShade Shade(double depth) = 0;
};

/// The fraction of a segment's emission that its back end's shade gets when
/// the shade varies linearly along it (Lum, Wilson and Ma 2004 shade the
/// segment ends and interpolate): the mean of the parameter t in [0, 1]
/// weighted by the light that reaches the eye from t. Exact for a constant
/// extinction, from the segment's opacity alone: 1/2 for a transparent
/// segment, falling to 0 for an opaque one, whose light comes from its front.
double BackShadeWeight(double opacity);

/// The same from the segment's optical depth a and its opacity
/// 1 - e^(-a), both known to the compositor: 1/a - (1 - opacity)/opacity,
/// no logarithm or exponential (the series below a = 1e-2).
inline double BackShadeWeightOf(double opticalDepth, double opacity)
{
  const double a = opticalDepth;
  if (a < 1e-2)
  {
    // 1/2 - a/12 + a^3/720 - a^5/30240: the closed form cancels here.
    const double a2 = a * a;
    return 0.5 - a * (1.0 / 12.0 - a2 * (1.0 / 720.0 - a2 * (1.0 / 30240.0)));
  }
  if (!(opacity < 1.0)) // also an infinite depth
  {
    return 0.0;
  }
  return 1.0 / a - (1.0 - opacity) / opacity;
}

/**
 * @class GradientShader
 * @brief Shades the samples of rays through a volume (one per thread).
 */
template <typename T>
class GradientShader final : public RayShader
{
public:
  /// `volume` (the whole volume, in the rays' index space) and `model`
  /// must outlive the shader.
  GradientShader(const PatchView<T>& volume, const ShadingModel& model);

  /// The ray whose samples Shade is asked for next.
  void BeginRay(const IndexRay& ray);
  SampleShade Shade(double depth) override;

  /// The index-space gradient at a continuous index position: central
  /// differences at the grid points (one-sided on the volume's faces),
  /// interpolated trilinearly. Positions outside the volume are clamped to
  /// it. A non-finite neighbour gives a non-finite component.
  std::array<double, 3> Gradient(const std::array<double, 3>& index) const;

  /// Gradients evaluated so far.
  std::uint64_t GetEvaluations() const { return this->Evaluations; }

private:
  PatchView<T> Volume;
  const ShadingModel& Model;
  std::array<double, 9> GradientToWorld; // inverse transpose of IndexToWorld
  IndexRay Ray{};
  std::array<double, 3> View{ 0.0, 0.0, -1.0 }; // from the eye along the ray
  std::vector<std::array<double, 3>> Halfway;   // per light
  int IntegerPower = -1;                        // SpecularPower when it is a whole number up to 128
  std::uint64_t Evaluations = 0;
};

#define apv_Shading_EXTERN(T) extern template class GradientShader<T>
apv_Shading_EXTERN(char);
apv_Shading_EXTERN(signed char);
apv_Shading_EXTERN(unsigned char);
apv_Shading_EXTERN(short);
apv_Shading_EXTERN(unsigned short);
apv_Shading_EXTERN(int);
apv_Shading_EXTERN(unsigned int);
apv_Shading_EXTERN(long);
apv_Shading_EXTERN(unsigned long);
apv_Shading_EXTERN(long long);
apv_Shading_EXTERN(unsigned long long);
apv_Shading_EXTERN(float);
apv_Shading_EXTERN(double);
#undef apv_Shading_EXTERN

} // namespace apv

#endif
