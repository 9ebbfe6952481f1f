// SPDX-License-Identifier: BSD-3-Clause
// Tests of lighting and gradient opacity: the gradients, the lighting model,
// the segment weight, and what the compositor does with the shades.
#include "Compositor.h"
#include "RayCaster.h"
#include "Shading.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

namespace
{

using apv::Compositor;
using apv::CompositorSettings;
using apv::DepthQuantizer;
using apv::DepthQuantizerMode;
using apv::GradientShader;
using apv::PatchView;
using apv::PreintegrationMode;
using apv::PreintegrationSettings;
using apv::PreintegrationTable;
using apv::RayAccumulator;
using apv::Sample;
using apv::SampleList;
using apv::SampleShade;
using apv::ShadingModel;
using apv::TransferFunctionTable;

// A grid of nx * ny * nz points with values f(i, j, k).
template <typename F>
std::vector<double> Grid(int nx, int ny, int nz, F f)
{
  std::vector<double> v;
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny; ++j)
    {
      for (int i = 0; i < nx; ++i)
      {
        v.push_back(f(i, j, k));
      }
    }
  }
  return v;
}

PatchView<double> View(const std::vector<double>& v, int nx, int ny, int nz)
{
  return { v.data(), { 1, nx, static_cast<std::ptrdiff_t>(nx) * ny }, { nx - 1, ny - 1, nz - 1 } };
}

TEST(Shading, GradientOfALinearFieldIsExactEverywhere)
{
  // One-sided differences at the faces are exact for a linear field too.
  const std::vector<double> v =
    Grid(5, 4, 3, [](int i, int j, int k) { return 2.0 * i - 3.0 * j + 0.5 * k + 7.0; });
  const ShadingModel model;
  const GradientShader<double> shader(View(v, 5, 4, 3), model);
  for (const std::array<double, 3>& p : std::vector<std::array<double, 3>>{
         { 0, 0, 0 }, { 4, 3, 2 }, { 2.5, 1.25, 0.75 }, { 0.1, 2.9, 1.999 }, { -3, 9, 0.5 } })
  {
    const std::array<double, 3> g = shader.Gradient(p);
    EXPECT_NEAR(g[0], 2.0, 1e-12);
    EXPECT_NEAR(g[1], -3.0, 1e-12);
    EXPECT_NEAR(g[2], 0.5, 1e-12);
  }
}

TEST(Shading, GradientIsTheInterpolatedCentralDifference)
{
  // f = i^2: the central difference at point i is 2i, exact; between two
  // points it is interpolated linearly, which is exact for 2i too. At the
  // faces the one-sided difference is 1 (i = 0) and 2n - 1 (i = n).
  const std::vector<double> v = Grid(6, 2, 2, [](int i, int, int) { return double(i * i); });
  const ShadingModel model;
  const GradientShader<double> shader(View(v, 6, 2, 2), model);
  EXPECT_NEAR(shader.Gradient({ 2.0, 0.5, 0.5 })[0], 4.0, 1e-12);
  EXPECT_NEAR(shader.Gradient({ 2.25, 0.5, 0.5 })[0], 4.5, 1e-12);
  EXPECT_NEAR(shader.Gradient({ 0.0, 0.0, 0.0 })[0], 1.0, 1e-12);
  EXPECT_NEAR(shader.Gradient({ 5.0, 1.0, 1.0 })[0], 9.0, 1e-12);
  EXPECT_NEAR(shader.Gradient({ 0.5, 0.5, 0.5 })[0], 0.5 * (1.0 + 2.0), 1e-12);
  EXPECT_EQ(shader.Gradient({ 2.25, 0.5, 0.5 })[1], 0.0);
}

TEST(Shading, GradientInsideAndOnTheFacesIsTheSameInterpolation)
{
  // A random field: the shader's planned interior reads against the
  // definition written out here, at random positions inside and near the
  // faces.
  const int n = 7;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<double> v = Grid(n, n, n, [&](int, int, int) { return u(rng); });
  auto at = [&](int i, int j, int k) { return v[i + n * (j + n * k)]; };
  auto pointGradient = [&](int i, int j, int k)
  {
    const int q[3] = { i, j, k };
    std::array<double, 3> g{};
    for (int a = 0; a < 3; ++a)
    {
      int lo[3] = { i, j, k }, hi[3] = { i, j, k };
      lo[a] = std::max(q[a] - 1, 0);
      hi[a] = std::min(q[a] + 1, n - 1);
      g[a] = (at(hi[0], hi[1], hi[2]) - at(lo[0], lo[1], lo[2])) / (hi[a] - lo[a]);
    }
    return g;
  };
  const ShadingModel model;
  const GradientShader<double> shader(View(v, n, n, n), model);
  std::uniform_real_distribution<double> position(0.0, n - 1.0);
  for (int trial = 0; trial < 200; ++trial)
  {
    const std::array<double, 3> p = { position(rng), position(rng), position(rng) };
    std::array<double, 3> expected{};
    int c[3];
    double f[3];
    for (int a = 0; a < 3; ++a)
    {
      c[a] = std::min(static_cast<int>(p[a]), n - 2);
      f[a] = p[a] - c[a];
    }
    for (int corner = 0; corner < 8; ++corner)
    {
      const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
      const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
      const std::array<double, 3> g = pointGradient(c[0] + dx, c[1] + dy, c[2] + dz);
      for (int a = 0; a < 3; ++a)
      {
        expected[a] += w * g[a];
      }
    }
    const std::array<double, 3> actual = shader.Gradient(p);
    for (int a = 0; a < 3; ++a)
    {
      EXPECT_NEAR(actual[a], expected[a], 1e-13) << p[0] << " " << p[1] << " " << p[2];
    }
  }
}

TEST(Shading, GradientIsInWorldUnitsThroughTheIndexToWorldMap)
{
  // Spacing 2 along x, 0.5 along y: the world gradient of 2i - 3j is
  // (1, -6, 0); the gradient opacity sees its magnitude.
  const std::vector<double> v = Grid(4, 4, 4, [](int i, int j, int) { return 2.0 * i - 3.0 * j; });
  ShadingModel model;
  model.IndexToWorld = { 2, 0, 0, 0, 0.5, 0, 0, 0, 1 };
  model.GradientOpacity.Minimum = 0.0;
  model.GradientOpacity.Maximum = 20.0;
  model.GradientOpacity.Values = { 0.0, 1.0 }; // magnitude / 20
  GradientShader<double> shader(View(v, 4, 4, 4), model);
  shader.BeginRay({ { 1.5, 1.5, -1.0 }, { 0.0, 0.0, 1.0 } });
  const SampleShade s = shader.Shade(2.5);
  EXPECT_NEAR(s.Opacity, std::sqrt(37.0) / 20.0, 1e-6);
  EXPECT_EQ(shader.GetEvaluations(), 1u);
  // In units of a voxel of 3 world units, the magnitude is 3 times larger.
  model.GradientMagnitudeScale = 3.0;
  EXPECT_NEAR(shader.Shade(2.5).Opacity, 3.0 * std::sqrt(37.0) / 20.0, 1e-6);
  // Gradient opacity alone leaves the colour alone.
  EXPECT_EQ(s.Diffuse[0], 1.0f);
  EXPECT_EQ(s.Specular[0], 0.0f);
}

// A headlight: the light comes from the eye, which looks along -z.
ShadingModel Headlit(bool twoSided)
{
  ShadingModel model;
  model.Shade = true;
  model.Ambient = 0.1;
  model.Diffuse = 0.6;
  model.Specular = 0.3;
  model.SpecularPower = 8.0;
  model.TwoSidedLighting = twoSided;
  apv::DirectionalLight light;
  light.ToLight = { 0.0, 0.0, 1.0 };
  light.Diffuse = { 1.0, 0.5, 0.25 };
  model.Lights = { light };
  return model;
}

TEST(Shading, LightingFollowsVTKsModel)
{
  // Values grow with -z: the normal (the negative gradient) faces the eye
  // and the light.
  const std::vector<double> towards = Grid(3, 3, 5, [](int, int, int k) { return -double(k); });
  const ShadingModel oneSided = Headlit(false);
  GradientShader<double> lit(View(towards, 3, 3, 5), oneSided);
  lit.BeginRay({ { 1.0, 1.0, 4.5 }, { 0.0, 0.0, -1.0 } });
  SampleShade s = lit.Shade(2.0);
  EXPECT_NEAR(s.Diffuse[0], 0.1 + 0.6 * 1.0, 1e-6);
  EXPECT_NEAR(s.Diffuse[1], 0.1 + 0.6 * 0.5, 1e-6);
  EXPECT_NEAR(s.Diffuse[2], 0.1 + 0.6 * 0.25, 1e-6);
  EXPECT_NEAR(s.Specular[0], 0.3, 1e-6); // n.h = 1
  EXPECT_EQ(s.Opacity, 1.0f);

  // The field the other way: the normal faces away. One-sided lighting
  // leaves the ambient part; two-sided turns the normal to the eye.
  const std::vector<double> away = Grid(3, 3, 5, [](int, int, int k) { return double(k); });
  GradientShader<double> back(View(away, 3, 3, 5), oneSided);
  back.BeginRay({ { 1.0, 1.0, 4.5 }, { 0.0, 0.0, -1.0 } });
  s = back.Shade(2.0);
  EXPECT_NEAR(s.Diffuse[0], 0.1, 1e-6);
  EXPECT_EQ(s.Specular[0], 0.0f);
  const ShadingModel twoSided = Headlit(true);
  GradientShader<double> turned(View(away, 3, 3, 5), twoSided);
  turned.BeginRay({ { 1.0, 1.0, 4.5 }, { 0.0, 0.0, -1.0 } });
  s = turned.Shade(2.0);
  EXPECT_NEAR(s.Diffuse[0], 0.7, 1e-6);
  EXPECT_NEAR(s.Specular[0], 0.3, 1e-6);

  // A normal at 60 degrees to the light: n.l = 1/2, n.h = cos 30 degrees
  // (h is the light direction, the eye being the light).
  const double c = 0.5, sn = std::sqrt(0.75);
  const std::vector<double> tilted =
    Grid(5, 5, 5, [&](int i, int, int k) { return -(sn * i + c * k); });
  GradientShader<double> oblique(View(tilted, 5, 5, 5), oneSided);
  oblique.BeginRay({ { 2.0, 2.0, 4.5 }, { 0.0, 0.0, -1.0 } });
  s = oblique.Shade(2.0);
  EXPECT_NEAR(s.Diffuse[0], 0.1 + 0.6 * 0.5, 1e-6);
  EXPECT_NEAR(s.Specular[0], 0.3 * std::pow(0.5, 8.0), 1e-6);

  // A constant field has no normal: ambient light only.
  const std::vector<double> flat = Grid(3, 3, 3, [](int, int, int) { return 4.0; });
  GradientShader<double> none(View(flat, 3, 3, 3), twoSided);
  none.BeginRay({ { 1.0, 1.0, 2.5 }, { 0.0, 0.0, -1.0 } });
  s = none.Shade(1.0);
  EXPECT_NEAR(s.Diffuse[0], 0.1, 1e-6);
  EXPECT_EQ(s.Specular[0], 0.0f);
  EXPECT_EQ(none.GetEvaluations(), 1u);
}

TEST(Shading, BackShadeWeightIsTheWeightedMeanOfTheSegmentParameter)
{
  EXPECT_EQ(apv::BackShadeWeight(0.0), 0.5);
  EXPECT_EQ(apv::BackShadeWeight(1.0), 0.0);
  EXPECT_EQ(apv::BackShadeWeightOf(std::numeric_limits<double>::infinity(), 1.0), 0.0);
  for (double alpha : { 1e-12, 1e-6, 1e-4, 0.005, 0.00995, 0.01, 0.3, 0.9, 0.999999 })
  {
    // From the optical depth, as the compositor calls it.
    EXPECT_NEAR(
      apv::BackShadeWeightOf(-std::log1p(-alpha), alpha), apv::BackShadeWeight(alpha), 1e-12);
    // Midpoint rule over the constant-extinction light a e^(-a t).
    const double a = -std::log1p(-alpha);
    const int n = 200000;
    double num = 0.0, den = 0.0;
    for (int k = 0; k < n; ++k)
    {
      const double t = (k + 0.5) / n;
      const double light = std::exp(-a * t);
      num += t * light;
      den += light;
    }
    EXPECT_NEAR(apv::BackShadeWeight(alpha), num / den, 1e-9) << "opacity " << alpha;
  }
}

// A shader of known shades, which remembers what it was asked.
class RecordingShader final : public apv::RayShader
{
public:
  SampleShade Shade(double depth) override
  {
    ++this->Asked[depth];
    SampleShade s;
    s.Diffuse = { float(0.5 + 0.1 * depth), 1.0f, float(2.0 - 0.05 * depth) };
    s.Specular = { 0.1f, float(0.02 * depth), 0.3f };
    s.Opacity = this->Opacity;
    if (this->Constant)
    {
      s.Diffuse = { 0.5f, 1.0f, 2.0f };
      s.Specular = { 0.1f, 0.2f, 0.3f };
    }
    return s;
  }
  std::map<double, int> Asked;
  bool Constant = false;
  float Opacity = 1.0f;
};

// A transfer function that is transparent below 0.3 and coloured above it.
TransferFunctionTable Ramp()
{
  std::vector<std::array<double, 3>> colors;
  std::vector<double> opacities;
  const int n = 64;
  for (int k = 0; k < n; ++k)
  {
    const double x = double(k) / (n - 1);
    colors.push_back({ x, 1.0 - x, 0.5 });
    opacities.push_back(x < 0.3 ? 0.0 : 0.8 * (x - 0.3));
  }
  return TransferFunctionTable(colors, opacities, 0.0, 1.0, 1.0);
}

PreintegrationSettings Improved(bool fractional)
{
  PreintegrationSettings s;
  s.Integration = PreintegrationMode::Accurate;
  s.Quantizer = DepthQuantizer(DepthQuantizerMode::Improved);
  s.FractionalIndex = fractional;
  s.NormalisationLength = 20.0;
  return s;
}

// The three compositing paths: table (fractional and quantized), and
// post-classification.
struct Rig
{
  Rig()
    : TF(Ramp())
  {
    CompositorSettings cs;
    cs.TerminationOpacity = 2.0;
    this->Fractional.Build(this->TF, Improved(true), 1);
    this->Quantized.Build(this->TF, Improved(false), 1);
    this->Compositors.emplace_back(this->Fractional, cs);
    this->Compositors.emplace_back(this->Quantized, cs);
    this->Compositors.emplace_back(this->TF, cs);
  }
  Rig(const Rig&) = delete;
  TransferFunctionTable TF;
  PreintegrationTable Fractional, Quantized;
  std::vector<Compositor> Compositors;
};

// A ray through air (value 0.1, transparent) at k = 0..4 and 16..20, and
// matter (values from 0.5 to 0.7) at k = 5..15, a sample every 0.5.
SampleList AirMatterAir()
{
  SampleList s;
  for (int k = 0; k <= 20; ++k)
  {
    const double depth = 0.5 * k;
    const double value = (k < 5 || k > 15) ? 0.1 : 0.5 + 0.2 * (k - 5) * (15 - k) / 25.0;
    s.push_back({ depth, value });
  }
  return s;
}

TEST(Compositor, AConstantShadeScalesTheUnshadedColour)
{
  // With the same shade everywhere, each segment's colour is C D + a S, and
  // so is the sum: the unshaded colour times D plus its opacity times S.
  Rig rig;
  const SampleList samples = AirMatterAir();
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator plain, shaded;
    compositor.Composite(samples, plain);
    RecordingShader shader;
    shader.Constant = true;
    compositor.Composite(samples.data(), samples.size(), shaded, &shader);
    ASSERT_GT(plain.RGBA[3], 0.1);
    const double d[3] = { 0.5, 1.0, 2.0 }, sp[3] = { 0.1f, 0.2f, 0.3f };
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(shaded.RGBA[c], plain.RGBA[c] * d[c] + plain.RGBA[3] * sp[c], 1e-12);
    }
    EXPECT_EQ(shaded.RGBA[3], plain.RGBA[3]);
    EXPECT_EQ(shaded.FirstHitDepth, plain.FirstHitDepth);
  }
}

TEST(Compositor, ShadesOnlyTheEndsOfSegmentsWithOpacityEachOnce)
{
  Rig rig;
  const SampleList samples = AirMatterAir();
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator acc;
    RecordingShader shader;
    compositor.Composite(samples.data(), samples.size(), acc, &shader);
    // Segments with opacity: through the table, those with an end in the
    // matter (k = 4..16); post-classification classifies at the front, so
    // [4, 5] is transparent there (k = 5..16). Air costs no shade.
    const bool front = compositor.GetMethod() == apv::CompositingMethod::PostClassification;
    std::map<double, int> expected;
    for (int k = front ? 5 : 4; k <= 16; ++k)
    {
      expected[0.5 * k] = 1;
    }
    EXPECT_EQ(shader.Asked, expected);
  }
}

TEST(Compositor, AShadedStreamInPiecesEqualsOneComposite)
{
  Rig rig;
  const SampleList samples = AirMatterAir();
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator whole, pieces;
    RecordingShader a, b;
    compositor.CompositeStream(samples.data(), samples.size(), whole, &a);
    // Cuts inside the matter, where the front's shade is carried over.
    compositor.CompositeStream(samples.data(), 7, pieces, &b);
    compositor.CompositeStream(samples.data() + 7, 5, pieces, &b);
    compositor.CompositeStream(samples.data() + 12, samples.size() - 12, pieces, &b);
    for (int c = 0; c < 4; ++c)
    {
      EXPECT_EQ(whole.RGBA[c], pieces.RGBA[c]);
    }
    EXPECT_EQ(a.Asked, b.Asked);
  }
}

TEST(Compositor, GradientOpacityScalesTheOpticalDepth)
{
  Rig rig;
  // One uniform segment of a constant value: opacity a unshaded, and
  // 1 - (1 - a)^2 with a gradient-opacity factor of 2.
  const SampleList samples = { { 0.0, 0.6 }, { 0.7, 0.6 } };
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator plain, doubled, none;
    compositor.Composite(samples, plain);
    struct Factor final : apv::RayShader
    {
      float F;
      explicit Factor(float f)
        : F(f)
      {
      }
      SampleShade Shade(double) override
      {
        SampleShade s;
        s.Opacity = this->F;
        return s;
      }
    } two(2.0f), zero(0.0f);
    compositor.Composite(samples.data(), samples.size(), doubled, &two);
    compositor.Composite(samples.data(), samples.size(), none, &zero);
    const double a = plain.RGBA[3];
    ASSERT_GT(a, 0.05);
    EXPECT_NEAR(doubled.RGBA[3], 1.0 - (1.0 - a) * (1.0 - a), 1e-12);
    // The colour keeps its chromaticity: it scales with the opacity.
    EXPECT_NEAR(doubled.RGBA[0] / doubled.RGBA[3], plain.RGBA[0] / a, 1e-12);
    EXPECT_EQ(none.RGBA[3], 0.0);
    EXPECT_EQ(none.FirstHitDepth, std::numeric_limits<double>::infinity());
  }
}

TEST(RayCaster, ComputesGradientsOnlyWhenTheSceneNeedsThem)
{
  // A 9^3 ball; a ray through its centre.
  const int n = 9;
  const std::vector<double> v = Grid(n, n, n,
    [](int i, int j, int k)
    {
      const double r =
        std::sqrt((i - 4.0) * (i - 4.0) + (j - 4.0) * (j - 4.0) + (k - 4.0) * (k - 4.0));
      return std::max(0.0, 1.0 - r / 4.0);
    });
  const PatchView<double> volume = View(v, n, n, n);
  const TransferFunctionTable tf = Ramp();
  apv::PatchGrid patches(volume.cells, 4);
  patches.ComputeStatistics(volume);
  patches.ComputeVisibility([&](double lo, double hi) { return tf.RangeHasOpacity(lo, hi); });
  PreintegrationTable table;
  table.Build(tf, Improved(true), 1);
  const Compositor compositor(table);
  apv::RaySettings settings;
  settings.Sampling = apv::SamplingMethod::Uniform;
  settings.Step = 0.5;
  const apv::IndexRay ray{ { 4.0, 4.0, -1.0 }, { 0.0, 0.0, 1.0 } };

  apv::VolumeScene<double> scene{ volume, &patches, &compositor, settings };
  apv::RayCaster<double> plainCaster(scene);
  const apv::RayResult plain = plainCaster.Trace(ray, 0.0, 20.0);
  EXPECT_EQ(plain.GradientEvaluations, 0u);

  const ShadingModel off; // no lighting, no gradient opacity
  scene.Shading = &off;
  apv::RayCaster<double> offCaster(scene);
  const apv::RayResult unshaded = offCaster.Trace(ray, 0.0, 20.0);
  EXPECT_EQ(unshaded.GradientEvaluations, 0u);
  for (int c = 0; c < 4; ++c)
  {
    EXPECT_EQ(unshaded.RGBA[c], plain.RGBA[c]);
  }

  const ShadingModel lit = Headlit(true);
  scene.Shading = &lit;
  apv::RayCaster<double> litCaster(scene);
  const apv::RayResult shaded = litCaster.Trace(ray, 0.0, 20.0);
  // Only the samples inside the visible core (values above 0.3: within
  // 2.8 voxels of the centre) are shaded, out of the 19 on the ray.
  EXPECT_GT(shaded.GradientEvaluations, 8u);
  EXPECT_LT(shaded.GradientEvaluations, 15u);
  EXPECT_EQ(shaded.Samples, plain.Samples);
  EXPECT_EQ(shaded.RGBA[3], plain.RGBA[3]);
  EXPECT_NE(shaded.RGBA[0], plain.RGBA[0]);
}

} // namespace
