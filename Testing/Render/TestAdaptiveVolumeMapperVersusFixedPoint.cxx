// Our mapper against vtkFixedPointVolumeRayCastMapper, both at a sample
// distance of half a voxel: the fixed-point mapper is most accurate there
// (finer steps drift brighter through its fixed-point compositing), so this
// is where "VTK's meaning" of the transfer functions is best compared. The
// test states and checks an RMSE bound on RGB in [0, 1], for uniform and for
// adaptive sampling, on the Marschner-Lobb signal and on the iron protein.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkFixedPointVolumeRayCastMapper.h"

#include <iostream>

namespace
{
// Two renderers that discretise the same integral differently (fixed point
// at 15 bits with sample-and-hold classification, ours preintegrated) were
// measured 2.5e-3 to 3.6e-3 apart on these scenes; a wrong opacity unit,
// colour premultiplication or ray geometry gives 1e-1 or more.
constexpr double MaximumRMSE = 0.01;

double Compare(const apvScenes::Scene& scene, int method)
{
  double spacing[3];
  scene.Image->GetSpacing(spacing);
  const double step = 0.5 * std::min(spacing[0], std::min(spacing[1], spacing[2]));

  vtkNew<vtkFixedPointVolumeRayCastMapper> reference;
  apvScenes::ConfigureFixedPoint(reference, step);
  apvTest::SceneWindow referenceView(scene, reference, 200, 200);
  referenceView.Window->Render();
  vtkSmartPointer<vtkImageData> expected = apvTest::Grab(referenceView.Window);

  vtkNew<vtkAdaptivePreintegratedVolumeMapper> ours;
  ours->SetSamplingMethod(method);
  ours->SetSampleDistance(step);
  apvTest::SceneWindow ourView(scene, ours, 200, 200);
  ourView.Window->Render();
  vtkSmartPointer<vtkImageData> actual = apvTest::Grab(ourView.Window);
  return apvTest::RootMeanSquareDifference(expected, actual);
}
}

int TestAdaptiveVolumeMapperVersusFixedPoint(int argc, char* argv[])
{
  const apvScenes::Scene scenes[] = { apvScenes::MakeMarschnerLobbScene(41),
    apvScenes::MakeIronProteinScene(apvTest::DataRoot(argc, argv) + "vtk-classic/ironProt.vtk") };
  int failures = 0;
  for (const apvScenes::Scene& scene : scenes)
  {
    for (int method : { vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING,
           vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING })
    {
      const double rmse = Compare(scene, method);
      const char* name =
        method == vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING ? "uniform" : "adaptive";
      std::cout << "RMSE against vtkFixedPointVolumeRayCastMapper (" << scene.Name << ", " << name
                << ", step 0.5 voxel): " << rmse << " (bound " << MaximumRMSE << ")\n";
      if (!(rmse <= MaximumRMSE))
      {
        ++failures;
      }
    }
  }
  return failures == 0 ? 0 : 1;
}
