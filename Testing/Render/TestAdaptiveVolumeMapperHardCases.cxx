// Numerically hard scenes through the whole mapper: NaN and infinite holes, values near
// 1e30, a fully opaque step transfer function, a constant field, and a ray
// grazing the volume's faces, and viewports of zero width or height. The
// images must be finite, in [0, 1], and show what they should.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkMarschnerLobbSource.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTestErrorObserver.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

namespace
{
/// A 24^3 double field: the Marschner-Lobb signal times `scale`, with a ball
/// of radius 0.3 at the centre set to `hole` (NaN by default) when `holes`.
vtkSmartPointer<vtkImageData> MakeField(
  double scale, bool holes, bool constant, double hole = std::numeric_limits<double>::quiet_NaN())
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  const int n = 24;
  image->SetDimensions(n, n, n);
  image->SetSpacing(2.0 / (n - 1), 2.0 / (n - 1), 2.0 / (n - 1));
  image->SetOrigin(-1.0, -1.0, -1.0);
  vtkNew<vtkDoubleArray> values;
  values->SetName("values");
  values->SetNumberOfTuples(image->GetNumberOfPoints());
  for (vtkIdType id = 0; id < image->GetNumberOfPoints(); ++id)
  {
    double p[3];
    image->GetPoint(id, p);
    double v = constant ? 0.75 : vtkMarschnerLobbSource::Evaluate(p[0], p[1], p[2], 6.0, 0.25);
    if (holes && p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 0.09)
    {
      v = hole;
    }
    values->SetValue(id, v * scale);
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty(double scale, bool opaqueStep)
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.2, 0.4, 1.0);
  color->AddRGBPoint(scale, 1.0, 0.6, 0.2);
  vtkNew<vtkPiecewiseFunction> opacity;
  if (opaqueStep)
  {
    opacity->AddPoint(0.0, 0.0);
    opacity->AddPoint(0.5 * scale, 0.0);
    opacity->AddPoint(0.5 * scale + 1e-9 * scale, 1.0);
    opacity->AddPoint(scale, 1.0);
  }
  else
  {
    opacity->AddPoint(0.0, 0.0);
    opacity->AddPoint(scale, 0.5);
  }
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(0.1);
  property->SetInterpolationTypeToLinear();
  return property;
}

/// Renders and checks the float image; returns the number of visible pixels
/// or -1 when a value is not finite or outside [0, 1].
int RenderAndCheck(const char* name, vtkImageData* field, vtkVolumeProperty* property,
  void (*adjust)(vtkCamera*) = nullptr, std::vector<float>* image = nullptr)
{
  apvScenes::Scene scene;
  scene.Image = field;
  scene.Property = property;
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 96, 96);
  if (adjust)
  {
    adjust(view.Renderer->GetActiveCamera());
    view.Renderer->ResetCameraClippingRange();
  }
  view.Window->Render();
  vtkNew<vtkImageData> result;
  if (!mapper->GetResultImage(result))
  {
    std::cerr << name << ": no image\n";
    return -1;
  }
  auto* rgba = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
  if (image)
  {
    image->assign(rgba->GetPointer(0), rgba->GetPointer(0) + 4 * rgba->GetNumberOfTuples());
  }
  int visible = 0;
  for (vtkIdType p = 0; p < rgba->GetNumberOfTuples(); ++p)
  {
    for (int c = 0; c < 4; ++c)
    {
      const float v = rgba->GetComponent(p, c);
      if (!std::isfinite(v) || v < 0.0f || v > 1.0f + 1e-6f)
      {
        std::cerr << name << ": pixel " << p << " channel " << c << " is " << v << "\n";
        return -1;
      }
    }
    // Premultiplied: colour never exceeds opacity.
    for (int c = 0; c < 3; ++c)
    {
      if (rgba->GetComponent(p, c) > rgba->GetComponent(p, 3) + 1e-5f)
      {
        std::cerr << name << ": pixel " << p << " is not premultiplied\n";
        return -1;
      }
    }
    visible += rgba->GetComponent(p, 3) > 0.01f ? 1 : 0;
  }
  std::cout << name << ": " << visible << " visible pixels, " << mapper->GetLastNumberOfSamples()
            << " samples\n";
  return visible;
}

/// A viewport of zero width, zero height or both (a view collapsed in a
/// layout): the render returns, with no error, no image and nothing
/// drawn; the viewport restored, the next render shows the volume. Single
/// block, and a composite input (the distributed frame's path).
bool ZeroSizeViewports(bool composite)
{
  const char* kind = composite ? "composite input" : "image input";
  apvScenes::Scene scene;
  scene.Image = MakeField(1.0, false, false);
  scene.Property = MakeProperty(1.0, false);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  vtkNew<vtkTest::ErrorObserver> errors;
  mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  mapper->AddObserver(vtkCommand::WarningEvent, errors);
  apvTest::SceneWindow view(scene, mapper, 64, 64);
  vtkNew<vtkMultiBlockDataSet> blocks;
  if (composite)
  {
    blocks->SetBlock(0, scene.Image);
    mapper->SetInputDataObject(blocks);
  }
  bool ok = true;
  const double viewports[3][4] = { { 0.5, 0.0, 0.5, 1.0 }, { 0.0, 0.5, 1.0, 0.5 },
    { 0.3, 0.3, 0.3, 0.3 } };
  for (const auto& viewport : viewports)
  {
    view.Renderer->SetViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
    view.Window->Render();
    int width = 0, height = 0, origin[2];
    view.Renderer->GetTiledSizeAndOrigin(&width, &height, origin, origin + 1);
    vtkNew<vtkImageData> result;
    const bool hasImage = mapper->GetResultImage(result);
    const vtkIdType pixels = hasImage ? result->GetNumberOfPoints() : 0;
    std::cout << kind << ", viewport " << width << " x " << height << ": "
              << (errors->GetError() || errors->GetWarning() ? errors->GetErrorMessage()
                                                             : "no error")
              << ", image of " << pixels << " pixels\n";
    if (width * height != 0)
    {
      std::cerr << kind << ": the viewport was meant to be empty\n";
      ok = false;
    }
    if (errors->GetError() || errors->GetWarning() || pixels != 0)
    {
      std::cerr << kind << ": a zero-size viewport gave an error or an image\n";
      ok = false;
    }
    errors->Clear();
  }
  view.Renderer->SetViewport(0.0, 0.0, 1.0, 1.0);
  view.Window->Render();
  vtkNew<vtkImageData> result;
  const bool shown = mapper->GetResultImage(result) && result->GetNumberOfPoints() == 64 * 64 &&
    result->GetPointData()->GetArray("RGBA")->GetRange(3)[1] > 0.1;
  if (!shown || errors->GetError())
  {
    std::cerr << kind << ": the restored viewport does not show the volume\n";
    ok = false;
  }
  return ok;
}
}

/// A volume the renderer does not render (culled out of view, or hidden)
/// after a frame that drew it: the result is that frame's, empty and of its
/// size, with no samples; not the earlier frame's image. Looking back
/// renders it again.
bool UndrawnFrames()
{
  apvScenes::Scene scene;
  scene.Image = MakeField(1.0, false, false);
  scene.Property = MakeProperty(1.0, false);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 48, 40);
  const auto result = [&](const char* what, bool drawn)
  {
    view.Window->Render();
    vtkNew<vtkImageData> image;
    const bool has = mapper->GetResultImage(image);
    const double alpha = has ? image->GetPointData()->GetArray("RGBA")->GetRange(3)[1] : -1.0;
    const bool sized = has && image->GetNumberOfPoints() == 48 * 40;
    std::cout << what << ": image " << (sized ? "of the viewport" : "missing or mis-sized")
              << ", largest alpha " << alpha << ", " << mapper->GetLastNumberOfSamples()
              << " samples\n";
    const bool ok = sized &&
      (drawn ? alpha > 0.1 && mapper->GetLastNumberOfSamples() > 0
             : alpha == 0.0 && mapper->GetLastNumberOfSamples() == 0);
    if (!ok)
    {
      std::cerr << what << ": expected " << (drawn ? "the volume" : "an empty image") << "\n";
    }
    return ok;
  };
  vtkCamera* camera = view.Renderer->GetActiveCamera();
  double position[3], focal[3];
  camera->GetPosition(position);
  camera->GetFocalPoint(focal);
  bool ok = result("in view", true);
  // Turned to look the other way: the culler drops the volume.
  camera->SetFocalPoint(
    2.0 * position[0] - focal[0], 2.0 * position[1] - focal[1], 2.0 * position[2] - focal[2]);
  ok &= result("looking away (culled)", false);
  camera->SetFocalPoint(focal);
  ok &= result("looking back", true);
  view.Volume->VisibilityOff();
  ok &= result("hidden", false);
  view.Volume->VisibilityOn();
  ok &= result("shown again", true);
  return ok;
}

int TestAdaptiveVolumeMapperHardCases(int, char*[])
{
  bool ok = true;
  ok &= RenderAndCheck("NaN holes", MakeField(1.0, true, false), MakeProperty(1.0, false)) > 100;
  // Infinite values are holes as NaN are (every cell that touches one is
  // empty): the same image, bit for bit.
  std::vector<float> nanImage, infImage, negInfImage;
  RenderAndCheck(
    "NaN holes, kept", MakeField(1.0, true, false), MakeProperty(1.0, false), nullptr, &nanImage);
  ok &= RenderAndCheck("+inf holes",
          MakeField(1.0, true, false, std::numeric_limits<double>::infinity()),
          MakeProperty(1.0, false), nullptr, &infImage) > 100;
  ok &= RenderAndCheck("-inf holes",
          MakeField(1.0, true, false, -std::numeric_limits<double>::infinity()),
          MakeProperty(1.0, false), nullptr, &negInfImage) > 100;
  if (infImage != nanImage || negInfImage != nanImage)
  {
    std::cerr << "infinite holes do not render as NaN holes\n";
    ok = false;
  }
  ok &= RenderAndCheck(
          "values near 1e30", MakeField(1e30, true, false), MakeProperty(1e30, false)) > 100;
  const int opaque =
    RenderAndCheck("opaque step", MakeField(1.0, false, false), MakeProperty(1.0, true));
  ok &= opaque > 100;
  ok &=
    RenderAndCheck("constant field", MakeField(1.0, false, true), MakeProperty(1.0, false)) > 100;
  // Looking exactly along a face: rays graze the boundary planes. The
  // image must show the volume (3444 of 9216 pixels measured) and be what
  // the same view a hair off the face gives: the rays on the plane are
  // neither lost nor doubled (measured: the images differ by at most 6e-8, one
  // float rounding).
  std::vector<float> along, beside;
  const int grazing = RenderAndCheck(
    "grazing", MakeField(1.0, false, false), MakeProperty(1.0, false),
    [](vtkCamera* camera)
    {
      camera->SetFocalPoint(0.0, 1.0, 1.0);
      camera->SetPosition(0.0, 1.0, 6.0);
      camera->SetViewUp(0.0, 1.0, 0.0);
    },
    &along);
  const int off = RenderAndCheck(
    "grazing, 1e-9 off the face", MakeField(1.0, false, false), MakeProperty(1.0, false),
    [](vtkCamera* camera)
    {
      camera->SetFocalPoint(0.0, 1.0 - 1e-9, 1.0);
      camera->SetPosition(0.0, 1.0 - 1e-9, 6.0);
      camera->SetViewUp(0.0, 1.0, 0.0);
    },
    &beside);
  ok &= grazing > 1000 && off > 1000 && along.size() == beside.size();
  double largest = 0.0;
  for (std::size_t k = 0; k < std::min(along.size(), beside.size()); ++k)
  {
    largest = std::max(largest, static_cast<double>(std::fabs(along[k] - beside[k])));
  }
  std::cout << "grazing against 1e-9 off the face: largest difference " << largest << "\n";
  ok &= largest <= 5e-7;
  ok &= ZeroSizeViewports(false);
  ok &= ZeroSizeViewports(true);
  ok &= UndrawnFrames();
  return ok ? 0 : 1;
}
