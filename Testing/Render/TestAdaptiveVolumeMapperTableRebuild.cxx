// The preintegration table depends only on the transfer functions (and the
// depth normalisation): camera moves must reuse it, a transfer function
// change must rebuild it, exactly once.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkPiecewiseFunction.h"

#include <iostream>

int TestAdaptiveVolumeMapperTableRebuild(int, char*[])
{
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(17);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 64, 64);
  view.Window->Render();
  const int first = mapper->GetNumberOfTableBuilds();
  for (int frame = 0; frame < 3; ++frame)
  {
    view.Renderer->GetActiveCamera()->Azimuth(10.0);
    view.Renderer->ResetCameraClippingRange();
    view.Window->Render();
  }
  const int afterCamera = mapper->GetNumberOfTableBuilds();
  scene.Property->GetScalarOpacity()->AddPoint(0.8, 0.9);
  view.Window->Render();
  view.Window->Render();
  const int afterOpacity = mapper->GetNumberOfTableBuilds();
  mapper->SetSamplingMethodToUniform(); // sampling does not touch the table
  view.Window->Render();
  const int afterSampling = mapper->GetNumberOfTableBuilds();
  std::cout << "table builds: first " << first << ", after camera moves " << afterCamera
            << ", after an opacity change " << afterOpacity << ", after a sampling change "
            << afterSampling << "\n";
  return (first == 1 && afterCamera == 1 && afterOpacity == 2 && afterSampling == 2) ? 0 : 1;
}
