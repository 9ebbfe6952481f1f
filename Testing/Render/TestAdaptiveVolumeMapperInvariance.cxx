// Hard cases of geometry, scalars and image size (issue 12, section 1),
// each against a reference: a scene that must render the same image as a
// plain one, because it is the same scene written another way. Each case
// asserts that the image is finite, in [0, 1] and premultiplied, and that
// it agrees with its reference within a stated tolerance (a few times the
// difference measured on this machine, printed by the test).
// - coordinates far from the origin (1e8), the camera moved with them;
// - a vtkVolume with a rotation, a scale and a translation, the camera and
//   the opacity unit distance moved and scaled with it;
// - an image with a direction matrix, the camera rotated with it;
// - spacing of 1e-6 and 1e6 (camera and unit distance scaled), and an
//   anisotropic spacing from 1e-6 to 1e6 undone by the vtkVolume's scale;
// - values scaled to a range of 1e-30 and to 1e30, the transfer function
//   with them;
// - every input type from int8 to uint64, float and double, on the same
//   integer values: bitwise the same image;
// - opacity unit distances of 1e6 (the optical depth falls by the factor:
//   the thin limit) and 1e-6 (every visible ray opaque);
// - images of 1x1, 1x4096 and 4096x4096 pixels: the same rays as the
//   centre of a 3x3 image and of a 3x4096 one, and a 4096^2 image that
//   averages down to the 1024^2 one;
// - a volume one cell thick, from above and from the side, against uniform
//   sampling at 1/32 voxel;
// - 1, 2, 3 and 4 threads: bitwise the same image.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkMarschnerLobbSource.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkTransform.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace
{
const int N = 24; // points per axis

/// The Marschner-Lobb signal on N^3 points over [-1, 1]^3 (as index
/// values: the geometry is set by the case), times `scale`; rounded to
/// integers 0..100 when `integers`.
vtkSmartPointer<vtkDoubleArray> Values(double scale, bool integers)
{
  auto values = vtkSmartPointer<vtkDoubleArray>::New();
  values->SetName("values");
  values->SetNumberOfTuples(vtkIdType(N) * N * N);
  const double h = 2.0 / (N - 1);
  for (int k = 0; k < N; ++k)
  {
    for (int j = 0; j < N; ++j)
    {
      for (int i = 0; i < N; ++i)
      {
        double v = vtkMarschnerLobbSource::Evaluate(-1 + i * h, -1 + j * h, -1 + k * h, 6.0, 0.25);
        v = integers ? std::round(100.0 * v) : v;
        values->SetValue((vtkIdType(k) * N + j) * N + i, v * scale);
      }
    }
  }
  return values;
}

vtkSmartPointer<vtkImageData> Field(vtkDataArray* values, std::array<double, 3> origin,
  std::array<double, 3> spacing, const double* direction = nullptr)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(N, N, N);
  image->SetOrigin(origin.data());
  image->SetSpacing(spacing.data());
  if (direction)
  {
    image->SetDirectionMatrix(direction);
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

/// The plain field: [-1, 1]^3, unit values.
vtkSmartPointer<vtkImageData> PlainField()
{
  const double h = 2.0 / (N - 1);
  return Field(Values(1.0, false), { -1, -1, -1 }, { h, h, h });
}

vtkSmartPointer<vtkVolumeProperty> Property(double scale, double unitDistance)
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.2, 0.4, 1.0);
  color->AddRGBPoint(0.6 * scale, 1.0, 1.0, 0.3);
  color->AddRGBPoint(scale, 1.0, 0.4, 0.2);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.3 * scale, 0.0);
  opacity->AddPoint(0.7 * scale, 0.4);
  opacity->AddPoint(scale, 0.8);
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(unitDistance);
  property->SetInterpolationTypeToLinear();
  return property;
}

/// A camera as numbers, so that a case can move it with its scene.
struct View
{
  std::array<double, 3> Position{ 1.8, 2.4, 5.2 };
  std::array<double, 3> FocalPoint{ 0.05, -0.1, 0.0 };
  std::array<double, 3> ViewUp{ 0.0, 1.0, 0.0 };
  std::array<double, 2> Clipping{ 2.0, 10.0 };

  /// The view of the scene mapped by `m` (an affine map of uniform scale
  /// `scale`): points through m, the up vector through its linear part.
  View Through(vtkMatrix4x4* m, double scale) const
  {
    View v;
    double p[4] = { this->Position[0], this->Position[1], this->Position[2], 1.0 };
    double f[4] = { this->FocalPoint[0], this->FocalPoint[1], this->FocalPoint[2], 1.0 };
    double u[4] = { this->ViewUp[0], this->ViewUp[1], this->ViewUp[2], 0.0 };
    m->MultiplyPoint(p, p);
    m->MultiplyPoint(f, f);
    m->MultiplyPoint(u, u);
    for (int a = 0; a < 3; ++a)
    {
      v.Position[a] = p[a];
      v.FocalPoint[a] = f[a];
      v.ViewUp[a] = u[a];
    }
    v.Clipping = { this->Clipping[0] * scale, this->Clipping[1] * scale };
    return v;
  }
};

struct Options
{
  int Width = 64;
  int Height = 64;
  int Threads = 0;
  bool Uniform = false;      // uniform sampling, not adaptive
  double SampleDistance = 0; // uniform sampling's step in world units (0: the default)
  double Termination = -1.0; // the early termination opacity, when not the default
  vtkMatrix4x4* VolumeMatrix = nullptr;
};

/// Renders off screen; returns the premultiplied RGBA, or an empty vector
/// (and says why) when there is no image or a pixel is not finite, outside
/// [0, 1] or not premultiplied.
std::vector<float> Render(const std::string& name, vtkImageData* field, vtkVolumeProperty* property,
  const View& view, const Options& options = {})
{
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  mapper->SetInputData(field);
  if (options.Threads > 0)
  {
    mapper->SetNumberOfThreads(options.Threads);
  }
  if (options.Uniform)
  {
    mapper->SetSamplingMethodToUniform();
    mapper->SetSampleDistance(options.SampleDistance);
  }
  if (options.Termination >= 0.0)
  {
    mapper->SetEarlyTerminationOpacity(options.Termination);
  }
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  if (options.VolumeMatrix)
  {
    volume->SetUserMatrix(options.VolumeMatrix);
  }
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->SetBackground(0.0, 0.0, 0.0);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(options.Width, options.Height);
  window->AddRenderer(renderer);
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetPosition(view.Position.data());
  camera->SetFocalPoint(view.FocalPoint.data());
  camera->SetViewUp(view.ViewUp.data());
  camera->SetViewAngle(30.0);
  camera->SetClippingRange(view.Clipping[0], view.Clipping[1]);
  window->Render();
  vtkNew<vtkImageData> result;
  if (!mapper->GetResultImage(result))
  {
    std::cerr << name << ": no image\n";
    return {};
  }
  auto* rgba = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
  if (!rgba || rgba->GetNumberOfTuples() != vtkIdType(options.Width) * options.Height)
  {
    std::cerr << name << ": the image is not " << options.Width << "x" << options.Height << "\n";
    return {};
  }
  std::vector<float> pixels(
    rgba->GetPointer(0), rgba->GetPointer(0) + 4 * rgba->GetNumberOfTuples());
  for (std::size_t p = 0; p < pixels.size(); p += 4)
  {
    for (int c = 0; c < 4; ++c)
    {
      const float v = pixels[p + c];
      const bool premultiplied = c == 3 || v <= pixels[p + 3] + 1e-5f;
      if (!std::isfinite(v) || v < 0.0f || v > 1.0f + 1e-6f || !premultiplied)
      {
        std::cerr << name << ": pixel " << p / 4 << " channel " << c << " is " << v << "\n";
        return {};
      }
    }
  }
  return pixels;
}

double LargestDifference(const std::vector<float>& a, const std::vector<float>& b)
{
  if (a.empty() || a.size() != b.size())
  {
    return HUGE_VAL;
  }
  double largest = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
  {
    largest = std::max(largest, double(std::fabs(a[k] - b[k])));
  }
  return largest;
}

double Coverage(const std::vector<float>& image)
{
  double visible = 0.0;
  for (std::size_t p = 3; p < image.size(); p += 4)
  {
    visible += image[p] > 0.05f ? 1.0 : 0.0;
  }
  return image.empty() ? 0.0 : visible / (image.size() / 4);
}

bool Agrees(const std::string& name, const std::vector<float>& image,
  const std::vector<float>& reference, double tolerance)
{
  const double largest = LargestDifference(image, reference);
  const bool ok = largest <= tolerance;
  std::cout << name << ": largest difference " << largest << " (tolerance " << tolerance << ")"
            << (ok ? "" : "  FAILED") << "\n";
  for (std::size_t k = 0; !ok && k < image.size() && image.size() == reference.size(); ++k)
  {
    if (std::fabs(image[k] - reference[k]) == largest)
    {
      std::cout << "  at pixel " << k / 4 << " channel " << k % 4 << ": " << image[k] << " against "
                << reference[k] << " (alpha " << image[k | 3] << " against " << reference[k | 3]
                << ")\n";
    }
  }
  return ok;
}
}

int TestAdaptiveVolumeMapperInvariance(int, char*[])
{
  bool ok = true;
  const View plainView;
  const vtkSmartPointer<vtkImageData> plain = PlainField();
  const vtkSmartPointer<vtkVolumeProperty> plainProperty = Property(1.0, 0.1);
  const std::vector<float> reference = Render("plain", plain, plainProperty, plainView);
  const double coverage = Coverage(reference);
  std::cout << "plain: " << coverage << " of the pixels visible\n";
  ok &= coverage > 0.2 && coverage < 0.9; // a real image, not an empty or flat one

  const double h = 2.0 / (N - 1);
  // Far from the origin: 1e8 is 2^26.6, so a coordinate there keeps about
  // 1.5e-8 of resolution, and rays from the camera 6 units away lose a few
  // of their last bits (measured 1.0e-6).
  {
    vtkNew<vtkMatrix4x4> shift;
    for (int a = 0; a < 3; ++a)
    {
      shift->SetElement(a, 3, 1e8);
    }
    const auto far = Field(Values(1.0, false), { 1e8 - 1, 1e8 - 1, 1e8 - 1 }, { h, h, h });
    ok &= Agrees("origin 1e8",
      Render("origin 1e8", far, plainProperty, plainView.Through(shift, 1.0)), reference, 4e-6);
  }

  // A vtkVolume rotated 30 degrees about (1, 2, 3), scaled by 2.5 and
  // moved: the camera goes with it, and the unit distance scales. Each
  // part on its own too, to tell which one costs accuracy. Measured: no
  // difference at all (the table's depths are normalised by the volume's
  // own diameter, which no rotation changes; with the world box of the
  // turned corners a 30 degree turn cost 3.5e-5), so the tolerance is a
  // few float roundings of the image.
  for (int part = 0; part < 4; ++part)
  {
    vtkNew<vtkTransform> t;
    if (part == 0 || part == 1)
    {
      t->Translate(5.0, -3.0, 7.0);
    }
    if (part == 0 || part == 2)
    {
      t->RotateWXYZ(30.0, 1.0, 2.0, 3.0);
    }
    const double scale = part == 0 || part == 3 ? 2.5 : 1.0;
    t->Scale(scale, scale, scale);
    static const char* const names[] = { "vtkVolume rotation, scale, translation",
      "vtkVolume translation", "vtkVolume rotation", "vtkVolume scale" };
    Options options;
    options.VolumeMatrix = t->GetMatrix();
    ok &= Agrees(names[part],
      Render(names[part], plain, Property(1.0, 0.1 * scale),
        plainView.Through(t->GetMatrix(), scale), options),
      reference, 5e-7);
  }

  // An image whose axes are rotated by its direction matrix (VTK 9), about
  // its origin: the camera rotates with it.
  {
    vtkNew<vtkTransform> rotation;
    rotation->RotateWXYZ(-50.0, 0.3, -1.0, 0.5);
    double direction[9];
    for (int r = 0; r < 3; ++r)
    {
      for (int c = 0; c < 3; ++c)
      {
        direction[3 * r + c] = rotation->GetMatrix()->GetElement(r, c);
      }
    }
    // Rotating about the origin (-1, -1, -1): translate, rotate, back.
    vtkNew<vtkTransform> aboutOrigin;
    aboutOrigin->Translate(-1.0, -1.0, -1.0);
    aboutOrigin->Concatenate(rotation);
    aboutOrigin->Translate(1.0, 1.0, 1.0);
    const auto turned = Field(Values(1.0, false), { -1, -1, -1 }, { h, h, h }, direction);
    ok &= Agrees("direction matrix",
      Render("direction matrix", turned, plainProperty,
        plainView.Through(aboutOrigin->GetMatrix(), 1.0)),
      reference, 5e-7);
  }

  // Spacing 1e-6 and 1e6: the whole scene scaled, unit distance included
  // (measured 6e-8 and 0: one float rounding).
  for (double s : { 1e-6, 1e6 })
  {
    vtkNew<vtkMatrix4x4> scale;
    for (int a = 0; a < 3; ++a)
    {
      scale->SetElement(a, a, s);
    }
    const auto scaled = Field(Values(1.0, false), { -s, -s, -s }, { h * s, h * s, h * s });
    const std::string name = "spacing " + std::to_string(s);
    ok &= Agrees(name, Render(name, scaled, Property(1.0, 0.1 * s), plainView.Through(scale, s)),
      reference, 5e-7);
  }

  // Anisotropic spacing 1e-6, 1, 1e6, undone by the vtkVolume's scale: the
  // world is the plain one, the index-to-world matrix spans 12 decades
  // (measured: no difference).
  {
    vtkNew<vtkMatrix4x4> undo;
    undo->SetElement(0, 0, 1e6);
    undo->SetElement(2, 2, 1e-6);
    Options options;
    options.VolumeMatrix = undo;
    const auto stretched = Field(Values(1.0, false), { -1e-6, -1, -1e6 }, { h * 1e-6, h, h * 1e6 });
    ok &= Agrees("anisotropic spacing 1e-6 : 1 : 1e6",
      Render("anisotropic", stretched, plainProperty, plainView, options), reference, 5e-7);
  }

  // Value ranges of 1e-30 and 1e30: the transfer function scales along
  // (measured 0 and 6e-8).
  for (double s : { 1e-30, 1e30 })
  {
    const std::string name = "values times " + std::to_string(s);
    const auto scaled = Field(Values(s, false), { -1, -1, -1 }, { h, h, h });
    ok &= Agrees(name, Render(name, scaled, Property(s, 0.1), plainView), reference, 5e-7);
  }

  // Every input type on the same integer values: the samplers are
  // instantiated per type, and must not differ by a bit.
  {
    const vtkSmartPointer<vtkDoubleArray> integers = Values(1.0, true);
    const auto asDouble = Field(integers, { -1, -1, -1 }, { h, h, h });
    const auto integerProperty = Property(100.0, 0.1);
    const std::vector<float> doubles = Render("double", asDouble, integerProperty, plainView);
    ok &= Coverage(doubles) > 0.2;
    for (int type : { VTK_SIGNED_CHAR, VTK_CHAR, VTK_UNSIGNED_CHAR, VTK_SHORT, VTK_UNSIGNED_SHORT,
           VTK_INT, VTK_UNSIGNED_INT, VTK_LONG, VTK_UNSIGNED_LONG, VTK_LONG_LONG,
           VTK_UNSIGNED_LONG_LONG, VTK_FLOAT })
    {
      vtkSmartPointer<vtkDataArray> typed =
        vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(type));
      typed->DeepCopy(integers);
      const auto field = Field(typed, { -1, -1, -1 }, { h, h, h });
      const std::string name = std::string("input type ") + typed->GetDataTypeAsString();
      ok &= Agrees(name, Render(name, field, integerProperty, plainView), doubles, 0.0);
    }
  }

  // Unit distance 1e6 (the plain one is 0.1): every segment's optical
  // depth falls by 1e-7, so the image is the thin limit, alpha = 1e-7 times
  // the plain image's optical depth -ln(1 - alpha). With uniform sampling
  // (the same samples in both) that holds to the table's accuracy at tiny
  // opacities, relative, wherever the plain image shows the volume. The
  // adaptive sampler bounds the error of optical depth absolutely (per
  // world unit, scaled by the transfer function's sensitivity, which falls
  // by 1e-7 too), so it merges far more here and agrees only absolutely.
  // Measured: 7.8e-7 relative (uniform), 6.5e-8 absolute (adaptive, 8% of
  // the image's largest alpha of 8.3e-7: invisible, and far inside the
  // error bound's promise, 1e-4 per voxel of path).
  // Unit distance 1e-6: every ray that meets any opacity is opaque, that
  // is, stopped at the termination opacity (0.999).
  {
    Options uniform;
    uniform.Uniform = true;
    const std::vector<float> plainUniform =
      Render("plain, uniform", plain, plainProperty, plainView, uniform);
    for (const bool adaptive : { false, true })
    {
      const std::vector<float>& base = adaptive ? reference : plainUniform;
      const std::string name = adaptive ? "unit distance 1e6" : "unit distance 1e6, uniform";
      const std::vector<float> thin =
        Render(name, plain, Property(1.0, 1e6), plainView, adaptive ? Options{} : uniform);
      double worst = thin.empty() || base.empty() ? HUGE_VAL : 0.0, largest = 0.0;
      for (std::size_t p = 3; p < thin.size() && p < base.size(); p += 4)
      {
        const double limit = -std::log1p(-std::min(0.999999, double(base[p]))) * 1e-7;
        largest = std::max(largest, limit);
        if (base[p] > 0.01f && base[p] < 0.99f) // visible, and not stopped early
        {
          const double e = std::fabs(thin[p] - limit);
          worst = std::max(worst, adaptive ? e : e / limit);
        }
      }
      const double tolerance = adaptive ? 2e-7 : 4e-6;
      std::cout << name << ": largest alpha " << largest << "; largest "
                << (adaptive ? "difference " : "relative difference ") << "from the thin limit "
                << worst << " (tolerance " << tolerance << ")\n";
      ok &= worst <= tolerance;
    }
    const std::vector<float> dense =
      Render("unit distance 1e-6", plain, Property(1.0, 1e-6), plainView);
    double leastOpaque = dense.empty() ? 0.0 : 1.0;
    for (std::size_t p = 3; p < dense.size(); p += 4)
    {
      if (reference[p] > 0.01f)
      {
        leastOpaque = std::min(leastOpaque, double(dense[p]));
      }
    }
    std::cout << "unit distance 1e-6: least opacity where the plain image shows the volume "
              << leastOpaque << " (at least 0.999)\n";
    ok &= leastOpaque >= 0.999f;
  }

  // A volume one cell thick (2 points along z), seen from above and from
  // the side: the adaptive default against uniform sampling at 1/32 voxel
  // (measured 1.8e-4 and 1.9e-4: the adaptive error bound's share).
  {
    vtkNew<vtkDoubleArray> slab;
    slab->SetNumberOfTuples(vtkIdType(N) * N * 2);
    const vtkSmartPointer<vtkDoubleArray> all = Values(1.0, false);
    for (vtkIdType id = 0; id < slab->GetNumberOfTuples(); ++id)
    {
      slab->SetValue(id, all->GetValue(id + vtkIdType(N) * N * (N / 2)));
    }
    auto thin = vtkSmartPointer<vtkImageData>::New();
    thin->SetDimensions(N, N, 2);
    thin->SetOrigin(-1, -1, 0);
    thin->SetSpacing(h, h, h);
    thin->GetPointData()->SetScalars(slab);
    Options fine;
    fine.Uniform = true;
    fine.SampleDistance = h / 32;
    const auto dense = Property(1.0, 0.01); // a slab one cell thick needs opacity to show
    View above;
    above.Position = { 0.3, 0.2, 6.0 };
    above.FocalPoint = { 0.0, 0.0, 0.0 };
    View side;
    side.Position = { 5.5, 0.4, 2.4 };
    side.FocalPoint = { 0.0, 0.0, 0.0 };
    for (int which = 0; which < 2; ++which)
    {
      const View& view = which == 0 ? above : side;
      const std::string name =
        which == 0 ? "one cell thick, from above" : "one cell thick, from the side";
      const std::vector<float> adaptive = Render(name, thin, dense, view);
      std::cout << name << ": " << Coverage(adaptive) << " of the pixels visible\n";
      ok &= Coverage(adaptive) > 0.01 &&
        Agrees(name, adaptive, Render(name, thin, dense, view, fine), 6e-4);
    }
  }

  // Image sizes. A 1x1 image's ray is the centre ray of a 3x3 image; a
  // 1x4096 image's rays are the middle column of a 3x4096 one.
  {
    Options one, three;
    one.Width = one.Height = 1;
    three.Width = three.Height = 3;
    const std::vector<float> a = Render("1x1", plain, plainProperty, plainView, one);
    const std::vector<float> b = Render("3x3", plain, plainProperty, plainView, three);
    ok &= !a.empty() && a[3] > 0.05f &&
      Agrees("1x1 against the centre of 3x3", a,
        b.empty() ? b : std::vector<float>(b.begin() + 16, b.begin() + 20), 1e-7);
    Options column, columns;
    column.Width = 1;
    columns.Width = 3;
    column.Height = columns.Height = 4096;
    const std::vector<float> c = Render("1x4096", plain, plainProperty, plainView, column);
    const std::vector<float> d = Render("3x4096", plain, plainProperty, plainView, columns);
    std::vector<float> middle;
    for (std::size_t row = 0; row < 4096 && d.size() == 4 * 3 * 4096; ++row)
    {
      middle.insert(middle.end(), d.begin() + 4 * (3 * row + 1), d.begin() + 4 * (3 * row + 2));
    }
    ok &= Coverage(c) > 0.1 && Agrees("1x4096 against the middle of 3x4096", c, middle, 1e-7);
  }
  // 4096^2: every 4x4 block averages to about the 1024^2 pixel at its
  // centre (the 16 rays around it against the one through it: the
  // difference is the image's own detail at that scale, measured 3.7e-4
  // RMS).
  {
    Options big, small;
    big.Width = big.Height = 4096;
    small.Width = small.Height = 1024;
    const std::vector<float> large = Render("4096x4096", plain, plainProperty, plainView, big);
    const std::vector<float> coarse = Render("1024x1024", plain, plainProperty, plainView, small);
    double sum = 0.0;
    bool sized = large.size() == 4u * 4096 * 4096 && coarse.size() == 4u * 1024 * 1024;
    for (int y = 0; sized && y < 1024; ++y)
    {
      for (int x = 0; x < 1024; ++x)
      {
        for (int c = 0; c < 4; ++c)
        {
          double mean = 0.0;
          for (int dy = 0; dy < 4; ++dy)
          {
            for (int dx = 0; dx < 4; ++dx)
            {
              mean += large[4 * ((std::size_t(4 * y + dy) * 4096) + 4 * x + dx) + c];
            }
          }
          const double e = mean / 16.0 - coarse[4 * (std::size_t(y) * 1024 + x) + c];
          sum += e * e;
        }
      }
    }
    const double rms = sized ? std::sqrt(sum / (4.0 * 1024 * 1024)) : HUGE_VAL;
    std::cout << "4096x4096 averaged 4x4 against 1024x1024: RMS " << rms << " (tolerance 1.5e-3)\n";
    ok &= rms <= 1.5e-3;
  }

  // Threads: the image does not depend on how the rays are shared out.
  {
    Options options;
    options.Threads = 1;
    const std::vector<float> single = Render("1 thread", plain, plainProperty, plainView, options);
    for (int threads : { 2, 3, 4 })
    {
      options.Threads = threads;
      const std::string name = std::to_string(threads) + " threads";
      ok &= Agrees(name, Render(name, plain, plainProperty, plainView, options), single, 0.0);
    }
  }
  return ok ? 0 : 1;
}
