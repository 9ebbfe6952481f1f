// Regression image of a real CT (the InVesalius skull, 256 x 256 x 108
// int16): the project's default scene.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkRegressionTestImage.h"

int TestAdaptiveVolumeMapperCranium(int argc, char* argv[])
{
  const std::string raw = apvTest::ArgumentAfter(argc, argv, "--cranium");
  const apvScenes::Scene scene = apvScenes::MakeCraniumScene(raw);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 300, 300);
  view.Window->Render();
  const int result = vtkRegressionTestImageThreshold(view.Window, 0.05);
  return result == vtkRegressionTester::PASSED ? 0 : 1;
}
