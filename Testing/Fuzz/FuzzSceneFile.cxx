// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the scene-file parser (issue 12, section 5). The input is a
// scene file. It is either read, or refused with a SceneError, which is
// what SCENES.md promises for every bad file; any other exception, a
// crash or a hang is a bug. A scene that reads is taken further, as the
// command line does: its volume property and camera are built, and an
// analytic (marschner-lobb) volume small enough for a fuzzer is made.
#include "FuzzBytes.h"

#include "SceneFile.h"

#include "vtkCamera.h"
#include "vtkNew.h"
#include "vtkObject.h"

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  // The readers' complaints are the expected outcome, not news.
  vtkObject::GlobalWarningDisplayOff();
  const std::string path = apvFuzz::WriteScratch("scene.json", data, size);
  apvScenes::SceneDescription scene;
  try
  {
    scene = apvScenes::ReadSceneFile(path);
  }
  catch (const apvScenes::SceneError& e)
  {
    APV_FUZZ_CHECK(std::string(e.what()).find(path) != std::string::npos ||
        std::string(e.what()).find("scene.json") != std::string::npos,
      "a scene file's error names the file");
    return 0;
  }
  APV_FUZZ_CHECK(scene.ImageSize[0] > 0 && scene.ImageSize[1] > 0, "a read scene has an image");
  vtkSmartPointer<vtkVolumeProperty> property =
    apvScenes::MakeVolumeProperty(scene.TransferFunction);
  APV_FUZZ_CHECK(property != nullptr, "a read scene has a volume property");
  vtkNew<vtkCamera> camera;
  apvScenes::ApplyCamera(scene.Camera, camera);
  const apvScenes::VolumeDescription& volume = scene.Volume;
  if (volume.Format == "marschner-lobb" && volume.Dims &&
    double((*volume.Dims)[0]) * (*volume.Dims)[1] * (*volume.Dims)[2] <= 4096.0)
  {
    try
    {
      vtkSmartPointer<vtkImageData> image = apvScenes::ReadVolume(volume);
      APV_FUZZ_CHECK(image != nullptr, "a volume that reads is an image");
    }
    catch (const apvScenes::SceneError&)
    {
    }
  }
  return 0;
}
