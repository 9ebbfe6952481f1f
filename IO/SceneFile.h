/**
 * @file SceneFile.h
 * @brief Scene files (../shared/docs/SCENES.md): one JSON document with the
 * volume, the camera, the image size and the transfer functions, shared by
 * the command-line renderer, the regression tests and the accuracy-time
 * study.
 *
 * Every volume format SCENES.md names is read: zfp (through the zfp
 * library), raw, legacy VTK, VTK XML image data, MetaImage, NRRD and NIfTI
 * (through VTK's readers). Two formats are the project's own additions:
 * `inv3`, an InVesalius 3 project (the default scene's CT, read through
 * libarchive; its geometry comes from the project's main.plist), and
 * `marschner-lobb`, the analytic test signal on `dims` points, which needs
 * no file.
 *
 * Errors are strict: a missing key, a key of the wrong type, an unknown key
 * (a typo would otherwise be ignored silently), a dims/type that does not
 * match the file's size, or a file that cannot be read throws SceneError
 * with a message naming the key or the path.
 */
#ifndef apv_SceneFile_h
#define apv_SceneFile_h

#include "vtkAdaptiveVolumeIOModule.h" // For export macro
#include "vtkImageData.h"              // For vtkSmartPointer<vtkImageData>
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h" // For vtkSmartPointer<vtkVolumeProperty>

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

class vtkCamera;

namespace apvScenes
{

/// A bad scene file; the message names the file and the key or path.
class VTKADAPTIVEVOLUMEIO_EXPORT SceneError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// The `volume` object.
struct VolumeDescription
{
  /// The path as resolved (relative paths are relative to the scene file's
  /// folder); empty for `marschner-lobb`.
  std::string File;
  /// zfp, raw, vtk, vti, mhd, nrrd, nifti, inv3 or marschner-lobb.
  std::string Format;
  /// uint8 ... float64 (raw, zfp; checked against the file for the others
  /// when given).
  std::string Type;
  std::optional<std::array<int, 3>> Dims;
  int ZfpPrecision = 0;
  bool LittleEndian = true;
  long long HeaderBytes = 0;
  std::optional<std::array<double, 3>> Origin;
  std::optional<std::array<double, 3>> Spacing;
};

/// The `camera` object, with vtkCamera's meaning for every key.
struct CameraDescription
{
  std::array<double, 3> Position{ 0.0, 0.0, 1.0 };
  std::array<double, 3> FocalPoint{ 0.0, 0.0, 0.0 };
  std::array<double, 3> ViewUp{ 0.0, 1.0, 0.0 };
  double ViewAngle = 30.0;
  bool ParallelProjection = false;
  double ParallelScale = 1.0;
  std::array<double, 2> ClippingRange{ 0.01, 1000.0 };
};

/// The `transfer_function` object: piecewise-linear opacity and RGB colour,
/// clamped outside their points.
struct TransferFunctionDescription
{
  double ScalarOpacityUnitDistance = 1.0;
  std::vector<std::array<double, 2>> OpacityPoints; ///< (x, opacity), x increasing
  std::vector<std::array<double, 4>> ColorPoints;   ///< (x, r, g, b), x increasing
  /// Lighting, vtkVolumeProperty's meaning and defaults (VTK 9.2): `shade`,
  /// `ambient`, `diffuse`, `specular` (each in [0, 1]), `specular_power`
  /// (in [0, 128], VTK's clamp). The lights are the renderer's: VTK's
  /// headlight unless the application adds others.
  bool Shade = false;
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  /// `gradient_opacity_points`: (gradient magnitude, factor), magnitudes
  /// increasing, in scalar units per voxel (VTK's ray casters' unit: the
  /// world gradient times the mean voxel spacing), factors in [0, 1].
  /// Empty: no gradient opacity.
  std::vector<std::array<double, 2>> GradientOpacityPoints;

  /// Whether any sample needs its gradient.
  bool NeedsGradients() const { return this->Shade || !this->GradientOpacityPoints.empty(); }
};

/// A whole scene file.
struct SceneDescription
{
  std::string Path; ///< the scene file
  std::string Description;
  VolumeDescription Volume;
  std::array<int, 2> ImageSize{ 512, 512 };
  CameraDescription Camera;
  TransferFunctionDescription TransferFunction;
  std::array<double, 3> Background{ 0.0, 0.0, 0.0 };
};

/// Parses and checks a scene file without reading its volume. Throws
/// SceneError.
VTKADAPTIVEVOLUMEIO_EXPORT SceneDescription ReadSceneFile(const std::string& path);

/// Reads the volume as one-component point scalars, with the geometry
/// overrides applied. Throws SceneError naming the path or key.
///
/// With `piece` (a point extent [x0, x1, y0, y1, z0, z1] inside the whole
/// volume's), the image is that piece only, its extent the piece's (so its
/// place in the whole volume is kept). raw and zfp files hold their slices
/// in order, so only the piece's are kept: raw reads the bytes of its
/// slices alone; zfp decodes the whole stream (a fixed-precision stream
/// cannot be entered in the middle) but keeps only the piece's values.
/// Other formats are read whole, then cut.
VTKADAPTIVEVOLUMEIO_EXPORT vtkSmartPointer<vtkImageData> ReadVolume(
  const VolumeDescription& volume, const int* piece = nullptr);

/// Piece `piece` of `pieces` of a whole point extent as z slabs of VTK's
/// extent split (neighbours share a point layer), the split the command
/// line and vtkVolumeSceneReader use. False (and `out` untouched) when the
/// piece holds no cell (more pieces than slabs of cells).
VTKADAPTIVEVOLUMEIO_EXPORT bool ZSlabPiece(const int whole[6], int piece, int pieces, int out[6]);

/// A vtkVolumeProperty with the transfer functions (linear interpolation),
/// the lighting and the gradient opacity (none when the scene has none).
VTKADAPTIVEVOLUMEIO_EXPORT vtkSmartPointer<vtkVolumeProperty> MakeVolumeProperty(
  const TransferFunctionDescription& tf);

/// Sets every camera key; the clipping range last, so that no automatic
/// reset overrides it.
VTKADAPTIVEVOLUMEIO_EXPORT void ApplyCamera(
  const CameraDescription& description, vtkCamera* camera);

/// The names of the scalar types (uint8 ... float64) and their VTK type ids.
VTKADAPTIVEVOLUMEIO_EXPORT int VTKTypeOf(const std::string& type);

} // namespace apvScenes

#endif
