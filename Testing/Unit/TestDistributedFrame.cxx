// A distributed frame, with its ranks simulated in one process: the
// messages of each phase are handed from rank to rank by the test.
#include "DistributedFrame.h"
#include "ImageCaster.h"
#include "ImageCompositing.h"
#include "RayCaster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace
{

// A smooth field with structure at several scales, over `points` points.
struct Volume
{
  std::array<int, 3> Points;
  std::vector<float> Values;
  std::array<std::ptrdiff_t, 3> Strides() const
  {
    return { 1, this->Points[0], std::ptrdiff_t(this->Points[0]) * this->Points[1] };
  }
  std::array<int, 3> Cells() const
  {
    return { this->Points[0] - 1, this->Points[1] - 1, this->Points[2] - 1 };
  }
  apv::PatchView<float> View() const
  {
    return { this->Values.data(), this->Strides(), this->Cells() };
  }
};

Volume Waves(std::array<int, 3> points)
{
  Volume v{ points, {} };
  v.Values.resize(std::size_t(points[0]) * points[1] * points[2]);
  std::size_t n = 0;
  for (int k = 0; k < points[2]; ++k)
  {
    for (int j = 0; j < points[1]; ++j)
    {
      for (int i = 0; i < points[0]; ++i)
      {
        v.Values[n++] = static_cast<float>(0.5 +
          0.25 * std::sin(0.37 * i + 0.11 * j) * std::cos(0.23 * k - 0.19 * i) +
          0.2 * std::sin(0.05 * (i + 2 * j + 3 * k)));
      }
    }
  }
  return v;
}

// A block is a copy of its points, as a process that read it would hold.
struct Block
{
  std::array<int, 3> Offset;
  Volume Points;
  std::unique_ptr<apv::PatchGrid> Patches;
};

// Cuts the volume at the given planes (point indices, both ends included)
// per axis; neighbouring blocks share the point layer of their face.
std::vector<Block> Cut(const Volume& whole, const std::array<std::vector<int>, 3>& planes,
  int patchSize, const apv::TransferFunctionTable& tf)
{
  std::vector<Block> blocks;
  for (std::size_t bk = 0; bk + 1 < planes[2].size(); ++bk)
  {
    for (std::size_t bj = 0; bj + 1 < planes[1].size(); ++bj)
    {
      for (std::size_t bi = 0; bi + 1 < planes[0].size(); ++bi)
      {
        Block b;
        const std::array<std::size_t, 3> index = { bi, bj, bk };
        std::array<int, 3> points;
        std::array<bool, 3> shared;
        for (int a = 0; a < 3; ++a)
        {
          b.Offset[a] = planes[a][index[a]];
          points[a] = planes[a][index[a] + 1] - b.Offset[a] + 1;
          shared[a] = index[a] + 2 < planes[a].size();
        }
        b.Points.Points = points;
        for (int k = 0; k < points[2]; ++k)
        {
          for (int j = 0; j < points[1]; ++j)
          {
            for (int i = 0; i < points[0]; ++i)
            {
              b.Points.Values.push_back(
                whole.Values[(std::size_t(k + b.Offset[2]) * whole.Points[1] + (j + b.Offset[1])) *
                    whole.Points[0] +
                  (i + b.Offset[0])]);
            }
          }
        }
        b.Patches.reset(new apv::PatchGrid(b.Points.Cells(), patchSize));
        b.Patches->ComputeStatistics(b.Points.View());
        b.Patches->ComputeVisibility(
          [&tf](double lo, double hi) { return tf.RangeHasOpacity(lo, hi); });
        b.Patches->SetSharedUpperFaces(shared);
        blocks.push_back(std::move(b));
      }
    }
  }
  return blocks;
}

apv::TransferFunctionTable Ramp(double opacityScale)
{
  const int n = 128;
  std::vector<std::array<double, 3>> colors(n);
  std::vector<double> opacities(n);
  for (int k = 0; k < n; ++k)
  {
    const double s = k / double(n - 1);
    colors[k] = { s, 0.5 * (1.0 - s) + 0.2, 1.0 - s };
    // Transparent below 0.35: some patches are invisible, and runs break.
    opacities[k] = s < 0.35 ? 0.0 : std::min(1.0, opacityScale * (s - 0.35));
  }
  return apv::TransferFunctionTable(colors, opacities, 0.0, 1.0, 1.0);
}

apv::Matrix4 Multiply(const apv::Matrix4& a, const apv::Matrix4& b)
{
  apv::Matrix4 m{};
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      for (int k = 0; k < 4; ++k)
      {
        m[4 * i + j] += a[4 * i + k] * b[4 * k + j];
      }
    }
  }
  return m;
}

// Gauss-Jordan with partial pivoting; the test's matrices are well
// conditioned.
apv::Matrix4 Invert(apv::Matrix4 a)
{
  apv::Matrix4 inv{};
  for (int i = 0; i < 4; ++i)
  {
    inv[5 * i] = 1.0;
  }
  for (int c = 0; c < 4; ++c)
  {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
    {
      if (std::fabs(a[4 * r + c]) > std::fabs(a[4 * pivot + c]))
      {
        pivot = r;
      }
    }
    for (int j = 0; j < 4; ++j)
    {
      std::swap(a[4 * c + j], a[4 * pivot + j]);
      std::swap(inv[4 * c + j], inv[4 * pivot + j]);
    }
    const double d = a[5 * c];
    for (int j = 0; j < 4; ++j)
    {
      a[4 * c + j] /= d;
      inv[4 * c + j] /= d;
    }
    for (int r = 0; r < 4; ++r)
    {
      if (r != c)
      {
        const double f = a[4 * r + c];
        for (int j = 0; j < 4; ++j)
        {
          a[4 * r + j] -= f * a[4 * c + j];
          inv[4 * r + j] -= f * inv[4 * c + j];
        }
      }
    }
  }
  return inv;
}

// A perspective view of the box [0, extent] from an oblique direction
// (world = index space): rays cross every kind of block face.
apv::Matrix4 ObliqueIndexToNDC(const std::array<int, 3>& extent, int width, int height)
{
  const std::array<double, 3> centre = { 0.5 * extent[0], 0.5 * extent[1], 0.5 * extent[2] };
  const std::array<double, 3> eye = { centre[0] + 50.0, centre[1] + 35.0, centre[2] + 60.0 };
  std::array<double, 3> f, s, u;
  double n = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    f[a] = centre[a] - eye[a];
    n += f[a] * f[a];
  }
  for (int a = 0; a < 3; ++a)
  {
    f[a] /= std::sqrt(n);
  }
  const std::array<double, 3> up = { 0.0, 1.0, 0.0 };
  s = { f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0] };
  n = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (double& c : s)
  {
    c /= n;
  }
  u = { s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0] };
  const apv::Matrix4 view = { s[0], s[1], s[2], -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]),
    u[0], u[1], u[2], -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]), -f[0], -f[1], -f[2],
    f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2], 0.0, 0.0, 0.0, 1.0 };
  const double nearPlane = 40.0, farPlane = 140.0, t = std::tan(0.5 * 0.6);
  const double aspect = double(width) / height;
  const apv::Matrix4 projection = { 1.0 / (aspect * t), 0.0, 0.0, 0.0, 0.0, 1.0 / t, 0.0, 0.0, 0.0,
    0.0, -(farPlane + nearPlane) / (farPlane - nearPlane),
    -2.0 * farPlane * nearPlane / (farPlane - nearPlane), 0.0, 0.0, -1.0, 0.0 };
  return Multiply(projection, view);
}

apv::CameraRays Oblique(const std::array<int, 3>& extent, int width, int height)
{
  const apv::Matrix4 indexToNDC = ObliqueIndexToNDC(extent, width, height);
  const apv::Matrix4 ndcToIndex = Invert(indexToNDC);
  return apv::CameraRays(ndcToIndex, ndcToIndex, indexToNDC, width, height);
}

// An orthographic view down -z of the box [0, extent]: one pixel per two
// index units, pixel x's centre on the plane x = 2 x (and so for y), the
// planes of the blocks' shared faces included.
apv::CameraRays DownTheZAxis(const std::array<int, 3>& extent)
{
  const int width = extent[0] / 2, height = extent[1] / 2;
  // index = ((ndc + 1) / 2) * extent - 1 in x and y; z from extent + 1
  // (near) to -1 (far).
  const double depth = extent[2] + 2.0;
  const apv::Matrix4 ndcToIndex = { 0.5 * extent[0], 0.0, 0.0, 0.5 * extent[0] - 1.0, 0.0,
    0.5 * extent[1], 0.0, 0.5 * extent[1] - 1.0, 0.0, 0.0, -0.5 * depth, 0.5 * extent[2], 0.0, 0.0,
    0.0, 1.0 };
  const apv::Matrix4 indexToNDC = Invert(ndcToIndex);
  return apv::CameraRays(ndcToIndex, ndcToIndex, indexToNDC, width, height);
}

struct Scene
{
  Volume Whole = Waves({ 33, 29, 25 });
  apv::TransferFunctionTable TF = Ramp(2.0);
  apv::PreintegrationTable Table;
  std::unique_ptr<apv::Compositor> Composite;
  apv::RaySettings Settings;

  Scene(apv::SamplingMethod method, double termination)
  {
    apv::PreintegrationSettings table;
    table.NormalisationLength = 60.0;
    this->Table.Build(this->TF, table, 1);
    apv::CompositorSettings compositing;
    compositing.TerminationOpacity = termination;
    this->Settings.Sampling = method;
    this->Settings.Step = 0.5;
    this->Settings.Tolerances.TransferFunction = &this->TF;
    this->Settings.Tolerances.Error = 1e-3;
    if (method == apv::SamplingMethod::Uniform)
    {
      compositing.FixedLength = this->Settings.Step;
    }
    this->Composite.reset(new apv::Compositor(this->Table, compositing));
  }

  // Blocks of unequal sizes, 3 x 2 x 2 = 12 of them (not a multiple of 5 or 8).
  std::vector<Block> Blocks(int patchSize = 8) const
  {
    return Cut(this->Whole,
      { std::vector<int>{ 0, 9, 21, 32 }, std::vector<int>{ 0, 13, 28 },
        std::vector<int>{ 0, 10, 24 } },
      patchSize, this->TF);
  }
};

// A block's points with one more layer beyond each face where the volume
// goes on, as the adapter's ghost exchange leaves them (the block's point
// (0, 0, 0) at Low of Points).
struct GhostedBlock
{
  Volume Points;
  std::array<int, 3> Low;
};

GhostedBlock Ghost(const Volume& whole, const Block& b)
{
  GhostedBlock g;
  std::array<int, 3> first, last;
  for (int a = 0; a < 3; ++a)
  {
    g.Low[a] = b.Offset[a] > 0 ? 1 : 0;
    first[a] = b.Offset[a] - g.Low[a];
    last[a] = std::min(b.Offset[a] + b.Points.Points[a], whole.Points[a] - 1);
    g.Points.Points[a] = last[a] - first[a] + 1;
  }
  for (int k = first[2]; k <= last[2]; ++k)
  {
    for (int j = first[1]; j <= last[1]; ++j)
    {
      for (int i = first[0]; i <= last[0]; ++i)
      {
        g.Points.Values.push_back(
          whole.Values[(std::size_t(k) * whole.Points[1] + j) * whole.Points[0] + i]);
      }
    }
  }
  return g;
}

// Light from above and to the side, specular highlights included: shades
// that change with every component of the gradient.
apv::ShadingModel Lit()
{
  apv::ShadingModel model;
  model.Shade = true;
  model.Ambient = 0.2;
  model.Diffuse = 0.7;
  model.Specular = 0.4;
  model.SpecularPower = 20.0;
  apv::DirectionalLight light;
  const double n = std::sqrt(0.3 * 0.3 + 0.5 * 0.5 + 0.8 * 0.8);
  light.ToLight = { 0.3 / n, 0.5 / n, 0.8 / n };
  model.Lights = { light };
  return model;
}

// Blocks cut only in x and y (at x = 8, 20 and y = 12, multiples of their
// patch size 4), whole along z: rays straight down z cross no face.
std::vector<Block> Columns(const Scene& setup)
{
  return Cut(setup.Whole,
    { std::vector<int>{ 0, 8, 20, 32 }, std::vector<int>{ 0, 12, 28 }, std::vector<int>{ 0, 24 } },
    4, setup.TF);
}

// Runs the frame on `ranks` simulated processes, blocks dealt round robin;
// shaded by `shading` when given, the gradients read from `ghosts` (one per
// block) when given.
apv::FrameImage RenderOn(int ranks, const std::vector<Block>& blocks, const apv::CameraRays& rays,
  const Scene& setup, apv::PackageMode mode, apv::FrameStatistics* total = nullptr,
  const apv::DistributedFrame::RayStops& stops = {}, const apv::ShadingModel* shading = nullptr,
  const std::vector<GhostedBlock>* ghosts = nullptr)
{
  const apv::Footprint whole = rays.Cover({ 0.0, 0.0, 0.0 },
    { double(setup.Whole.Cells()[0]), double(setup.Whole.Cells()[1]),
      double(setup.Whole.Cells()[2]) });
  apv::DistributedFrame frame(rays, whole.Pixels, 8, setup.Settings, *setup.Composite, mode);
  frame.SetRayStops(stops);
  frame.SetShading(shading);
  std::vector<std::vector<std::vector<std::uint8_t>>> sent(ranks);
  apv::FrameStatistics stats;
  for (int r = 0; r < ranks; ++r)
  {
    std::vector<apv::VolumeBlock<float>> mine;
    for (std::size_t b = r; b < blocks.size(); b += ranks)
    {
      mine.push_back({ blocks[b].Points.View(), blocks[b].Offset, blocks[b].Patches.get() });
      if (ghosts)
      {
        mine.back().GradientPoints = (*ghosts)[b].Points.View();
        mine.back().GradientOffset = (*ghosts)[b].Low;
      }
    }
    sent[r] = frame.SampleBlocks(mine, ranks, stats);
    EXPECT_EQ(sent[r].size(), std::size_t(ranks));
  }
  std::vector<std::vector<std::uint8_t>> tiles(ranks);
  for (int r = 0; r < ranks; ++r)
  {
    std::vector<std::vector<std::uint8_t>> incoming(ranks);
    for (int from = 0; from < ranks; ++from)
    {
      incoming[from] = sent[from][r];
    }
    tiles[r] = frame.CompositeTiles(incoming, r, ranks);
  }
  apv::FrameImage image;
  frame.Assemble(tiles, image);
  if (total)
  {
    *total = stats;
  }
  return image;
}

// The single-process render of the whole volume, one ray at a time.
apv::FrameImage RenderWhole(const apv::CameraRays& rays, const Scene& setup, int patchSize = 8,
  const std::function<double(int, int)>& stop = {}, const apv::ShadingModel* shading = nullptr)
{
  apv::PatchGrid patches(setup.Whole.Cells(), patchSize);
  patches.ComputeStatistics(setup.Whole.View());
  patches.ComputeVisibility(
    [&setup](double lo, double hi) { return setup.TF.RangeHasOpacity(lo, hi); });
  const apv::VolumeScene<float> scene{ setup.Whole.View(), &patches, setup.Composite.get(),
    setup.Settings, shading };
  apv::RayCaster<float> caster(scene);
  apv::FrameImage image;
  image.Reset(rays.GetWidth(), rays.GetHeight());
  for (int y = 0; y < rays.GetHeight(); ++y)
  {
    for (int x = 0; x < rays.GetWidth(); ++x)
    {
      apv::IndexRay ray;
      double length;
      if (rays.Ray(x, y, ray, length))
      {
        const apv::RayResult r =
          caster.Trace(ray, 0.0, stop ? std::min(length, stop(x, y)) : length);
        const std::size_t p = std::size_t(y) * rays.GetWidth() + x;
        std::copy(r.RGBA.begin(), r.RGBA.end(), image.RGBA.begin() + 4 * p);
      }
    }
  }
  return image;
}

double MaxDifference(const apv::FrameImage& a, const apv::FrameImage& b)
{
  EXPECT_EQ(a.RGBA.size(), b.RGBA.size());
  double d = 0.0;
  for (std::size_t i = 0; i < std::min(a.RGBA.size(), b.RGBA.size()); ++i)
  {
    d = std::max(d, double(std::fabs(a.RGBA[i] - b.RGBA[i])));
  }
  return d;
}

double MaxAlpha(const apv::FrameImage& a)
{
  double m = 0.0;
  for (std::size_t i = 3; i < a.RGBA.size(); i += 4)
  {
    m = std::max(m, double(a.RGBA[i]));
  }
  return m;
}

struct Case
{
  apv::SamplingMethod Method;
  apv::PackageMode Mode;
};

class DistributedFrameAtEveryProcessCount : public ::testing::TestWithParam<Case>
{
};

} // namespace

// The same blocks, dealt to 1, 2, 3, 4, 5 and 8 processes (with 12 blocks,
// some hold two, some one; none with 13), give the same image.
TEST_P(DistributedFrameAtEveryProcessCount, GivesTheSameImage)
{
  const Scene setup(GetParam().Method, apv::defaults::TerminationOpacity);
  const std::vector<Block> blocks = setup.Blocks();
  const apv::CameraRays rays = Oblique(setup.Whole.Cells(), 96, 80);
  const apv::FrameImage one = RenderOn(1, blocks, rays, setup, GetParam().Mode);
  ASSERT_GT(MaxAlpha(one), 0.3) << "the scene must show something";
  for (int ranks : { 2, 3, 4, 5, 8, 13 })
  {
    const apv::FrameImage many = RenderOn(ranks, blocks, rays, setup, GetParam().Mode);
    // Issue 12: within 1e-6 at every process count (measured: float rounding).
    const double d = MaxDifference(one, many);
    RecordProperty("max_difference_" + std::to_string(ranks), std::to_string(d));
    std::printf("%d processes: max difference %.3g\n", ranks, d);
    EXPECT_LE(d, 1e-6) << ranks << " processes";
    EXPECT_EQ(one.SampleCount, many.SampleCount) << ranks << " processes";
  }
}

INSTANTIATE_TEST_SUITE_P(SamplingAndPackages, DistributedFrameAtEveryProcessCount,
  ::testing::Values(Case{ apv::SamplingMethod::Uniform, apv::PackageMode::Samples },
    Case{ apv::SamplingMethod::Uniform, apv::PackageMode::Fragments },
    Case{ apv::SamplingMethod::Adaptive, apv::PackageMode::Samples },
    Case{ apv::SamplingMethod::Adaptive, apv::PackageMode::Fragments }));

// Without early termination, fragments composite to the samples' image:
// front-to-back compositing is associative.
TEST(DistributedFrame, FragmentsEqualSamplesWithoutTermination)
{
  for (apv::SamplingMethod method : { apv::SamplingMethod::Uniform, apv::SamplingMethod::Adaptive })
  {
    const Scene setup(method, 2.0);
    const std::vector<Block> blocks = setup.Blocks();
    const apv::CameraRays rays = Oblique(setup.Whole.Cells(), 64, 48);
    apv::FrameStatistics samples, fragments;
    const apv::FrameImage a = RenderOn(3, blocks, rays, setup, apv::PackageMode::Samples, &samples);
    const apv::FrameImage b =
      RenderOn(3, blocks, rays, setup, apv::PackageMode::Fragments, &fragments);
    EXPECT_LE(MaxDifference(a, b), 1e-5);
    // A fragment (40 bytes) replaces a package of at least two samples
    // (8 + 32 bytes or more).
    EXPECT_LT(fragments.BytesSent, samples.BytesSent);
    EXPECT_EQ(samples.Samples, fragments.Samples);
  }
}

// Seen straight down z, through blocks cut only in x and y on multiples of
// the patch size, no ray crosses a face: the distributed image is the
// whole volume's, to rounding. The pixels on x = 8, 20 and y = 12 run
// inside a shared face: sampled by both blocks, they would come out more
// opaque; by neither, transparent.
TEST(DistributedFrame, ARayInsideASharedFaceIsSampledOnce)
{
  for (apv::SamplingMethod method : { apv::SamplingMethod::Uniform, apv::SamplingMethod::Adaptive })
  {
    const Scene setup(method, apv::defaults::TerminationOpacity);
    const std::vector<Block> blocks = Columns(setup);
    const apv::CameraRays rays = DownTheZAxis({ 32, 28, 24 });
    apv::IndexRay ray;
    double length;
    ASSERT_TRUE(rays.Ray(4, 6, ray, length));
    ASSERT_EQ(ray.origin[0], 8.0);
    ASSERT_EQ(ray.origin[1], 12.0);
    ASSERT_EQ(ray.direction[0], 0.0);
    ASSERT_EQ(ray.direction[1], 0.0);
    const apv::FrameImage whole = RenderWhole(rays, setup, 4);
    ASSERT_GT(MaxAlpha(whole), 0.3);
    for (int ranks : { 1, 2, 5 })
    {
      const apv::FrameImage distributed =
        RenderOn(ranks, blocks, rays, setup, apv::PackageMode::Samples);
      EXPECT_LE(MaxDifference(whole, distributed), 1e-6) << ranks << " processes";
      for (int x : { 4, 10 })
      {
        for (int y = 0; y < rays.GetHeight(); ++y)
        {
          const std::size_t p = std::size_t(y) * rays.GetWidth() + x;
          EXPECT_NEAR(distributed.RGBA[4 * p + 3], whole.RGBA[4 * p + 3], 1e-6)
            << "pixel " << x << ", " << y;
        }
      }
    }
  }
}

// Shaded, a block reads its gradients with the ghost layers beyond its
// faces: its central differences there are the whole volume's. Seen
// straight down z through blocks cut only in x and y (no ray crosses a
// face), the lit image is the whole volume's to rounding; without the
// ghost layers (one-sided differences at the faces) it is not.
TEST(DistributedFrame, ShadedBlocksReadTheirGradientsAcrossFaces)
{
  for (apv::SamplingMethod method : { apv::SamplingMethod::Uniform, apv::SamplingMethod::Adaptive })
  {
    const Scene setup(method, apv::defaults::TerminationOpacity);
    const std::vector<Block> blocks = Columns(setup);
    std::vector<GhostedBlock> ghosts;
    for (const Block& b : blocks)
    {
      ghosts.push_back(Ghost(setup.Whole, b));
    }
    const apv::CameraRays rays = DownTheZAxis({ 32, 28, 24 });
    const apv::ShadingModel lit = Lit();
    const apv::FrameImage unshaded = RenderWhole(rays, setup, 4);
    const apv::FrameImage whole = RenderWhole(rays, setup, 4, {}, &lit);
    ASSERT_GT(MaxDifference(whole, unshaded), 0.05) << "the light must show";
    for (int ranks : { 1, 2, 5 })
    {
      apv::FrameStatistics stats;
      const apv::FrameImage ghosted = RenderOn(
        ranks, blocks, rays, setup, apv::PackageMode::Fragments, &stats, {}, &lit, &ghosts);
      const double withGhosts = MaxDifference(whole, ghosted);
      EXPECT_LE(withGhosts, 1e-6) << ranks << " processes";
      EXPECT_GT(stats.GradientEvaluations, 0u);
      const apv::FrameImage oneSided =
        RenderOn(ranks, blocks, rays, setup, apv::PackageMode::Fragments, nullptr, {}, &lit);
      const double withoutGhosts = MaxDifference(whole, oneSided);
      std::printf("%d processes: max difference %.3g with ghost layers, %.3g without\n", ranks,
        withGhosts, withoutGhosts);
      EXPECT_GT(withoutGhosts, 0.05) << ranks << " processes";
    }
    // A shade needs the block's gradients: only fragments carry it.
    apv::DistributedFrame samples(
      rays, { 0, 0, 16, 14 }, 8, setup.Settings, *setup.Composite, apv::PackageMode::Samples);
    EXPECT_THROW(samples.SetShading(&lit), std::invalid_argument);
    EXPECT_NO_THROW(samples.SetShading(nullptr));
  }
}

// Across block faces the frame samples the faces; the image stays within
// the sampler's discretisation error of the whole volume's.
TEST(DistributedFrame, StaysCloseToTheWholeVolumeAcrossFaces)
{
  for (apv::SamplingMethod method : { apv::SamplingMethod::Uniform, apv::SamplingMethod::Adaptive })
  {
    const Scene setup(method, apv::defaults::TerminationOpacity);
    const std::vector<Block> blocks = setup.Blocks();
    const apv::CameraRays rays = Oblique(setup.Whole.Cells(), 96, 80);
    const apv::FrameImage whole = RenderWhole(rays, setup);
    const apv::FrameImage distributed = RenderOn(3, blocks, rays, setup, apv::PackageMode::Samples);
    double sum = 0.0;
    for (std::size_t i = 0; i < whole.RGBA.size(); ++i)
    {
      sum += (whole.RGBA[i] - distributed.RGBA[i]) * double(whole.RGBA[i] - distributed.RGBA[i]);
    }
    const double rms = std::sqrt(sum / whole.RGBA.size());
    RecordProperty(
      method == apv::SamplingMethod::Uniform ? "uniform_rms" : "adaptive_rms", std::to_string(rms));
    EXPECT_LE(MaxDifference(whole, distributed), 5e-3);
    EXPECT_LE(rms, 1e-4);
  }
}

// Opaque geometry: rays stop where the stops say (a surface half way along
// the rays of the left half of the image, none on the right), at every
// process count, as one process stopping its rays there; pixels without a
// stop are those of the frame without stops, exactly.
TEST(DistributedFrame, RaysStopWhereTheStopsSay)
{
  const Scene setup(apv::SamplingMethod::Adaptive, apv::defaults::TerminationOpacity);
  const std::vector<Block> blocks = setup.Blocks();
  const apv::CameraRays rays = Oblique(setup.Whole.Cells(), 96, 80);
  const int middle = 48;
  auto stopAt = [&rays, middle](int x, int y)
  {
    apv::IndexRay ray;
    double length = 0.0;
    return x < middle && rays.Ray(x, y, ray, length) ? 0.5 * length
                                                     : std::numeric_limits<double>::infinity();
  };
  // Over a part of the image only: pixels outside it are not stopped.
  apv::DistributedFrame::RayStops stops;
  stops.Pixels = { 4, 2, 90, 78 };
  for (int y = stops.Pixels.Y0; y < stops.Pixels.Y1; ++y)
  {
    for (int x = stops.Pixels.X0; x < stops.Pixels.X1; ++x)
    {
      stops.Distance.push_back(stopAt(x, y));
    }
  }
  auto stopInside = [&](int x, int y)
  {
    const apv::PixelRect& r = stops.Pixels;
    return x >= r.X0 && x < r.X1 && y >= r.Y0 && y < r.Y1 ? stopAt(x, y)
                                                          : std::numeric_limits<double>::infinity();
  };
  const apv::FrameImage free = RenderOn(1, blocks, rays, setup, apv::PackageMode::Samples);
  const apv::FrameImage one =
    RenderOn(1, blocks, rays, setup, apv::PackageMode::Samples, nullptr, stops);
  for (apv::PackageMode mode : { apv::PackageMode::Samples, apv::PackageMode::Fragments })
  {
    const apv::FrameImage many = RenderOn(3, blocks, rays, setup, mode, nullptr, stops);
    EXPECT_LE(MaxDifference(RenderOn(1, blocks, rays, setup, mode, nullptr, stops), many), 1e-6);
  }
  const apv::FrameImage whole = RenderWhole(rays, setup, 8, stopInside);
  EXPECT_LE(MaxDifference(whole, one), 5e-3);
  double changed = 0.0;
  for (int y = 0; y < rays.GetHeight(); ++y)
  {
    for (int x = 0; x < rays.GetWidth(); ++x)
    {
      const std::size_t p = 4 * (std::size_t(y) * rays.GetWidth() + x);
      const bool stopped = std::isfinite(stopInside(x, y));
      for (int c = 0; c < 4; ++c)
      {
        if (stopped)
        {
          changed = std::max(changed, double(std::fabs(free.RGBA[p + c] - one.RGBA[p + c])));
        }
        else
        {
          ASSERT_EQ(free.RGBA[p + c], one.RGBA[p + c]) << "pixel " << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(changed, 0.05) << "the stops must hide part of the volume";

  // One stop per pixel of its rectangle, or an error that says so.
  apv::DistributedFrame frame(
    rays, { 0, 0, 96, 80 }, 8, setup.Settings, *setup.Composite, apv::PackageMode::Samples);
  apv::DistributedFrame::RayStops wrong = stops;
  wrong.Distance.pop_back();
  try
  {
    frame.SetRayStops(wrong);
    ADD_FAILURE() << "stops of the wrong size were taken";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("ray stops for"), std::string::npos) << e.what();
  }
}

// The single-process frame (CastImage): every pixel of its area cast once,
// as one RayCaster casts it alone, however the tiles are split over
// threads; the pixels outside the area untouched; the depth buffer's
// surfaces stop the rays.
TEST(ImageCaster, CastsEveryPixelOfItsAreaAsOneRayCasterDoes)
{
  for (apv::SamplingMethod method : { apv::SamplingMethod::Adaptive, apv::SamplingMethod::Uniform })
  {
    const Scene setup(method, apv::defaults::TerminationOpacity);
    apv::PatchGrid patches(setup.Whole.Cells(), 8);
    patches.ComputeStatistics(setup.Whole.View());
    patches.ComputeVisibility(
      [&setup](double lo, double hi) { return setup.TF.RangeHasOpacity(lo, hi); });
    const apv::VolumeScene<float> scene{ setup.Whole.View(), &patches, setup.Composite.get(),
      setup.Settings };
    const int width = 96, height = 80;
    const apv::CameraRays rays = Oblique(setup.Whole.Cells(), width, height);
    const apv::PixelRect area{ 5, 3, 91, 77 }; // not whole tiles of 8

    // A surface halfway along the rays of the area's left half: the window
    // depth whose stop distance is half the ray's length, by bisection.
    std::vector<float> depth;
    for (int y = area.Y0; y < area.Y1; ++y)
    {
      for (int x = area.X0; x < area.X1; ++x)
      {
        apv::IndexRay ray;
        double length = 0.0;
        float d = 1.0f;
        if (x < width / 2 && rays.Ray(x, y, ray, length))
        {
          float lo = 0.0f, hi = 1.0f;
          for (int i = 0; i < 40; ++i)
          {
            const float mid = 0.5f * (lo + hi);
            (rays.StopDistance(x, y, mid) < 0.5 * length ? lo : hi) = mid;
          }
          d = hi;
        }
        depth.push_back(d);
      }
    }

    // What CastImage must write, and what it must leave.
    const float untouched = 7.0f;
    std::vector<float> rgba(4 * width * height, untouched), depths(width * height, untouched);
    std::vector<std::uint32_t> counts(width * height, 12345);
    std::vector<float> expectRGBA = rgba, expectDepth = depths;
    std::vector<std::uint32_t> expectCount = counts;
    std::uint64_t expectSamples = 0;
    apv::RayCaster<float> alone(scene);
    bool stopped = false;
    for (int y = area.Y0; y < area.Y1; ++y)
    {
      for (int x = area.X0; x < area.X1; ++x)
      {
        apv::IndexRay ray;
        double length;
        if (!rays.Ray(x, y, ray, length))
        {
          continue;
        }
        const float d =
          depth[std::size_t(y - area.Y0) * std::size_t(area.X1 - area.X0) + (x - area.X0)];
        const double stop = rays.StopDistance(x, y, d);
        stopped |= stop < length;
        const apv::RayResult r = alone.Trace(ray, 0.0, std::min(length, stop));
        const std::size_t p = std::size_t(y) * width + x;
        std::copy(r.RGBA.begin(), r.RGBA.end(), expectRGBA.begin() + 4 * p);
        expectDepth[p] = float(r.FirstHitDepth);
        expectCount[p] = r.Samples;
        expectSamples += r.Samples;
      }
    }
    ASSERT_TRUE(stopped) << "the surface must stop some rays";

    // The tiles in uneven sub-ranges (1, 2, 3, ... tiles), each on its own
    // thread, started last first.
    std::size_t subRanges = 0;
    const apv::ParallelFor uneven =
      [&subRanges](std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
    {
      std::vector<std::pair<std::size_t, std::size_t>> ranges;
      for (std::size_t first = 0, size = 1; first < count; first += size, ++size)
      {
        ranges.emplace_back(first, std::min(count, first + size));
      }
      std::vector<std::thread> threads;
      for (auto r = ranges.rbegin(); r != ranges.rend(); ++r)
      {
        threads.emplace_back([&body, r]() { body(r->first, r->second); });
      }
      for (std::thread& t : threads)
      {
        t.join();
      }
      subRanges += ranges.size();
    };
    std::vector<double> progress;
    const apv::ImageCounters counters = apv::CastImage(scene, rays, area, depth, 8, uneven,
      apv::ImageBuffers{ width, rgba.data(), depths.data(), counts.data() },
      [&progress](double done) { progress.push_back(done); });
    EXPECT_GT(subRanges, 5u);
    for (std::size_t i = 0; i < rgba.size(); ++i)
    {
      ASSERT_EQ(rgba[i], expectRGBA[i]) << "RGBA value " << i;
    }
    for (std::size_t p = 0; p < depths.size(); ++p)
    {
      ASSERT_EQ(depths[p], expectDepth[p]) << "depth of pixel " << p;
      ASSERT_EQ(counts[p], expectCount[p]) << "samples of pixel " << p;
    }
    EXPECT_EQ(counters.Samples, expectSamples);
    EXPECT_GT(counters.Sampler.Patches, 0u);
    // Under a megapixel: one batch, and the last share left to the caller.
    EXPECT_EQ(progress, std::vector<double>{ 0.5 });

    // Serially, and without a depth buffer: the same as the free rays.
    std::vector<float> serial(4 * width * height, 0.0f), serialDepth(width * height, 0.0f);
    std::vector<std::uint32_t> serialCount(width * height, 0);
    apv::CastImage(scene, rays, area, {}, 16, apv::SerialFor,
      apv::ImageBuffers{ width, serial.data(), serialDepth.data(), serialCount.data() });
    apv::IndexRay ray;
    double length;
    const int x = width / 4, y = height / 2;
    ASSERT_TRUE(rays.Ray(x, y, ray, length));
    const apv::RayResult free = alone.Trace(ray, 0.0, length);
    const std::size_t p = std::size_t(y) * width + x;
    for (int c = 0; c < 4; ++c)
    {
      EXPECT_EQ(serial[4 * p + c], free.RGBA[c]);
    }
  }
}

// A process with no block, tiles no block covers, rays that miss the
// volume, and a transfer function that hides everything.
TEST(DistributedFrame, EmptyCases)
{
  const Scene setup(apv::SamplingMethod::Adaptive, apv::defaults::TerminationOpacity);
  const std::vector<Block> blocks = setup.Blocks();
  // A wide view: most pixels miss the volume; 13 ranks for 12 blocks.
  const apv::CameraRays rays = Oblique({ 90, 80, 70 }, 64, 64);
  const apv::FrameImage one = RenderOn(1, blocks, rays, setup, apv::PackageMode::Samples);
  const apv::FrameImage many = RenderOn(13, blocks, rays, setup, apv::PackageMode::Samples);
  EXPECT_LE(MaxDifference(one, many), 1e-5);

  // No block anywhere: an empty image.
  const apv::FrameImage none = RenderOn(3, {}, rays, setup, apv::PackageMode::Fragments);
  EXPECT_EQ(MaxAlpha(none), 0.0);

  // Everything transparent: no patch is visible, nothing is sent.
  Scene hidden(apv::SamplingMethod::Adaptive, apv::defaults::TerminationOpacity);
  std::vector<Block> transparent = hidden.Blocks();
  for (Block& b : transparent)
  {
    b.Patches->ComputeVisibility([](double, double) { return false; });
  }
  apv::FrameStatistics stats;
  const apv::FrameImage dark = RenderOn(2, transparent, Oblique(hidden.Whole.Cells(), 32, 32),
    hidden, apv::PackageMode::Samples, &stats);
  EXPECT_EQ(MaxAlpha(dark), 0.0);
  EXPECT_EQ(stats.BytesSent, 0u);
}

// A corrupt message is an error that says so, not a crash.
TEST(DistributedFrame, ATruncatedMessageIsAnError)
{
  const Scene setup(apv::SamplingMethod::Uniform, apv::defaults::TerminationOpacity);
  const std::vector<Block> blocks = setup.Blocks();
  const apv::CameraRays rays = Oblique(setup.Whole.Cells(), 32, 32);
  const apv::Footprint whole = rays.Cover({ 0.0, 0.0, 0.0 }, { 32.0, 28.0, 24.0 });
  const apv::DistributedFrame frame(
    rays, whole.Pixels, 8, setup.Settings, *setup.Composite, apv::PackageMode::Samples);
  std::vector<apv::VolumeBlock<float>> all;
  for (const Block& b : blocks)
  {
    all.push_back({ b.Points.View(), b.Offset, b.Patches.get() });
  }
  apv::FrameStatistics stats;
  std::vector<std::vector<std::uint8_t>> sent = frame.SampleBlocks(all, 1, stats);
  ASSERT_GT(sent[0].size(), 24u);
  sent[0].resize(sent[0].size() - 3);
  EXPECT_THROW(frame.CompositeTiles(sent, 0, 1), std::runtime_error);
  // A package for a tile of another rank.
  std::vector<std::vector<std::uint8_t>> twoRanks = frame.SampleBlocks(all, 2, stats);
  EXPECT_THROW(frame.CompositeTiles({ twoRanks[1] }, 0, 2), std::runtime_error);
}

// Whole images in depth order: fragments given in any order composite as
// the same fragments in depth order; a tree of pairs would not (the middle
// fragment of three would land behind the pair around it).
TEST(ImageCompositing, CompositesInDepthOrderWhateverTheOrderGiven)
{
  // Three fragments of one pixel at depths 1, 2, 3, given as 3, 1, 2.
  const float rgbaNear[4] = { 0.2f, 0.0f, 0.0f, 0.4f }, rgbaMid[4] = { 0.0f, 0.3f, 0.0f, 0.5f },
              rgbaFar[4] = { 0.0f, 0.0f, 0.6f, 0.6f };
  const float dNear = 1.0f, dMid = 2.0f, dFar = 3.0f;
  std::vector<apv::FragmentView> given = { { rgbaFar, &dFar }, { rgbaNear, &dNear },
    { rgbaMid, &dMid } };
  float out[4], depth;
  apv::CompositeInDepthOrder(given, 1, out, &depth);
  // near over mid over far, by hand.
  double c[4] = { 0, 0, 0, 0 };
  for (const float* f : { rgbaNear, rgbaMid, rgbaFar })
  {
    const double t = 1.0 - c[3];
    for (int k = 0; k < 4; ++k)
    {
      c[k] += t * f[k];
    }
  }
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_NEAR(out[k], c[k], 1e-7);
  }
  EXPECT_EQ(depth, 1.0f);
  // Early termination: once opaque enough, what is behind is left out.
  apv::CompositeInDepthOrder(given, 1, out, &depth, 0.3);
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_EQ(out[k], rgbaNear[k]);
  }
  // A pixel no fragment covers is empty.
  const float none[4] = { 0, 0, 0, 0 };
  const float inf = std::numeric_limits<float>::infinity();
  apv::CompositeInDepthOrder({ { none, &inf }, { none, &inf } }, 1, out, &depth);
  EXPECT_EQ(out[3], 0.0f);
  EXPECT_EQ(depth, inf);
}

// The depth buffer stops a ray where an opaque surface is: the distance to
// an NDC depth along a pixel's ray is 0 on the near plane, the ray's length
// on the far plane, and in between the distance whose world point projects
// back to that depth (a perspective view, whose depth is not linear).
TEST(CameraRays, DistanceToDepthInvertsTheProjection)
{
  const std::array<int, 3> extent = { 32, 24, 20 };
  const apv::CameraRays rays = Oblique(extent, 40, 30);
  const apv::Matrix4 indexToNDC = ObliqueIndexToNDC(extent, 40, 30);
  for (const std::array<int, 2>& pixel :
    { std::array<int, 2>{ 0, 0 }, std::array<int, 2>{ 20, 15 }, std::array<int, 2>{ 39, 7 } })
  {
    apv::IndexRay ray;
    double length = 0.0;
    ASSERT_TRUE(rays.Ray(pixel[0], pixel[1], ray, length));
    double distance = -1.0;
    ASSERT_TRUE(rays.DistanceToDepth(pixel[0], pixel[1], -1.0, distance));
    EXPECT_NEAR(distance, 0.0, 1e-9 * length);
    ASSERT_TRUE(rays.DistanceToDepth(pixel[0], pixel[1], 1.0, distance));
    EXPECT_NEAR(distance, length, 1e-9 * length);
    for (double t : { 0.1, 0.5, 0.9 })
    {
      // World = index space in this view: the point t of the way along.
      std::array<double, 3> at, ndc;
      for (int a = 0; a < 3; ++a)
      {
        at[a] = ray.origin[a] + t * length * ray.direction[a];
      }
      ASSERT_TRUE(apv::ProjectPoint(indexToNDC, at[0], at[1], at[2], ndc));
      ASSERT_TRUE(rays.DistanceToDepth(pixel[0], pixel[1], ndc[2], distance));
      EXPECT_NEAR(distance, t * length, 1e-9 * length) << "pixel " << pixel[0] << "," << pixel[1];
    }
  }
}

// The table's normalisation length: the longest chord of the volume, the
// same under any rotation, and no shorter than any chord through a sheared
// box (checked against every pair of its corners).
TEST(CameraRays, BoxDiameterIsTheLongestChordWhateverTheRotation)
{
  const std::array<int, 3> cells = { 30, 20, 10 };
  const double spacing[3] = { 0.5, 1.0, 2.0 };
  const double expected = std::sqrt(15.0 * 15.0 + 20.0 * 20.0 + 20.0 * 20.0);
  for (double angle : { 0.0, 0.3, 1.1, 2.9 })
  {
    // A rotation about (1, 2, 3) (Rodrigues), times the spacing, moved.
    const double n = std::sqrt(14.0), x = 1 / n, y = 2 / n, z = 3 / n;
    const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
    const double r[9] = { t * x * x + c, t * x * y - s * z, t * x * z + s * y, t * x * y + s * z,
      t * y * y + c, t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c };
    apv::Matrix4 m{};
    for (int i = 0; i < 3; ++i)
    {
      for (int j = 0; j < 3; ++j)
      {
        m[4 * i + j] = r[3 * i + j] * spacing[j];
      }
      m[4 * i + 3] = 100.0 * (i + 1);
    }
    m[15] = 1.0;
    EXPECT_NEAR(apv::BoxDiameter(m, cells), expected, 1e-12 * expected) << "angle " << angle;
  }
  // Sheared: the diameter is the longest corner-to-corner distance.
  const apv::Matrix4 shear = { 1.0, 0.9, -0.4, 0.0, 0.0, 1.0, 0.7, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
    0.0, 0.0, 1.0 };
  double longest = 0.0;
  for (int a = 0; a < 8; ++a)
  {
    for (int b = 0; b < 8; ++b)
    {
      double squared = 0.0;
      for (int i = 0; i < 3; ++i)
      {
        double w = 0.0;
        for (int j = 0; j < 3; ++j)
        {
          const int bit = 1 << j;
          w += shear[4 * i + j] * cells[j] * (((a & bit) ? 1 : 0) - ((b & bit) ? 1 : 0));
        }
        squared += w * w;
      }
      longest = std::max(longest, std::sqrt(squared));
    }
  }
  EXPECT_NEAR(apv::BoxDiameter(shear, cells), longest, 1e-12 * longest);
}
