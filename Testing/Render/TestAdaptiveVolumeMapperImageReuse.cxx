// A render that would cast the last render's rays through the same data,
// transfer functions, options and opaque geometry reuses the last image
// (a window redrawn, another prop changed): no ray is cast and the window
// shows the same pixels. Everything that changes the image makes a new one:
// the camera, the window's size, the volume's matrix, the transfer
// functions, the scalars changed in place, a mapper option, and opaque
// geometry that moves.
#include "TestUtilities.h"
#include "vtkActor.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkSphereSource.h"

#include <iostream>
#include <string>
#include <vector>

int TestAdaptiveVolumeMapperImageReuse(int, char*[])
{
  int failures = 0;
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(21);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 80, 64);
  view.Window->SetOffScreenRendering(1);
  view.Window->Render();
  const vtkIdType samples = mapper->GetLastNumberOfSamples();
  const std::vector<unsigned char> first = [&]
  {
    vtkSmartPointer<vtkImageData> image = apvTest::Grab(view.Window);
    auto* p = static_cast<unsigned char*>(image->GetScalarPointer());
    return std::vector<unsigned char>(p, p + 3 * 80 * 64);
  }();

  // Renders once; `reuse` is what the render must do.
  auto expect = [&](bool reuse, const std::string& what)
  {
    const int before = mapper->GetNumberOfReusedImages();
    view.Window->Render();
    const bool reused = mapper->GetLastImageReused();
    const bool ok =
      reused == reuse && mapper->GetNumberOfReusedImages() == before + (reuse ? 1 : 0);
    std::cout << (ok ? "ok: " : "FAILED: ") << what << (reused ? " reused" : " rendered")
              << " the image\n";
    failures += ok ? 0 : 1;
  };

  expect(true, "an unchanged scene");
  {
    vtkSmartPointer<vtkImageData> image = apvTest::Grab(view.Window);
    auto* p = static_cast<unsigned char*>(image->GetScalarPointer());
    const bool same = std::equal(first.begin(), first.end(), p);
    const bool counted = mapper->GetLastNumberOfSamples() == samples;
    std::cout << (same && counted ? "ok" : "FAILED")
              << ": the reused image is drawn as it was, its samples still counted\n";
    failures += same && counted ? 0 : 1;
  }
  view.Renderer->SetBackground(0.1, 0.1, 0.1);
  expect(true, "a new background");
  view.Renderer->SetBackground(0.0, 0.0, 0.0);

  view.Renderer->GetActiveCamera()->Azimuth(5.0);
  expect(false, "a camera move");
  expect(true, "the moved camera unchanged");
  view.Window->SetSize(72, 64);
  expect(false, "a resized window");
  view.Volume->SetPosition(0.5, 0.0, 0.0);
  expect(false, "a moved volume");
  scene.Property->GetScalarOpacity()->AddPoint(0.8, 0.9);
  expect(false, "an opacity change");
  scene.Image->GetPointData()->GetScalars()->SetComponent(100, 0, 0.3);
  scene.Image->GetPointData()->GetScalars()->Modified();
  expect(false, "scalars changed in place");
  mapper->SetSamplingMethodToUniform();
  expect(false, "a mapper option");
  expect(true, "the same option again");

  // Opaque geometry: its depth is part of the key.
  double b[6];
  scene.Image->GetBounds(b);
  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]));
  sphere->SetRadius(0.2 * (b[1] - b[0]));
  vtkNew<vtkPolyDataMapper> sphereMapper;
  sphereMapper->SetInputConnection(sphere->GetOutputPort());
  vtkNew<vtkActor> ball;
  ball->SetMapper(sphereMapper);
  view.Renderer->AddActor(ball);
  expect(false, "a sphere added inside the volume");
  expect(true, "the sphere unchanged");
  ball->SetPosition(0.0, 0.0, 0.3 * (b[5] - b[4]));
  expect(false, "the sphere moved");
  return failures == 0 ? 0 : 1;
}
