// The adaptive default against a fine uniform render (1/8 voxel) of our own
// mapper, on the Marschner-Lobb signal, the iron protein and the CT. States
// the measured RMSE of the float RGBA images and the sample counts of both,
// and checks a bound.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkFloatArray.h"
#include "vtkPointData.h"

#include <cmath>
#include <iostream>

namespace
{
// Measured 5e-4 (iron protein) to 1.1e-3 (CT) with the value subdivision of
// steep cells (4.7e-3 on the CT without it, whatever the tolerances). The
// bound leaves room for treating each merged monotone interval as a linear
// ramp, but not for a lost extremum, an unsplit steep cell or a wrong
// segment length (those give several 1e-3 to 1e-2).
constexpr double MaximumRMSE = 0.003;

struct Render
{
  vtkNew<vtkImageData> Image;
  vtkIdType Samples = 0;
};

void RenderWith(const apvScenes::Scene& scene, int method, double step, Render& out)
{
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  mapper->SetSamplingMethod(method);
  mapper->SetSampleDistance(step);
  apvTest::SceneWindow view(scene, mapper, 160, 160);
  view.Window->Render();
  mapper->GetResultImage(out.Image);
  out.Samples = mapper->GetLastNumberOfSamples();
}

double RMSE(vtkImageData* a, vtkImageData* b)
{
  auto* x = vtkFloatArray::SafeDownCast(a->GetPointData()->GetArray("RGBA"));
  auto* y = vtkFloatArray::SafeDownCast(b->GetPointData()->GetArray("RGBA"));
  if (!x || !y || x->GetNumberOfValues() != y->GetNumberOfValues())
  {
    return HUGE_VAL;
  }
  double sum = 0.0;
  for (vtkIdType i = 0; i < x->GetNumberOfValues(); ++i)
  {
    const double d = x->GetValue(i) - y->GetValue(i);
    sum += d * d;
  }
  return std::sqrt(sum / x->GetNumberOfValues());
}
}

int TestAdaptiveVolumeMapperAdaptiveVersusUniform(int argc, char* argv[])
{
  const std::string cranium = apvTest::ArgumentAfter(argc, argv, "--cranium");
  const apvScenes::Scene scenes[] = { apvScenes::MakeMarschnerLobbScene(41),
    apvScenes::MakeIronProteinScene(apvTest::DataRoot(argc, argv) + "vtk-classic/ironProt.vtk"),
    apvScenes::MakeCraniumScene(cranium) };
  int failures = 0;
  for (const apvScenes::Scene& scene : scenes)
  {
    double spacing[3];
    scene.Image->GetSpacing(spacing);
    const double voxel = std::min(spacing[0], std::min(spacing[1], spacing[2]));
    Render adaptive, fine, half;
    RenderWith(scene, vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING, 0.0, adaptive);
    RenderWith(scene, vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING, voxel / 8, fine);
    RenderWith(scene, vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING, voxel / 2, half);
    const double rmse = RMSE(adaptive.Image, fine.Image);
    std::cout << "RMSE of the adaptive default against uniform at 1/8 voxel (" << scene.Name
              << ", premultiplied RGBA): " << rmse << " (bound " << MaximumRMSE << "); samples "
              << adaptive.Samples << " adaptive, " << fine.Samples
              << " uniform; for comparison uniform at 1/2 voxel: RMSE "
              << RMSE(half.Image, fine.Image) << " with " << half.Samples << " samples\n";
    failures += rmse <= MaximumRMSE ? 0 : 1;
  }
  return failures == 0 ? 0 : 1;
}
