// Geometry the mapper must get right beyond the regression scenes:
// - a volume scaled by its vtkVolume matrix renders like the same volume
//   with the scaled spacing (the step and tolerances follow world units);
// - with the eye inside the volume and the volume's centre behind it, the
//   image still reaches the window.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkFloatArray.h"
#include "vtkPointData.h"

#include <algorithm>
#include <cmath>
#include <iostream>

namespace
{
vtkSmartPointer<vtkImageData> Field(double spacing)
{
  const apvScenes::Scene ml = apvScenes::MakeMarschnerLobbScene(24);
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->DeepCopy(ml.Image);
  image->SetSpacing(spacing, spacing, spacing);
  image->SetOrigin(0.0, 0.0, 0.0);
  return image;
}

struct Result
{
  vtkNew<vtkImageData> Image;
  vtkIdType Samples = 0;
};

void Render(vtkImageData* image, double scale, int method, Result& out)
{
  apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(24);
  scene.Image = image;
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  mapper->SetSamplingMethod(method);
  apvTest::SceneWindow view(scene, mapper, 80, 80);
  view.Volume->SetScale(scale);
  double bounds[6];
  view.Volume->GetBounds(bounds);
  view.Renderer->ResetCamera(bounds);
  view.Window->Render();
  mapper->GetResultImage(out.Image);
  out.Samples = mapper->GetLastNumberOfSamples();
}

double MaxDifference(vtkImageData* a, vtkImageData* b)
{
  auto* x = vtkFloatArray::SafeDownCast(a->GetPointData()->GetArray("RGBA"));
  auto* y = vtkFloatArray::SafeDownCast(b->GetPointData()->GetArray("RGBA"));
  double d = 0.0;
  for (vtkIdType i = 0; i < x->GetNumberOfValues(); ++i)
  {
    d = std::max(d, static_cast<double>(std::fabs(x->GetValue(i) - y->GetValue(i))));
  }
  return d;
}
}

int TestAdaptiveVolumeMapperGeometry(int, char*[])
{
  bool ok = true;
  for (int method : { vtkAdaptivePreintegratedVolumeMapper::UNIFORM_SAMPLING,
         vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING })
  {
    Result spaced, scaled;
    Render(Field(0.1), 1.0, method, spaced);
    Render(Field(1.0), 0.1, method, scaled);
    const double d = MaxDifference(spaced.Image, scaled.Image);
    std::cout << (method == vtkAdaptivePreintegratedVolumeMapper::ADAPTIVE_SAMPLING ? "adaptive"
                                                                                    : "uniform")
              << ": spacing 0.1 against scale 0.1: samples " << spaced.Samples << " and "
              << scaled.Samples << ", max |dRGBA| " << d << "\n";
    ok &= d < 1e-4 && spaced.Samples == scaled.Samples;
  }

  // Eye inside, near a corner, looking away from the centre.
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(24);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 64, 64);
  vtkCamera* camera = view.Renderer->GetActiveCamera();
  camera->SetPosition(-0.6, -0.6, -0.6);
  camera->SetFocalPoint(-1.0, -1.0, -0.2);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(90.0);
  camera->SetClippingRange(0.01, 10.0);
  view.Window->Render();
  vtkNew<vtkImageData> result;
  mapper->GetResultImage(result);
  auto* rgba = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
  double alpha = 0.0;
  for (vtkIdType p = 0; p < rgba->GetNumberOfTuples(); ++p)
  {
    alpha += rgba->GetComponent(p, 3);
  }
  // The window shows that image, pixel by pixel (over the black
  // background: the premultiplied colour itself, to 8-bit rounding).
  vtkSmartPointer<vtkImageData> shown = apvTest::Grab(view.Window);
  const unsigned char* pixels = static_cast<unsigned char*>(shown->GetScalarPointer());
  double worst = 0.0;
  const bool sameSize = shown->GetNumberOfPoints() == rgba->GetNumberOfTuples();
  for (vtkIdType p = 0; sameSize && p < rgba->GetNumberOfTuples(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double expected = std::min(1.0, std::max(0.0, double(rgba->GetComponent(p, c))));
      worst = std::max(worst, std::abs(pixels[3 * p + c] / 255.0 - expected));
    }
  }
  std::cout << "eye inside, centre behind: image alpha sum " << alpha
            << ", largest difference between the window and the image " << worst * 255.0
            << "/255\n";
  ok &= alpha > 1.0 && sameSize && worst <= 1.0 / 255.0;
  return ok ? 0 : 1;
}
