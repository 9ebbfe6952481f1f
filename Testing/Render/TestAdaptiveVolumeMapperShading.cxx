// SPDX-License-Identifier: BSD-3-Clause
// Lighting and gradient opacity, single process:
// - shaded renders against vtkFixedPointVolumeRayCastMapper, shaded, both
//   at half a voxel (its most accurate step), for uniform and adaptive
//   sampling, within a stated RMSE; and against our own render at 1/8 voxel
//   (the error of the segment shading, Lum et al.'s interpolation);
// - gradient opacity against the same mapper;
// - the gradient counter: zero unshaded, at most one per sample shaded;
// - the same image with and without empty-space skipping, shaded.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkDataArray.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"

#include <iostream>

namespace
{
using Mapper = vtkAdaptivePreintegratedVolumeMapper;

// RMSE bounds on RGB in [0, 1], a little under twice what was measured
// (2026-12-22, 200 x 200, the scenes' white headlight: apvScenes::
// PlaceCamera). Lighting off or wrong moves these images by far more: lit
// against unlit is 0.12 on Marschner-Lobb and 0.035 on the protein.
struct Bounds
{
  // Shaded, against fixed point at half a voxel. Fixed point looks up the
  // shade of each of a cell's 8 corners and interpolates the shades; we
  // interpolate the gradient and shade that, as VTK's GPU ray caster does.
  // On the Marschner-Lobb signal, whose normals turn within a voxel, the
  // two differ most: ours is 0.024 from fixed point and 0.012 from the GPU
  // mapper, fixed point 0.026 from the GPU mapper. On the protein all three
  // agree to 0.005.
  double Shaded;
  // Gradient opacity, unshaded, against fixed point: it interpolates the
  // corners' gradient magnitudes, we take the interpolated gradient's
  // magnitude, which is smaller where the gradient turns (measured 0.044
  // on Marschner-Lobb, where the function changes the image by 0.18;
  // 0.0053 on the protein, changed by 0.027).
  double GradientOpacity;
};
constexpr double MaximumRMSEAgainstFine = 0.005;

apvScenes::Scene Shaded(
  const apvScenes::Scene& scene, bool shade, bool gradientOpacity, double edgeFraction = 0.05)
{
  apvScenes::Scene lit = scene;
  lit.Property = vtkSmartPointer<vtkVolumeProperty>::New();
  lit.Property->DeepCopy(scene.Property);
  lit.Property->SetShade(shade ? 1 : 0);
  lit.Property->SetAmbient(0.2);
  lit.Property->SetDiffuse(0.7);
  lit.Property->SetSpecular(0.3);
  lit.Property->SetSpecularPower(20.0);
  if (gradientOpacity)
  {
    // Suppresses the flat insides of the features, keeps their edges.
    double range[2];
    scene.Image->GetScalarRange(range);
    // Magnitudes in scalar units per voxel, as VTK's mappers read them.
    const double edge = edgeFraction * (range[1] - range[0]);
    vtkNew<vtkPiecewiseFunction> g;
    g->AddPoint(0.0, 0.0);
    g->AddPoint(edge, 1.0);
    lit.Property->SetGradientOpacity(g);
  }
  return lit;
}

double MinimumSpacing(const apvScenes::Scene& scene)
{
  double spacing[3];
  scene.Image->GetSpacing(spacing);
  return std::min(spacing[0], std::min(spacing[1], spacing[2]));
}

// The window's image of the scene through one of VTK's mappers.
vtkSmartPointer<vtkImageData> RenderVTK(const apvScenes::Scene& scene, vtkVolumeMapper* mapper)
{
  apvTest::SceneWindow view(scene, mapper, 200, 200);
  view.Window->Render();
  return apvTest::Grab(view.Window);
}

vtkSmartPointer<vtkImageData> RenderFixedPoint(const apvScenes::Scene& scene, double step)
{
  vtkNew<vtkFixedPointVolumeRayCastMapper> reference;
  apvScenes::ConfigureFixedPoint(reference, step);
  return RenderVTK(scene, reference);
}

vtkSmartPointer<vtkImageData> RenderGPU(const apvScenes::Scene& scene, double step)
{
  vtkNew<vtkGPUVolumeRayCastMapper> gpu;
  apvScenes::ConfigureGPU(gpu, step);
  return RenderVTK(scene, gpu);
}

struct Ours
{
  vtkSmartPointer<vtkImageData> Image;
  vtkIdType Samples;
  vtkIdType Gradients;
  vtkSmartPointer<vtkImageData> Result; // the float premultiplied RGBA
};

double MaximumDifference(vtkImageData* a, vtkImageData* b)
{
  vtkDataArray* x = a->GetPointData()->GetArray("RGBA");
  vtkDataArray* y = b->GetPointData()->GetArray("RGBA");
  double largest = 0.0;
  for (vtkIdType t = 0; t < x->GetNumberOfTuples(); ++t)
  {
    for (int c = 0; c < 4; ++c)
    {
      largest = std::max(largest, std::abs(x->GetComponent(t, c) - y->GetComponent(t, c)));
    }
  }
  return largest;
}

Ours RenderOurs(const apvScenes::Scene& scene, int method, double step, int patchSize = 8)
{
  vtkNew<Mapper> ours;
  ours->SetSamplingMethod(method);
  ours->SetSampleDistance(step);
  ours->SetPatchSize(patchSize);
  apvTest::SceneWindow view(scene, ours, 200, 200);
  view.Window->Render();
  vtkNew<vtkImageData> result;
  ours->GetResultImage(result);
  return { apvTest::Grab(view.Window), ours->GetLastNumberOfSamples(),
    ours->GetLastNumberOfGradientEvaluations(), vtkSmartPointer<vtkImageData>(result) };
}
}

int TestAdaptiveVolumeMapperShading(int argc, char* argv[])
{
  const apvScenes::Scene scenes[] = { apvScenes::MakeMarschnerLobbScene(41),
    apvScenes::MakeIronProteinScene(apvTest::DataRoot(argc, argv) + "vtk-classic/ironProt.vtk") };
  int failures = 0;
  auto check = [&](bool ok, const std::string& what)
  {
    if (!ok)
    {
      std::cout << "FAILED: " << what << "\n";
      ++failures;
    }
  };
  for (const apvScenes::Scene& base : scenes)
  {
    const double half = 0.5 * MinimumSpacing(base);
    const apvScenes::Scene lit = Shaded(base, true, false);
    const apvScenes::Scene plain = Shaded(base, false, false);
    const vtkSmartPointer<vtkImageData> fixedLit = RenderFixedPoint(lit, half);
    const vtkSmartPointer<vtkImageData> fixedPlain = RenderFixedPoint(plain, half);

    const Ours unshaded = RenderOurs(plain, Mapper::UNIFORM_SAMPLING, half);
    const Ours uniform = RenderOurs(lit, Mapper::UNIFORM_SAMPLING, half);
    const Ours adaptive = RenderOurs(lit, Mapper::ADAPTIVE_SAMPLING, half);
    const Ours fine = RenderOurs(lit, Mapper::UNIFORM_SAMPLING, 0.25 * half);
    const double rmsePlain = apvTest::RootMeanSquareDifference(fixedPlain, unshaded.Image);
    const double rmseUniform = apvTest::RootMeanSquareDifference(fixedLit, uniform.Image);
    const double rmseAdaptive = apvTest::RootMeanSquareDifference(fixedLit, adaptive.Image);
    const double rmseFineUniform = apvTest::RootMeanSquareDifference(fine.Image, uniform.Image);
    const double rmseFineAdaptive = apvTest::RootMeanSquareDifference(fine.Image, adaptive.Image);
    const double litVersusPlain = apvTest::RootMeanSquareDifference(uniform.Image, unshaded.Image);
    std::cout << base.Name << ": RMSE against fixed point, unshaded " << rmsePlain
              << ", shaded uniform " << rmseUniform << ", shaded adaptive " << rmseAdaptive
              << "; against ours shaded at 1/8 voxel: uniform 1/2 voxel " << rmseFineUniform
              << ", adaptive " << rmseFineAdaptive << "; shaded against unshaded " << litVersusPlain
              << "\n";
    const vtkSmartPointer<vtkImageData> gpuLit = RenderGPU(lit, half);
    std::cout << base.Name << ": shaded, RMSE against the GPU mapper at 1/2 voxel: uniform "
              << apvTest::RootMeanSquareDifference(gpuLit, uniform.Image) << ", fixed point "
              << apvTest::RootMeanSquareDifference(gpuLit, fixedLit) << "\n";
    std::cout << base.Name << ": samples / gradients: unshaded " << unshaded.Samples << " / "
              << unshaded.Gradients << ", uniform " << uniform.Samples << " / " << uniform.Gradients
              << ", adaptive " << adaptive.Samples << " / " << adaptive.Gradients << "\n";
    const Bounds bounds = base.Name == "ml" ? Bounds{ 0.04, 0.07 } : Bounds{ 0.008, 0.01 };
    check(rmseUniform <= bounds.Shaded, "shaded uniform against fixed point");
    check(rmseAdaptive <= bounds.Shaded, "shaded adaptive against fixed point");
    check(rmseFineUniform <= MaximumRMSEAgainstFine, "shaded uniform against 1/8 voxel");
    check(rmseFineAdaptive <= MaximumRMSEAgainstFine, "shaded adaptive against 1/8 voxel");
    check(litVersusPlain > 0.02, "lighting changes the image");
    check(unshaded.Gradients == 0, "no gradient is computed unshaded");
    check(uniform.Gradients > 0 && uniform.Gradients <= uniform.Samples,
      "at most one gradient per sample, shaded uniform");
    check(adaptive.Gradients > 0 && adaptive.Gradients <= adaptive.Samples,
      "at most one gradient per sample, shaded adaptive");

    // Empty-space skipping: 8-cell patches skip the transparent ones, one
    // patch over the whole volume skips nothing.
    // Uniform sampling: skipping changes no sample (a run reaches into the
    // skipped patch for the multiple of the step there), so the images
    // agree to rounding (a sample on a patch face may interpolate in the
    // cell on either side; measured: equal). Adaptive sampling places its samples per patch
    // run, so its images differ by its own error; shading, which lights
    // only the segment ends, shows that more (printed, not asserted).
    for (int method : { Mapper::UNIFORM_SAMPLING, Mapper::ADAPTIVE_SAMPLING })
    {
      const Ours whole = RenderOurs(lit, method, half, 4096);
      const Ours skipped = RenderOurs(lit, method, half, 8);
      const Ours wholePlain = RenderOurs(plain, method, half, 4096);
      const Ours skippedPlain = RenderOurs(plain, method, half, 8);
      const double shadedDifference = MaximumDifference(whole.Result, skipped.Result);
      const double plainDifference = MaximumDifference(wholePlain.Result, skippedPlain.Result);
      const bool uniformSampling = method == Mapper::UNIFORM_SAMPLING;
      std::cout << base.Name << ": with and without empty-space skipping, largest difference: "
                << (uniformSampling ? "uniform" : "adaptive") << " shaded " << shadedDifference
                << ", unshaded " << plainDifference << "\n";
      if (uniformSampling)
      {
        check(shadedDifference <= 1e-6 && plainDifference <= 1e-6,
          "uniform sampling: the same image with and without empty-space skipping");
        check(skipped.Samples < whole.Samples, "empty-space skipping skips samples");
      }
    }

    // Gradient opacity, unshaded and shaded.
    for (bool shade : { false, true })
    {
      const apvScenes::Scene g = Shaded(base, shade, true, 0.2);
      const vtkSmartPointer<vtkImageData> fixedG = RenderFixedPoint(g, half);
      const Ours oursG = RenderOurs(g, Mapper::UNIFORM_SAMPLING, half);
      const double rmseG = apvTest::RootMeanSquareDifference(fixedG, oursG.Image);
      const double rmseGPlain =
        apvTest::RootMeanSquareDifference(oursG.Image, shade ? uniform.Image : unshaded.Image);
      std::cout << base.Name << ": gradient opacity" << (shade ? ", shaded" : "")
                << ": RMSE against fixed point " << rmseG << " (without it: " << rmseGPlain
                << "), gradients " << oursG.Gradients << "\n";
      check(oursG.Gradients > 0, "gradient opacity evaluates gradients");
      check(rmseGPlain > 0.01, "gradient opacity changes the image");
      check(rmseG <= (shade ? bounds.Shaded : bounds.GradientOpacity),
        "gradient opacity against fixed point");
    }
  }
  return failures == 0 ? 0 : 1;
}
