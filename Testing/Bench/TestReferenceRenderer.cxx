// The reference renderer (ReferenceRenderer.h) against closed forms: a slab
// of constant medium, a linear opacity ramp, a linear colour ramp; its
// midpoint rule is second order; the image of a small scene converges as
// h^2 when the step is halved.
#include "ReferenceRenderer.h"
#include "SceneFile.h"

#include "vtkCamera.h"
#include "vtkDoubleArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <unistd.h>

namespace
{
using apvReference::Emission;
using apvReference::Image;
using apvReference::IntegrateMidpoint;
using apvReference::RenderSettings;
using apvReference::TransferFunction;

/// A volume of 2 x 2 x nz points (or more along x, y) over [0, 2] x [0, 2]
/// x [0, thickness], with the value field(z) on each z plane.
vtkSmartPointer<vtkImageData> SlabVolume(
  int nz, double thickness, const std::function<double(double)>& field)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(3, 3, nz);
  image->SetSpacing(1.0, 1.0, thickness / (nz - 1));
  vtkNew<vtkDoubleArray> values;
  values->SetNumberOfTuples(9 * nz);
  for (int k = 0; k < nz; ++k)
  {
    for (int p = 0; p < 9; ++p)
    {
      values->SetValue(9 * k + p, field(k * thickness / (nz - 1)));
    }
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

/// A parallel camera looking down -z at the slab's middle, seeing
/// [0.5, 1.5]^2 of it: every ray crosses the whole thickness, from z = top
/// to z = 0.
void LookDown(vtkCamera* camera)
{
  camera->SetParallelProjection(true);
  camera->SetPosition(1.0, 1.0, 10.0);
  camera->SetFocalPoint(1.0, 1.0, 0.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetParallelScale(0.5);
  camera->SetClippingRange(1.0, 20.0);
}

Image RenderSlab(vtkImageData* volume, const TransferFunction& tf, double step, int size = 6)
{
  vtkNew<vtkCamera> camera;
  LookDown(camera);
  RenderSettings settings;
  settings.Width = size;
  settings.Height = size;
  settings.Step = step;
  settings.Threads = 2;
  return apvReference::Render(volume, tf, camera, settings);
}

TEST(ReferenceTransferFunction, PiecewiseLinearClampedExact)
{
  const TransferFunction tf({ { 0.0, 0.0 }, { 1.0, 0.5 }, { 1.0, 0.8 }, { 3.0, 1.0 } },
    { { -1.0, 0.0, 0.5, 2.0 }, { 1.0, 1.0, 0.5, -1.0 } }, 2.0);
  EXPECT_DOUBLE_EQ(tf.Opacity(-5.0), 0.0);
  EXPECT_DOUBLE_EQ(tf.Opacity(0.25), 0.125);
  EXPECT_DOUBLE_EQ(tf.Opacity(1.0), 0.8); // a step: the right value holds at it
  EXPECT_DOUBLE_EQ(tf.Opacity(2.0), 0.9);
  EXPECT_DOUBLE_EQ(tf.Opacity(9.0), apvReference::MaximumOpacity); // clamped below 1
  EXPECT_DOUBLE_EQ(tf.Extinction(9.0), 20.0 * std::log(2.0) / 2.0);
  EXPECT_DOUBLE_EQ(tf.Extinction(0.25), -std::log(1.0 - 0.125) / 2.0);
  const std::array<double, 3> c = tf.Color(0.0);
  EXPECT_DOUBLE_EQ(c[0], 0.5);
  EXPECT_DOUBLE_EQ(c[1], 0.5);
  EXPECT_DOUBLE_EQ(c[2], 0.5);
  const std::array<double, 3> low = tf.Color(-3.0), high = tf.Color(7.0);
  EXPECT_DOUBLE_EQ(low[2], 1.0); // 2.0 clamped to 1
  EXPECT_DOUBLE_EQ(high[0], 1.0);
  EXPECT_DOUBLE_EQ(high[2], 0.0); // -1.0 clamped to 0
  EXPECT_THROW(TransferFunction({}, { { 0, 0, 0, 0 } }, 1.0), std::invalid_argument);
  EXPECT_THROW(
    TransferFunction({ { 1, 0 }, { 0, 1 } }, { { 0, 0, 0, 0 } }, 1.0), std::invalid_argument);
  EXPECT_THROW(TransferFunction({ { 0, 0 } }, { { 0, 0, 0, 0 } }, 0.0), std::invalid_argument);
}

TEST(ReferenceIntegration, ConstantMediumIsExactAtAnyStep)
{
  const double tau = 0.8, length = 2.3;
  for (double step : { 0.1, 0.7, 5.0 })
  {
    const apvReference::RaySum sum = IntegrateMidpoint(
      [&](double) {
        return Emission{ tau, { 0.2, 0.5, 1.0 } };
      },
      1.0, 1.0 + length, step);
    const double a = 1.0 - std::exp(-tau * length);
    EXPECT_NEAR(sum.RGBA[3], a, 1e-14);
    EXPECT_NEAR(sum.RGBA[0], 0.2 * a, 1e-14);
    EXPECT_NEAR(sum.RGBA[2], a, 1e-14);
    EXPECT_EQ(sum.Samples, static_cast<std::int64_t>(std::ceil(length / step)));
  }
}

// c(t) = a + b t, constant tau: I = a (1 - e^{-tau L}) + b (1 - e^{-tau L} (1 + tau L)) / tau.
TEST(ReferenceIntegration, LinearColourClosedFormSecondOrder)
{
  const double tau = 1.3, length = 2.0, a = 0.9, b = -0.4;
  const double exact = a * (1.0 - std::exp(-tau * length)) +
    b * (1.0 - std::exp(-tau * length) * (1.0 + tau * length)) / tau;
  auto error = [&](double step)
  {
    const apvReference::RaySum sum = IntegrateMidpoint(
      [&](double t) {
        return Emission{ tau, { a + b * t, 0, 0 } };
      },
      0.0, length, step);
    return sum.RGBA[0] - exact;
  };
  EXPECT_NEAR(error(1e-3), 0.0, 1e-6);
  const double ratio = error(0.02) / error(0.01);
  EXPECT_NEAR(ratio, 4.0, 0.1) << "the midpoint rule is second order";
}

// tau(t) = a + b t, constant colour: A = 1 - exp(-(a L + b L^2 / 2)), RGB = c A.
// The midpoint rule integrates a linear tau exactly, so this holds at any step.
TEST(ReferenceIntegration, LinearExtinctionIsExactAtAnyStep)
{
  const double a = 0.2, b = 1.5, length = 1.7, c = 0.7;
  const double exact = 1.0 - std::exp(-(a * length + 0.5 * b * length * length));
  for (double step : { 1e-3, 0.05, 0.3, 1.0 })
  {
    const apvReference::RaySum sum = IntegrateMidpoint(
      [&](double t) {
        return Emission{ a + b * t, { c, c, c } };
      },
      0.0, length, step);
    EXPECT_NEAR(sum.RGBA[3], exact, 1e-12) << step;
    EXPECT_NEAR(sum.RGBA[1], c * exact, 1e-12) << step;
  }
}

/// A = 1 - exp(-(1/u) int_0^L -ln g(z) dz) with g = 1 - o linear in z from
/// g0 (z = 0) to g1 (z = L): int ln g = L / (g1 - g0) [g ln g - g]_{g0}^{g1}.
double RampAlpha(double o0, double o1, double length, double unit)
{
  const double g0 = 1.0 - o0, g1 = 1.0 - o1;
  auto G = [](double g) { return g * std::log(g) - g; };
  const double integralLog = length / (g1 - g0) * (G(g1) - G(g0));
  return 1.0 - std::exp(integralLog / unit);
}

TEST(ReferenceRender, SlabOfConstantMedium)
{
  // A = 1 - (1 - o)^(L / u), RGB = c A on every pixel.
  const double o = 0.3, unit = 0.7, thickness = 2.5;
  const std::array<double, 3> c = { 0.2, 0.5, 0.9 };
  const TransferFunction tf(
    { { 0.0, o }, { 1.0, o } }, { { 0.0, c[0], c[1], c[2] }, { 1.0, c[0], c[1], c[2] } }, unit);
  vtkSmartPointer<vtkImageData> volume = SlabVolume(3, thickness, [](double) { return 0.5; });
  const Image image = RenderSlab(volume, tf, thickness / 7.3);
  const double alpha = 1.0 - std::pow(1.0 - o, thickness / unit);
  for (int p = 0; p < image.Width * image.Height; ++p)
  {
    EXPECT_NEAR(image.RGBA[4 * p + 3], alpha, 1e-6);
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_NEAR(image.RGBA[4 * p + k], c[k] * alpha, 1e-6);
    }
  }
}

TEST(ReferenceRender, LinearOpacityRampClosedFormSecondOrder)
{
  // The field s = z / L, opacity linear in s from o0 to o1, constant colour.
  const double o0 = 0.05, o1 = 0.6, unit = 0.5, thickness = 1.5;
  const TransferFunction tf(
    { { 0.0, o0 }, { 1.0, o1 } }, { { 0.0, 0.3, 0.6, 0.9 }, { 1.0, 0.3, 0.6, 0.9 } }, unit);
  vtkSmartPointer<vtkImageData> volume =
    SlabVolume(4, thickness, [&](double z) { return z / thickness; });
  const double exact = RampAlpha(o0, o1, thickness, unit);
  const Image fine = RenderSlab(volume, tf, thickness / 1000.0, 4);
  for (int p = 0; p < fine.Width * fine.Height; ++p)
  {
    EXPECT_NEAR(fine.RGBA[4 * p + 3], exact, 1e-6);
    EXPECT_NEAR(fine.RGBA[4 * p + 1], 0.6 * exact, 1e-6);
  }
  const double coarse = RenderSlab(volume, tf, thickness / 10.0, 2).RGBA[3] - exact;
  const double half = RenderSlab(volume, tf, thickness / 20.0, 2).RGBA[3] - exact;
  EXPECT_NEAR(coarse / half, 4.0, 0.2) << coarse << " " << half;
}

TEST(ReferenceRender, LinearColourRampThroughTheVolume)
{
  // The field s = z / L, constant opacity, colour linear in s: the ray goes
  // from z = L (s = 1) down to z = 0, so c(t) = c1 + (c0 - c1) t / L.
  const double o = 0.25, unit = 0.4, thickness = 1.2, c0 = 0.1, c1 = 0.9;
  const TransferFunction tf(
    { { 0.0, o }, { 1.0, o } }, { { 0.0, c0, c0, c0 }, { 1.0, c1, c1, c1 } }, unit);
  vtkSmartPointer<vtkImageData> volume =
    SlabVolume(5, thickness, [&](double z) { return z / thickness; });
  const double tau = -std::log(1.0 - o) / unit, a = c1, b = (c0 - c1) / thickness;
  const double exact = a * (1.0 - std::exp(-tau * thickness)) +
    b * (1.0 - std::exp(-tau * thickness) * (1.0 + tau * thickness)) / tau;
  const Image image = RenderSlab(volume, tf, thickness / 1000.0, 4);
  for (int p = 0; p < image.Width * image.Height; ++p)
  {
    EXPECT_NEAR(image.RGBA[4 * p], exact, 1e-6);
  }
}

TEST(ReferenceRender, RaysMissingTheBoxStayEmpty)
{
  // The view [0.5, 1.5]^2 moved to x in [2.5, 3.5]: outside the box.
  const TransferFunction tf({ { 0.0, 0.5 } }, { { 0.0, 1, 1, 1 } }, 1.0);
  vtkSmartPointer<vtkImageData> volume = SlabVolume(3, 1.0, [](double) { return 0.0; });
  vtkNew<vtkCamera> camera;
  LookDown(camera);
  camera->SetPosition(3.0, 1.0, 10.0);
  camera->SetFocalPoint(3.0, 1.0, 0.0);
  RenderSettings settings;
  settings.Width = settings.Height = 4;
  settings.Step = 0.1;
  const Image image = apvReference::Render(volume, tf, camera, settings);
  for (double v : image.RGBA)
  {
    EXPECT_EQ(v, 0.0);
  }
  EXPECT_EQ(image.Samples, 0);
}

TEST(ReferenceRender, ClipToBox)
{
  double t0, t1;
  ASSERT_TRUE(apvReference::ClipToBox(
    { -1.0, 0.5, 0.5 }, { 1.0, 0.0, 0.0 }, { 0, 0, 0 }, { 2, 1, 1 }, 0.0, 10.0, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 1.0);
  EXPECT_DOUBLE_EQ(t1, 3.0);
  ASSERT_TRUE(apvReference::ClipToBox(
    { -1.0, 0.5, 0.5 }, { 1.0, 0.0, 0.0 }, { 0, 0, 0 }, { 2, 1, 1 }, 0.0, 2.0, t0, t1));
  EXPECT_DOUBLE_EQ(t1, 2.0); // the far plane cuts the ray
  EXPECT_FALSE(apvReference::ClipToBox(
    { -1.0, 1.5, 0.5 }, { 1.0, 0.0, 0.0 }, { 0, 0, 0 }, { 2, 1, 1 }, 0.0, 10.0, t0, t1));
}

TEST(ReferenceRender, RejectsARotatedGrid)
{
  const TransferFunction tf({ { 0.0, 0.5 } }, { { 0.0, 1, 1, 1 } }, 1.0);
  vtkSmartPointer<vtkImageData> volume = SlabVolume(3, 1.0, [](double) { return 0.0; });
  volume->SetDirectionMatrix(0, 1, 0, 1, 0, 0, 0, 0, 1);
  vtkNew<vtkCamera> camera;
  LookDown(camera);
  RenderSettings settings;
  settings.Width = settings.Height = 2;
  settings.Step = 0.1;
  EXPECT_THROW(apvReference::Render(volume, tf, camera, settings), std::invalid_argument);
}

// The image of a small Marschner-Lobb scene (perspective, many cells,
// kinks of the transfer function): the RMS change from h to h/2 is about 4
// times the change from h/2 to h/4.
TEST(ReferenceRender, SmallSceneConvergesAsStepSquared)
{
  const std::string path = (std::filesystem::temp_directory_path() /
    ("apv-reference-ml-" + std::to_string(getpid()) + ".json"))
                             .string();
  {
    std::ofstream f(path);
    f << R"({"volume": {"format": "marschner-lobb", "dims": [25, 25, 25], "type": "float32"},
      "image_size": [20, 20],
      "camera": {"position": [-2.8666, -4.7777, 3.5037], "focal_point": [0, 0, 0],
        "view_up": [0, 0, 1], "view_angle": 30, "clipping_range": [4.5, 8.7]},
      "transfer_function": {"scalar_opacity_unit_distance": 0.05,
        "opacity_points": [[0.0, 0.0], [0.42, 0.0], [0.5, 0.15], [0.58, 0.0], [0.9, 0.03]],
        "color_points": [[0.0, 0.1, 0.2, 0.9], [0.5, 0.95, 0.9, 0.8], [1.0, 0.9, 0.2, 0.1]]}})";
  }
  const apvScenes::SceneDescription scene = apvScenes::ReadSceneFile(path);
  std::remove(path.c_str());
  vtkSmartPointer<vtkImageData> volume = apvScenes::ReadVolume(scene.Volume);
  const TransferFunction tf = TransferFunction::FromScene(scene.TransferFunction);
  vtkNew<vtkCamera> camera;
  apvScenes::ApplyCamera(scene.Camera, camera);
  RenderSettings settings;
  settings.Width = scene.ImageSize[0];
  settings.Height = scene.ImageSize[1];
  settings.Threads = 2;
  const double voxel = 2.0 / 24.0;
  std::vector<Image> images;
  for (double fraction : { 0.25, 0.125, 0.0625 })
  {
    settings.Step = fraction * voxel;
    images.push_back(apvReference::Render(volume, tf, camera, settings));
  }
  const double first = apvReference::CompareRGB(images[0], images[1]).RMS;
  const double second = apvReference::CompareRGB(images[1], images[2]).RMS;
  std::cout << "RMS change 1/4 -> 1/8 voxel: " << first << ", 1/8 -> 1/16: " << second << ", ratio "
            << first / second << "\n";
  EXPECT_GT(first, 0.0);
  EXPECT_GT(first / second, 3.0);
  EXPECT_LT(first / second, 5.0);
}

} // namespace

namespace
{
// A slab whose values fall with z (the camera looks down -z from above): its
// normal, the negative gradient, faces the camera and the headlight.
TEST(ReferenceLighting, AHeadlitSlabEmitsItsLitColour)
{
  const vtkSmartPointer<vtkImageData> volume =
    SlabVolume(9, 4.0, [](double z) { return 100.0 - 10.0 * z; });
  const TransferFunction tf(
    { { 0.0, 0.3 }, { 200.0, 0.3 } }, { { 0.0, 0.2, 0.4, 0.8 }, { 200.0, 0.2, 0.4, 0.8 } }, 1.0);
  vtkNew<vtkCamera> camera;
  LookDown(camera);
  RenderSettings settings;
  settings.Width = settings.Height = 4;
  settings.Step = 0.05;
  settings.Threads = 1;
  const Image plain = apvReference::Render(volume, tf, camera, settings);
  apvScenes::TransferFunctionDescription d;
  d.Shade = true;
  d.Ambient = 0.1;
  d.Diffuse = 0.6;
  d.Specular = 0.25;
  d.SpecularPower = 7.0;
  const apvReference::Lighting lighting = apvReference::Lighting::FromScene(d, camera);
  const Image lit = apvReference::Render(volume, tf, camera, settings, lighting);
  // n.l = n.h = 1 everywhere: colour c (Ka + Kd) + Ks, the same opacity.
  for (std::size_t p = 0; p < plain.RGBA.size() / 4; ++p)
  {
    const double a = plain.RGBA[4 * p + 3];
    ASSERT_GT(a, 0.5);
    EXPECT_DOUBLE_EQ(lit.RGBA[4 * p + 3], a);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(lit.RGBA[4 * p + c], plain.RGBA[4 * p + c] * 0.7 + 0.25 * a, 1e-12);
    }
  }
  // Gradient opacity: |g| = 10 per voxel of 0.5 (z spacing; mean spacing
  // 5/6), a factor of 1/4 on the extinction at 10 * 5/6 per mean voxel.
  apvScenes::TransferFunctionDescription go;
  go.GradientOpacityPoints = { { 0.0, 0.0 }, { 4.0 * 10.0 * 5.0 / 6.0, 1.0 } };
  const Image faint = apvReference::Render(
    volume, tf, camera, settings, apvReference::Lighting::FromScene(go, camera));
  const double tau = -std::log(0.7), thickness = 4.0;
  EXPECT_NEAR(faint.RGBA[3], 1.0 - std::exp(-0.25 * tau * thickness), 1e-9);
  EXPECT_NEAR(plain.RGBA[3], 1.0 - std::exp(-tau * thickness), 1e-9);
}
} // namespace
