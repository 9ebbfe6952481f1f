/**
 * @file TestUtilities.h
 * @brief What the regression tests share: the data folder from -D, a render
 * window for a scene, and image statistics.
 */
#ifndef apv_TestUtilities_h
#define apv_TestUtilities_h

#include "Scenes.h"

#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkTestUtilities.h"
#include "vtkVolume.h"
#include "vtkVolumeMapper.h"
#include "vtkWindowToImageFilter.h"

#include <cmath>
#include <memory>
#include <string>

namespace apvTest
{

/// The command-line argument after `flag` (e.g. "-T", "--cranium"), or
/// `fallback` when there is none.
inline std::string ArgumentAfter(
  int argc, char* argv[], const std::string& flag, const std::string& fallback = "")
{
  for (int i = 1; i + 1 < argc; ++i)
  {
    if (flag == argv[i])
    {
      return argv[i + 1];
    }
  }
  return fallback;
}

/// The folder given with -D (the shared real data), with a trailing slash.
inline std::string DataRoot(int argc, char* argv[])
{
  return ArgumentAfter(argc, argv, "-D", ".") + "/";
}

/// A window of the given size showing `mapper` on the scene's volume.
struct SceneWindow
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkVolume> Volume;

  SceneWindow(const apvScenes::Scene& scene, vtkVolumeMapper* mapper, int width, int height)
  {
    mapper->SetInputData(scene.Image);
    this->Volume->SetMapper(mapper);
    this->Volume->SetProperty(scene.Property);
    this->Renderer->AddVolume(this->Volume);
    this->Renderer->SetBackground(0.0, 0.0, 0.0);
    this->Window->SetMultiSamples(0);
    this->Window->SetSize(width, height);
    this->Window->AddRenderer(this->Renderer);
    apvScenes::PlaceCamera(scene, this->Renderer);
  }
};

/// The window's RGB image as 8-bit values.
inline vtkSmartPointer<vtkImageData> Grab(vtkRenderWindow* window)
{
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkSmartPointer<vtkImageData> image = grab->GetOutput();
  return image;
}

/// Root mean square difference of two RGB uchar images, on [0, 1].
inline double RootMeanSquareDifference(vtkImageData* a, vtkImageData* b)
{
  const vtkIdType n = a->GetNumberOfPoints();
  if (n == 0 || n != b->GetNumberOfPoints())
  {
    return HUGE_VAL;
  }
  const unsigned char* pa = static_cast<unsigned char*>(a->GetScalarPointer());
  const unsigned char* pb = static_cast<unsigned char*>(b->GetScalarPointer());
  double sum = 0.0;
  for (vtkIdType i = 0; i < 3 * n; ++i)
  {
    const double d = (pa[i] - pb[i]) / 255.0;
    sum += d * d;
  }
  return std::sqrt(sum / (3.0 * n));
}

} // namespace apvTest

#endif
