/**
 * @file Scenes.h
 * @brief The scenes that the command-line renderer, the regression tests and
 * the benchmarks share: a volume, its transfer functions and a camera.
 */
#ifndef apv_Scenes_h
#define apv_Scenes_h

#include "SceneFile.h"

#include "vtkImageData.h" // For Scene::Image
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h" // For Scene::Property

#include <optional>
#include <string>

class vtkFixedPointVolumeRayCastMapper;
class vtkGPUVolumeRayCastMapper;
class vtkRenderer;

namespace apvScenes
{

struct Scene
{
  std::string Name;
  vtkSmartPointer<vtkImageData> Image;
  vtkSmartPointer<vtkVolumeProperty> Property;
  double ViewFrom[3] = { 0.0, 0.0, 1.0 }; ///< direction from the volume's centre to the camera
  double ViewUp[3] = { 0.0, 1.0, 0.0 };
  double Azimuth = 0.0;   ///< then this camera azimuth (degrees)
  double Elevation = 0.0; ///< camera elevation (degrees)
  double Zoom = 1.0;
  /// A scene file's explicit camera, image size and background; when set,
  /// PlaceCamera uses it instead of the view direction above.
  std::optional<SceneDescription> File;
};

/// The scene of a scene file (SceneFile.h): reads its volume. Throws
/// SceneError naming the key or path.
Scene LoadSceneFile(const std::string& path);

/// Piece `piece` of `pieces` of the scene file's volume: z slabs of VTK's
/// extent split (neighbours share a point layer), read alone where the
/// format allows (ReadVolume). A piece without a cell is an empty image.
Scene LoadSceneFile(const std::string& path, int piece, int pieces);

/// The CT of a skull (InVesalius example, raw little-endian int16,
/// 256 x 256 x 108, spacing 0.957 0.957 1.5 mm) with skin and bone.
Scene MakeCraniumScene(const std::string& rawFile);

/// The iron protein electron density (VTK's ironProt.vtk, 68^3 uchar).
Scene MakeIronProteinScene(const std::string& vtkFile);

/// The Marschner-Lobb signal on `points`^3 grid points in [-1, 1]^3.
Scene MakeMarschnerLobbScene(int points);

/// Looks up a scene by name: "cranium", "ironprot", "ml" (file arguments
/// as above); throws std::runtime_error with the reason on failure.
Scene MakeScene(const std::string& name, const std::string& file, int size = 41);

/// Resets the renderer's camera to look at the scene's volume from the
/// scene's azimuth/elevation/zoom, or sets a scene file's camera; and
/// lights the scene with one headlight whose ambient, diffuse and specular
/// colours are white (replacing the renderer's lights), so that a lit
/// volume's Ambient acts alike in every mapper.
void PlaceCamera(const Scene& scene, vtkRenderer* renderer);

/// Sets vtkFixedPointVolumeRayCastMapper to sample exactly every `step`
/// (world units) on every pixel, with `threads` threads (0: its default), so
/// that comparisons with our mapper use the same step and image.
void ConfigureFixedPoint(vtkFixedPointVolumeRayCastMapper* mapper, double step, int threads = 0);

/// Sets vtkGPUVolumeRayCastMapper (ParaView's default volume mapper, on
/// Mesa llvmpipe where there is no GPU) to sample every `step` (world
/// units), not locked to the spacing, not jittered, at full image size.
void ConfigureGPU(vtkGPUVolumeRayCastMapper* mapper, double step);

} // namespace apvScenes

#endif
