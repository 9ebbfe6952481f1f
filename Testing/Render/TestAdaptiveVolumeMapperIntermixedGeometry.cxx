// Opaque geometry in the same renderer stops each ray at the depth buffer,
// pixel by pixel (IntermixIntersectingGeometry):
// - a plane inside the volume, across half the view: behind it the rays
//   stop exactly where a far clipping plane at the same depth stops them
//   (parallel projection: the plane is perpendicular to the rays); beside
//   it the image is the volume alone's;
// - the window equals the volume's premultiplied image composited by hand
//   over the geometry rendered alone (within 8-bit rounding);
// - a plane in front of the whole volume hides it where it covers it;
// - the depth buffer is read only when there is opaque geometry, and not
//   at all with IntermixIntersectingGeometry off.
#include "TestUtilities.h"
#include "vtkActor.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkFloatArray.h"
#include "vtkPlaneSource.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace
{
constexpr int Size = 96;

std::vector<float> ResultRGBA(vtkAdaptivePreintegratedVolumeMapper* mapper)
{
  vtkNew<vtkImageData> image;
  if (!mapper->GetResultImage(image))
  {
    return {};
  }
  auto* rgba = vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("RGBA"));
  return std::vector<float>(rgba->GetPointer(0), rgba->GetPointer(0) + 4 * Size * Size);
}

std::vector<unsigned char> WindowRGB(vtkRenderWindow* window)
{
  vtkSmartPointer<vtkImageData> image = apvTest::Grab(window);
  auto* rgb = static_cast<unsigned char*>(image->GetScalarPointer());
  return std::vector<unsigned char>(rgb, rgb + 3 * Size * Size);
}

// Largest difference of the RGBA of pixels with `select(x)` true.
template <typename Select>
double MaxDifference(const std::vector<float>& a, const std::vector<float>& b, Select select)
{
  double d = 0.0;
  for (int y = 0; y < Size; ++y)
  {
    for (int x = 0; x < Size; ++x)
    {
      if (select(x))
      {
        for (int c = 0; c < 4; ++c)
        {
          const std::size_t k = 4 * (std::size_t(y) * Size + x) + c;
          d = std::max(d, double(std::abs(a[k] - b[k])));
        }
      }
    }
  }
  return d;
}
}

int TestAdaptiveVolumeMapperIntermixedGeometry(int, char*[])
{
  int failures = 0;
  auto check = [&](bool ok, const std::string& what)
  {
    std::cout << (ok ? "ok: " : "FAILED: ") << what << "\n";
    failures += ok ? 0 : 1;
  };

  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(33);
  double b[6];
  scene.Image->GetBounds(b);
  const double centre[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  const double half = 0.5 * (b[1] - b[0]);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, Size, Size);
  view.Window->SetOffScreenRendering(1);
  // Down -z with a parallel projection: the camera 4 half-sizes above the
  // centre, the near plane above the volume, the far plane below it.
  const double distance = 4.0 * half;
  vtkCamera* camera = view.Renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  camera->SetFocalPoint(centre);
  camera->SetPosition(centre[0], centre[1], centre[2] + distance);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetParallelScale(1.05 * half);
  const double nearDistance = distance - 2.0 * half, farDistance = distance + 2.0 * half;
  camera->SetClippingRange(nearDistance, farDistance);

  // The volume alone.
  view.Window->Render();
  const std::vector<float> alone = ResultRGBA(mapper);
  check(!mapper->GetLastIntermixedGeometry(), "a volume alone reads no depth buffer");

  // The same view, its far plane at the volume's centre: the reference for
  // rays stopped there.
  camera->SetClippingRange(nearDistance, distance);
  view.Window->Render();
  const std::vector<float> clipped = ResultRGBA(mapper);
  camera->SetClippingRange(nearDistance, farDistance);

  // An opaque plane at the centre's depth over the left half of the view
  // (x below the centre), wider than the volume elsewhere.
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(b[0] - half, b[2] - half, centre[2]);
  plane->SetPoint1(centre[0], b[2] - half, centre[2]);
  plane->SetPoint2(b[0] - half, b[3] + half, centre[2]);
  vtkNew<vtkPolyDataMapper> planeMapper;
  planeMapper->SetInputConnection(plane->GetOutputPort());
  vtkNew<vtkActor> planeActor;
  planeActor->SetMapper(planeMapper);
  planeActor->GetProperty()->SetColor(0.2, 0.8, 0.3);
  planeActor->GetProperty()->SetAmbient(1.0);
  planeActor->GetProperty()->SetDiffuse(0.0);
  view.Renderer->AddActor(planeActor);
  view.Window->Render();
  const std::vector<float> inside = ResultRGBA(mapper);
  const std::vector<unsigned char> window = WindowRGB(view.Window);
  check(mapper->GetLastIntermixedGeometry(), "opaque geometry: the depth buffer was read");
  // Columns clear of the plane's edge (pixel centres within a pixel of it).
  const int edge = Size / 2;
  auto covered = [edge](int x) { return x < edge - 1; };
  auto beside = [edge](int x) { return x > edge + 1; };
  const double behind = MaxDifference(inside, clipped, covered);
  const double besides = MaxDifference(inside, alone, beside);
  const double changed = MaxDifference(alone, clipped, covered);
  std::cout << "behind the plane: max difference to the far-clipped view " << behind
            << " (the plane changes the image by " << changed << "); beside it " << besides << "\n";
  check(changed > 0.05, "the plane hides a visible part of the volume");
  // Depth buffer: 24 bits over the clipping range (4 half-sizes): the stop
  // moves by under 1e-6 of a voxel; what remains is float rounding.
  check(behind <= 1e-5, "behind the plane the rays stop at its depth");
  check(besides == 0.0, "beside the plane the image is the volume alone's");

  // The window: the volume's image over the plane, by hand.
  planeActor->VisibilityOn();
  vtkVolume* volume = view.Volume;
  volume->VisibilityOff();
  view.Window->Render();
  const std::vector<unsigned char> geometry = WindowRGB(view.Window);
  volume->VisibilityOn();
  double worst = 0.0;
  for (int p = 0; p < Size * Size; ++p)
  {
    const float a = std::min(1.0f, inside[4 * std::size_t(p) + 3]);
    for (int c = 0; c < 3; ++c)
    {
      const double expected = 255.0 * std::min(1.0f, inside[4 * std::size_t(p) + c]) +
        (1.0 - a) * geometry[3 * std::size_t(p) + c];
      worst = std::max(worst, std::abs(expected - window[3 * std::size_t(p) + c]));
    }
  }
  std::cout << "window against the image composited by hand over the geometry: max " << worst
            << "/255\n";
  check(worst <= 1.5, "the window is the volume over the geometry, pixel by pixel");

  // A plane in front of the whole volume hides what it covers.
  plane->SetCenter(plane->GetCenter()[0], plane->GetCenter()[1], b[5] + 0.5 * half);
  view.Window->Render();
  const std::vector<float> front = ResultRGBA(mapper);
  double hidden = 0.0;
  for (int y = 0; y < Size; ++y)
  {
    for (int x = 0; x < edge - 1; ++x)
    {
      hidden = std::max(hidden, double(front[4 * (std::size_t(y) * Size + x) + 3]));
    }
  }
  check(hidden == 0.0,
    "a plane in front of the volume hides it (largest alpha behind it " + std::to_string(hidden) +
      ")");
  check(MaxDifference(front, alone, beside) == 0.0, "beside that plane, the volume alone");

  // Off: the depth buffer is not read and the rays run through.
  mapper->IntermixIntersectingGeometryOff();
  view.Window->Render();
  check(!mapper->GetLastIntermixedGeometry(), "IntermixIntersectingGeometry off reads nothing");
  check(MaxDifference(ResultRGBA(mapper), alone, [](int) { return true; }) == 0.0,
    "IntermixIntersectingGeometry off renders the volume alone's image");
  return failures == 0 ? 0 : 1;
}
