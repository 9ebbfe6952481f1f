// The image on the screen is the mapper's float image, pixel for pixel:
// every pixel of the 8-bit read-back is its float RGB (premultiplied, over
// the black background) rounded, within one level (the framebuffer's own
// rounding). vtkRayCastImageDisplayHelper, which the mapper used before,
// stretched the image by W / (W - 1) and blended neighbouring pixels.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkFloatArray.h"
#include "vtkPointData.h"
#include "vtkUnsignedCharArray.h"

#include <cmath>
#include <iostream>

int TestAdaptiveVolumeMapperDisplay(int, char*[])
{
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(41);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  const int width = 97, height = 61; // odd sizes: a stretch cannot hide
  apvTest::SceneWindow view(scene, mapper, width, height);
  view.Window->Render();
  vtkNew<vtkImageData> result;
  if (!mapper->GetResultImage(result))
  {
    std::cerr << "no result image\n";
    return 1;
  }
  vtkSmartPointer<vtkImageData> screen = apvTest::Grab(view.Window);
  int dims[3];
  screen->GetDimensions(dims);
  if (dims[0] != width || dims[1] != height)
  {
    std::cerr << "read-back is " << dims[0] << " x " << dims[1] << "\n";
    return 1;
  }
  const float* rgba =
    vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"))->GetPointer(0);
  const unsigned char* rgb =
    vtkUnsignedCharArray::SafeDownCast(screen->GetPointData()->GetScalars())->GetPointer(0);
  int off = 0, far = 0, lit = 0;
  for (int p = 0; p < width * height; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const float v = std::min(1.0f, std::max(0.0f, rgba[4 * p + c]));
      const int expected = static_cast<int>(std::lround(255.0f * v));
      const int got = rgb[3 * p + c];
      off += got != expected;
      far += std::abs(got - expected) > 1;
      lit += expected > 8;
    }
  }
  std::cout << width * height * 3 << " channels, " << lit << " lit, " << off
            << " off by one level, " << far << " by more\n";
  if (far > 0 || lit < 1000)
  {
    std::cerr << "the screen is not the float image\n";
    return 1;
  }
  return 0;
}
