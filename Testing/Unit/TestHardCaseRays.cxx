// Hard cases for rays (issue 12), each its own test: rays parallel to the
// faces, inside a cell face or a patch face, along a cell edge or a patch
// edge, through lattice vertices, grazing the volume's boundary faces,
// touching the volume at an edge only, clipping an edge by 1e-12 voxel,
// passing 1e-12 voxel from vertices (pieces that short), starting inside
// the volume, and segments thousands of voxels long. Each ray, with
// adaptive sampling (the default, error-bounded) and uniform sampling at
// 1/2 voxel, must give a pixel that is finite, premultiplied and in [0, 1];
// agree with an independent midpoint quadrature of the same trilinear
// field; and, where its position is degenerate, agree with the same ray
// moved 1e-9 voxel off it. (A ray inside a face shared by two processes'
// blocks: DistributedFrame.ARayInsideASharedFaceIsSampledOnce.)
#include "PreintegrationReference.h"
#include "RayCaster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace
{

using Vec3 = std::array<double, 3>;

// A smooth trilinear field on a lattice of cells[0] x cells[1] x cells[2]
// cells, its point values in (0.05, 0.95).
struct Field
{
  std::array<int, 3> Cells;
  std::vector<double> Values;

  double At(int i, int j, int k) const
  {
    return this->Values[i + (this->Cells[0] + 1) * (j + std::size_t(this->Cells[1] + 1) * k)];
  }
  // The trilinear interpolant at p (index coordinates, inside the box).
  double Trilinear(const Vec3& p) const
  {
    int c[3];
    double f[3];
    for (int a = 0; a < 3; ++a)
    {
      c[a] = std::min(std::max(static_cast<int>(std::floor(p[a])), 0), this->Cells[a] - 1);
      f[a] = p[a] - c[a];
    }
    double v = 0.0;
    for (int corner = 0; corner < 8; ++corner)
    {
      const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
      const double w =
        (dx ? f[0] : 1.0 - f[0]) * (dy ? f[1] : 1.0 - f[1]) * (dz ? f[2] : 1.0 - f[2]);
      v += w * this->At(c[0] + dx, c[1] + dy, c[2] + dz);
    }
    return v;
  }
  apv::PatchView<double> View() const
  {
    return { this->Values.data(),
      { 1, this->Cells[0] + 1, std::ptrdiff_t(this->Cells[0] + 1) * (this->Cells[1] + 1) },
      this->Cells };
  }
};

Field Waves(std::array<int, 3> cells)
{
  Field f{ cells, {} };
  for (int k = 0; k <= cells[2]; ++k)
  {
    for (int j = 0; j <= cells[1]; ++j)
    {
      for (int i = 0; i <= cells[0]; ++i)
      {
        f.Values.push_back(0.5 + 0.25 * std::sin(0.61 * i + 0.2) * std::cos(0.47 * j - 0.3) +
          0.18 * std::sin(0.53 * k + 0.4 * i));
      }
    }
  }
  return f;
}

// A field that ramps linearly along z, 0.1 to 0.9: a trilinear field with
// no structure, whose adaptive segments are as long as the merging allows.
Field RampAlongZ(std::array<int, 3> cells)
{
  Field f{ cells, {} };
  for (int k = 0; k <= cells[2]; ++k)
  {
    for (int p = 0; p < (cells[0] + 1) * (cells[1] + 1); ++p)
    {
      f.Values.push_back(0.1 + 0.8 * k / cells[2]);
    }
  }
  return f;
}

// Semi-transparent everywhere, more opaque and redder at high values.
apvtest::RawTF Smooth(double unit)
{
  const int n = 256; // the mapper's default table size
  apvtest::RawTF tf;
  tf.Unit = unit;
  for (int k = 0; k < n; ++k)
  {
    const double x = k / double(n - 1);
    tf.Colors.push_back({ 0.2 + 0.8 * x, 0.9 - 0.6 * x, 0.5 + 0.4 * std::sin(6.0 * x) });
    tf.Opacities.push_back(0.02 + 0.4 * x * x);
  }
  return tf;
}

// The closed box [0, cells] against the ray: [t0, t1], false if it misses
// (a ray on a face is inside).
bool ClipToBox(const std::array<int, 3>& cells, const apv::IndexRay& ray, double& t0, double& t1)
{
  t0 = -1e300;
  t1 = 1e300;
  for (int a = 0; a < 3; ++a)
  {
    const double o = ray.origin[a], d = ray.direction[a];
    if (d == 0.0)
    {
      if (o < 0.0 || o > cells[a])
      {
        return false;
      }
      continue;
    }
    double lo = (0.0 - o) / d, hi = (cells[a] - o) / d;
    if (lo > hi)
    {
      std::swap(lo, hi);
    }
    t0 = std::max(t0, lo);
    t1 = std::min(t1, hi);
  }
  return t0 <= t1;
}

Vec3 Normalised(Vec3 v)
{
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return { v[0] / l, v[1] / l, v[2] / l };
}

// One field, one transfer function and its table, rendered one ray at a
// time by the core's RayCaster, adaptive (the defaults) or uniform.
class Scene
{
public:
  Scene(Field field, const apvtest::RawTF& raw, int patchSize = 8)
    : F(std::move(field))
    , Raw(raw)
    , TF(apvtest::MakeTF(raw, 0.0, 1.0))
    , Patches(this->F.Cells, patchSize)
  {
    this->Patches.ComputeStatistics(this->F.View());
    this->Patches.ComputeVisibility(
      [this](double lo, double hi) { return this->TF.RangeHasOpacity(lo, hi); });
    apv::PreintegrationSettings table;
    table.NormalisationLength = std::hypot(this->F.Cells[0], this->F.Cells[1], this->F.Cells[2]);
    this->Table.Build(this->TF, table, 1);
  }

  struct Options
  {
    apv::SamplingMethod Sampling = apv::SamplingMethod::Adaptive;
    double Step = 0.5;
    // Adaptive: the longest merged interval and the most cells merged.
    double ToleranceDepth = apv::defaults::ToleranceDepthVoxels;
    int ToleranceNumber = apv::defaults::ToleranceNumber;
  };

  apv::RayResult Trace(const apv::IndexRay& ray, double tMin, double tMax, const Options& o) const
  {
    apv::CompositorSettings compositing;
    compositing.TerminationOpacity = 2.0; // none: the reference has none either
    if (o.Sampling == apv::SamplingMethod::Uniform)
    {
      compositing.FixedLength = o.Step;
    }
    const apv::Compositor compositor(this->Table, compositing);
    apv::RaySettings settings;
    settings.Sampling = o.Sampling;
    settings.Step = o.Step;
    settings.Tolerances.TransferFunction = &this->TF;
    settings.Tolerances.Depth = o.ToleranceDepth;
    settings.Tolerances.Number = o.ToleranceNumber;
    const apv::VolumeScene<double> scene{ this->F.View(), &this->Patches, &compositor, settings };
    apv::RayCaster<double> caster(scene);
    return caster.Trace(ray, tMin, tMax);
  }

  // The quadrature of the same ray over [tMin, tMax] inside the closed box,
  // at `step` (world units, here voxels).
  std::array<double, 4> Reference(
    const apv::IndexRay& ray, double tMin, double tMax, double step = 1.0 / 4096) const
  {
    double t0, t1;
    if (!ClipToBox(this->F.Cells, ray, t0, t1))
    {
      return { 0.0, 0.0, 0.0, 0.0 };
    }
    t0 = std::max(t0, tMin);
    t1 = std::min(t1, tMax);
    auto valueAt = [&](double t)
    {
      Vec3 p;
      for (int a = 0; a < 3; ++a)
      {
        p[a] = std::min(std::max(ray.origin[a] + t * ray.direction[a], 0.0), double(F.Cells[a]));
      }
      return this->F.Trilinear(p);
    };
    return apvtest::ReferenceAlong(this->Raw, 0.0, 1.0, valueAt, t0, t1, step);
  }

private:
  Field F;
  apvtest::RawTF Raw;
  apv::TransferFunctionTable TF;
  apv::PatchGrid Patches;
  apv::PreintegrationTable Table;
};

const Scene& WavesScene()
{
  static const Scene scene(Waves({ 24, 20, 16 }), Smooth(4.0));
  return scene;
}

// Agreement with the quadrature, about three times the largest difference
// measured over these rays (the test prints each): 8.5e-5 for the adaptive
// default, whose error-bounded merging allows 1e-4 of optical depth per
// voxel, on oblique rays (axis-parallel ones, where the field is linear in
// every cell, 2.5e-5: the table's interpolation); 1.85e-3 for uniform
// sampling at 1/2 voxel, which takes the field as linear between samples.
constexpr double kAdaptiveTolerance = 2.5e-4;
constexpr double kUniformTolerance = 5e-3;
// A degenerate ray against the same ray moved 1e-9 voxel off: measured at
// most 6e-8, one unit in the last place of a float near 0.77; a cell piece
// lost or sampled twice would show as 1e-3 or more.
constexpr double kNudgeTolerance = 2e-7;

double LargestDifference(const apv::RayResult& r, const std::array<double, 4>& reference)
{
  double d = 0.0;
  for (int c = 0; c < 4; ++c)
  {
    d = std::max(d, std::fabs(r.RGBA[c] - reference[c]));
  }
  return d;
}

// Finite, premultiplied (each colour channel at most the opacity: the
// colours are at most 1), in [0, 1].
void ExpectSane(const apv::RayResult& r, const std::string& what)
{
  for (int c = 0; c < 4; ++c)
  {
    EXPECT_TRUE(std::isfinite(r.RGBA[c])) << what << " channel " << c;
    EXPECT_GE(r.RGBA[c], 0.0f) << what << " channel " << c;
    EXPECT_LE(r.RGBA[c], 1.0f) << what << " channel " << c;
  }
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_LE(r.RGBA[c], r.RGBA[3] * (1.0f + 1e-6f) + 1e-7f) << what << " channel " << c;
  }
}

// Both samplers on `ray` (and, when given, on `nudged`): sane, within the
// tolerances of the reference (and of the nudged ray). Returns the
// adaptive result.
apv::RayResult Check(const Scene& scene, const std::string& what, const apv::IndexRay& ray,
  const apv::IndexRay* nudged = nullptr, double tMin = 0.0, double tMax = 1e3,
  double minimumAlpha = 0.05)
{
  const std::array<double, 4> reference = scene.Reference(ray, tMin, tMax);
  EXPECT_GE(reference[3], minimumAlpha) << what << ": the ray must see something";
  apv::RayResult adaptive{};
  for (apv::SamplingMethod method : { apv::SamplingMethod::Adaptive, apv::SamplingMethod::Uniform })
  {
    Scene::Options o;
    o.Sampling = method;
    const bool isAdaptive = method == apv::SamplingMethod::Adaptive;
    const std::string name = what + (isAdaptive ? ", adaptive" : ", uniform 1/2 voxel");
    const apv::RayResult r = scene.Trace(ray, tMin, tMax, o);
    ExpectSane(r, name);
    const double error = LargestDifference(r, reference);
    std::cout << name << ": alpha " << r.RGBA[3] << ", reference " << reference[3]
              << ", largest difference " << error << ", samples " << r.Samples << "\n";
    EXPECT_LE(error, isAdaptive ? kAdaptiveTolerance : kUniformTolerance) << name;
    if (nudged)
    {
      const apv::RayResult n = scene.Trace(*nudged, tMin, tMax, o);
      ExpectSane(n, name + ", nudged");
      double d = 0.0;
      for (int c = 0; c < 4; ++c)
      {
        d = std::max(d, double(std::fabs(r.RGBA[c] - n.RGBA[c])));
      }
      std::cout << name << ": against the ray 1e-9 off, largest difference " << d << "\n";
      EXPECT_LE(d, kNudgeTolerance) << name << ": against the ray moved 1e-9 voxel";
    }
    if (isAdaptive)
    {
      adaptive = r;
    }
  }
  return adaptive;
}

apv::IndexRay Moved(apv::IndexRay ray, Vec3 by)
{
  for (int a = 0; a < 3; ++a)
  {
    ray.origin[a] += by[a];
  }
  return ray;
}

} // namespace

TEST(HardCaseRays, ParallelToTheFaces)
{
  for (int a = 0; a < 3; ++a)
  {
    apv::IndexRay ray{ { 7.37, 5.61, 9.29 }, { 0.0, 0.0, 0.0 } };
    ray.origin[a] = -2.0;
    ray.direction[a] = 1.0;
    Check(WavesScene(), "along axis " + std::to_string(a), ray);
    ray.origin[a] = 30.0;
    ray.direction[a] = -1.0;
    Check(WavesScene(), "against axis " + std::to_string(a), ray);
  }
}

TEST(HardCaseRays, InsideACellFace)
{
  const apv::IndexRay ray{ { -2.0, 7.0, 5.61 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay off = Moved(ray, { 0.0, 1e-9, 0.0 });
  Check(WavesScene(), "in the face y = 7", ray, &off);
  const apv::IndexRay oblique{ { -2.0, 3.0, 0.5 }, Normalised({ 1.0, 0.0, 0.6 }) };
  const apv::IndexRay obliqueOff = Moved(oblique, { 0.0, -1e-9, 0.0 });
  Check(WavesScene(), "oblique in the face y = 3", oblique, &obliqueOff);
}

TEST(HardCaseRays, AlongACellEdge)
{
  const apv::IndexRay ray{ { -2.0, 7.0, 5.0 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay off = Moved(ray, { 0.0, 1e-9, -1e-9 });
  Check(WavesScene(), "along the edge y = 7, z = 5", ray, &off);
  const apv::IndexRay down{ { 11.0, 4.0, 20.0 }, { 0.0, 0.0, -1.0 } };
  const apv::IndexRay downOff = Moved(down, { -1e-9, 1e-9, 0.0 });
  Check(WavesScene(), "down the edge x = 11, y = 4", down, &downOff);
}

TEST(HardCaseRays, InsideAPatchFaceAndAlongAPatchEdge)
{
  // Patches of 8 cells: x = 8 and 16, y = 8 and 16, z = 8 are patch faces.
  const apv::IndexRay face{ { -2.0, 8.0, 5.61 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay faceOff = Moved(face, { 0.0, 1e-9, 0.0 });
  Check(WavesScene(), "in the patch face y = 8", face, &faceOff);
  const apv::IndexRay edge{ { -2.0, 16.0, 8.0 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay edgeOff = Moved(edge, { 0.0, -1e-9, 1e-9 });
  Check(WavesScene(), "along the patch edge y = 16, z = 8", edge, &edgeOff);
  const apv::IndexRay oblique{ { 8.0, -1.0, -1.0 }, Normalised({ 0.0, 1.0, 0.7 }) };
  const apv::IndexRay obliqueOff = Moved(oblique, { 1e-9, 0.0, 0.0 });
  Check(WavesScene(), "oblique in the patch face x = 8", oblique, &obliqueOff);

  // One patch for the whole volume samples the same ray as patches of 8
  // and of 3 cells.
  const apvtest::RawTF tf = Smooth(4.0);
  const Scene one(Waves({ 24, 20, 16 }), tf, 64);
  const Scene small(Waves({ 24, 20, 16 }), tf, 3);
  for (const apv::IndexRay& ray : { face, edge, oblique })
  {
    Check(one, "one patch", ray);
    Check(small, "patches of 3", ray);
  }
}

TEST(HardCaseRays, ThroughVertices)
{
  // The main diagonal: through (k, k, k) for k = 0..16.
  const apv::IndexRay diagonal{ { -1.0, -1.0, -1.0 }, Normalised({ 1.0, 1.0, 1.0 }) };
  const apv::IndexRay diagonalOff = Moved(diagonal, { 1e-9, 0.0, -1e-9 });
  Check(WavesScene(), "the diagonal through (k, k, k)", diagonal, &diagonalOff);
  // In the plane z = 5, through (2k, 2 + k, 5): every other x face at a vertex.
  const apv::IndexRay skew{ { 0.0, 2.0, 5.0 }, Normalised({ 2.0, 1.0, 0.0 }) };
  const apv::IndexRay skewOff = Moved(skew, { 0.0, 1e-9, 1e-9 });
  Check(WavesScene(), "through (2k, 2 + k, 5)", skew, &skewOff);
  // Through the corner (0, 0, 0) of the volume and out of (16, 16, 16).
  const apv::IndexRay corner{ { 0.0, 0.0, 0.0 }, Normalised({ 1.0, 1.0, 1.0 }) };
  Check(WavesScene(), "from the corner (0, 0, 0)", corner);
}

TEST(HardCaseRays, GrazingTheBoundaryFaces)
{
  // On the faces y = 0 and y = 20, and on the boundary edge y = 0, z = 16:
  // inside the closed box, sampled as the face's own field.
  const apv::IndexRay low{ { -2.0, 0.0, 5.61 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay lowIn = Moved(low, { 0.0, 1e-9, 0.0 });
  Check(WavesScene(), "on the face y = 0", low, &lowIn);
  const apv::IndexRay high{ { 30.0, 20.0, 9.3 }, { -1.0, 0.0, 0.0 } };
  const apv::IndexRay highIn = Moved(high, { 0.0, -1e-9, 0.0 });
  Check(WavesScene(), "on the face y = 20", high, &highIn);
  const apv::IndexRay edge{ { -2.0, 0.0, 16.0 }, { 1.0, 0.0, 0.0 } };
  const apv::IndexRay edgeIn = Moved(edge, { 0.0, 1e-9, -1e-9 });
  Check(WavesScene(), "on the boundary edge y = 0, z = 16", edge, &edgeIn);
  // 1e-9 outside a face: it misses.
  const apv::IndexRay outside = Moved(low, { 0.0, -1e-9, 0.0 });
  for (apv::SamplingMethod method : { apv::SamplingMethod::Adaptive, apv::SamplingMethod::Uniform })
  {
    Scene::Options o;
    o.Sampling = method;
    const apv::RayResult r = WavesScene().Trace(outside, 0.0, 1e3, o);
    EXPECT_EQ(r.RGBA[3], 0.0f);
    EXPECT_EQ(r.Samples, 0u);
  }
}

TEST(HardCaseRays, TouchingAnEdgeOrClippingItBy1e12Voxel)
{
  // In the plane z = 5.61, diagonal in x and y through the box's edge
  // x = 24, y = 0: a chord of length 0, then chords of 1.4e-12 and 1.4e-6.
  for (double d : { 0.0, 1e-12, 1e-6 })
  {
    const apv::IndexRay ray{ { 23.0 - d, -1.0, 5.61 }, Normalised({ 1.0, 1.0, 0.0 }) };
    const std::array<double, 4> reference = WavesScene().Reference(ray, 0.0, 1e3);
    for (apv::SamplingMethod method :
      { apv::SamplingMethod::Adaptive, apv::SamplingMethod::Uniform })
    {
      Scene::Options o;
      o.Sampling = method;
      const apv::RayResult r = WavesScene().Trace(ray, 0.0, 1e3, o);
      const std::string what = "clipped by " + std::to_string(d);
      ExpectSane(r, what);
      // Opacity about tau times the chord (tau < 0.14 per voxel).
      EXPECT_LE(r.RGBA[3], 0.14 * std::sqrt(2.0) * d * 1.01 + 1e-15) << what;
      EXPECT_NEAR(r.RGBA[3], reference[3], 1e-3 * d + 1e-15) << what;
      EXPECT_LE(r.Samples, 2u) << what;
    }
  }
}

TEST(HardCaseRays, PiecesOf1e12VoxelNextToVertices)
{
  // 1e-12 voxel beside the diagonal's vertices: every vertex the diagonal
  // went through now cuts a piece about 1e-12 voxel long out of a cell.
  const apv::IndexRay ray{ { -1.0, -1.0 + 1e-12, -1.0 - 1e-12 }, Normalised({ 1.0, 1.0, 1.0 }) };
  const apv::IndexRay through{ { -1.0, -1.0, -1.0 }, Normalised({ 1.0, 1.0, 1.0 }) };
  Check(WavesScene(), "1e-12 beside the vertices (k, k, k)", ray, &through);
  // And beside the edge y = 7, z = 5.
  const apv::IndexRay edge{ { -2.0, 7.0 + 1e-12, 5.0 - 1e-12 }, { 1.0, 0.0, 0.0 } };
  Check(WavesScene(), "1e-12 beside the edge y = 7, z = 5", edge);
}

TEST(HardCaseRays, StartingInsideTheVolume)
{
  // The camera inside: the ray starts at its origin, tMin = 0.
  const apv::IndexRay inside{ { 5.3, 7.7, 4.1 }, Normalised({ 0.6, 0.48, 0.64 }) };
  Check(WavesScene(), "from (5.3, 7.7, 4.1) inside", inside);
  // From a vertex inside, along an edge.
  const apv::IndexRay vertex{ { 6.0, 9.0, 3.0 }, { 0.0, 1.0, 0.0 } };
  Check(WavesScene(), "from the vertex (6, 9, 3) along y", vertex);
  // From outside, but only from t = 9.5 on (a near plane inside).
  const apv::IndexRay late{ { -3.0, 6.2, 7.9 }, Normalised({ 1.0, 0.2, 0.1 }) };
  Check(WavesScene(), "from t = 9.5 on", late, nullptr, 9.5, 1e3);
  // And up to t = 12 only (a far plane, or opaque geometry, inside).
  Check(WavesScene(), "up to t = 12", late, nullptr, 0.0, 12.0);
}

TEST(HardCaseRays, SegmentsThousandsOfVoxelsLong)
{
  // A linear field 4096 cells deep, looked along: error-bounded merging may
  // merge it into segments as long as the depth tolerance allows, and
  // uniform sampling steps 512 voxels at a time.
  const Scene deep(RampAlongZ({ 2, 2, 4096 }), Smooth(1024.0));
  const apv::IndexRay ray{ { 0.7, 1.3, -5.0 }, { 0.0, 0.0, 1.0 } };
  // The field is linear along the ray: 1/16 voxel resolves the transfer
  // function's entries (16 voxels apart) well enough.
  const std::array<double, 4> reference = deep.Reference(ray, 0.0, 1e5, 1.0 / 16);
  ASSERT_GT(reference[3], 0.3);
  Scene::Options longest;
  longest.ToleranceDepth = 1e6;
  longest.ToleranceNumber = 1 << 20;
  Scene::Options coarse;
  coarse.Sampling = apv::SamplingMethod::Uniform;
  coarse.Step = 512.0;
  Scene::Options defaults;
  for (const auto& [name, o] : { std::pair{ "adaptive, unbounded merging", longest },
         std::pair{ "uniform, 512 voxels", coarse }, std::pair{ "adaptive default", defaults } })
  {
    const apv::RayResult r = deep.Trace(ray, 0.0, 1e5, o);
    ExpectSane(r, name);
    const double error = LargestDifference(r, reference);
    std::cout << name << ": alpha " << r.RGBA[3] << ", reference " << reference[3]
              << ", largest difference " << error << ", samples " << r.Samples << "\n";
    // The field is linear along the ray, so the segment integral is exact
    // whatever its length; what is left is the table's interpolation.
    EXPECT_LE(error, 2e-5) << name;
  }
  EXPECT_LE(deep.Trace(ray, 0.0, 1e5, longest).Samples, 1000u)
    << "a linear field needs no sample inside its patches";
}
