// Regression image of a real dataset: VTK's iron protein density (68^3
// uchar), parallel projection.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkRegressionTestImage.h"

int TestAdaptiveVolumeMapperIronProtein(int argc, char* argv[])
{
  const apvScenes::Scene scene =
    apvScenes::MakeIronProteinScene(apvTest::DataRoot(argc, argv) + "vtk-classic/ironProt.vtk");
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 300, 300);
  view.Renderer->GetActiveCamera()->ParallelProjectionOn();
  view.Renderer->ResetCamera(scene.Image->GetBounds());
  view.Window->Render();
  const int result = vtkRegressionTestImageThreshold(view.Window, 0.05);
  return result == vtkRegressionTester::PASSED ? 0 : 1;
}
