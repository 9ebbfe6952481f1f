// Regression image with the camera inside the volume (Marschner-Lobb
// signal): rays start at the near plane, inside the data.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkRegressionTestImage.h"

int TestAdaptiveVolumeMapperCameraInside(int argc, char* argv[])
{
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(41);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 300, 300);
  vtkCamera* camera = view.Renderer->GetActiveCamera();
  camera->SetPosition(0.2, -0.3, 0.4);
  camera->SetFocalPoint(0.0, 1.0, 0.0);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(70.0);
  camera->SetClippingRange(0.01, 10.0);
  view.Window->Render();
  if (mapper->GetLastNumberOfSamples() == 0)
  {
    cerr << "no sample taken with the camera inside the volume\n";
    return 1;
  }
  const int result = vtkRegressionTestImageThreshold(view.Window, 0.05);
  return result == vtkRegressionTester::PASSED ? 0 : 1;
}
