// Regression image: the Marschner-Lobb signal (41^3), perspective camera,
// adaptive sampling with the default options.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkRegressionTestImage.h"

int TestAdaptiveVolumeMapperMarschnerLobb(int argc, char* argv[])
{
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(41);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 300, 300);
  view.Window->Render();
  cout << "samples: " << mapper->GetLastNumberOfSamples() << "\n";
  const int result = vtkRegressionTestImageThreshold(view.Window, 0.05);
  return result == vtkRegressionTester::PASSED ? 0 : 1;
}
