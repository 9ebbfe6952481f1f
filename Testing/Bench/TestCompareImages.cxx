// The study's image files and error figures (ImageFiles.h, ImageCompare.h):
// the OpenEXR round trip keeps the orientation and writes the top row
// first, VTK's PNG read-back is read the right way up, atomic writes leave
// nothing behind, identical images give an infinite PSNR, a known shift is
// found.
#include "ImageCompare.h"
#include "ImageFiles.h"

#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPointData.h"
#include "vtkUnsignedCharArray.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace
{
using apvReference::ColorImage;

std::filesystem::path TemporaryFolder()
{
  const std::filesystem::path folder =
    std::filesystem::temp_directory_path() / ("apv-compare-test-" + std::to_string(getpid()));
  std::filesystem::create_directories(folder);
  return folder;
}

/// A smooth picture: a few Gaussian blobs, different per channel.
double Picture(double x, double y, int c)
{
  const double cx[3] = { 10.0, 20.0, 14.0 }, cy[3] = { 12.0, 8.0, 20.0 };
  const double dx = x - cx[c], dy = y - cy[c];
  return 0.8 * std::exp(-(dx * dx + dy * dy) / 30.0) + 0.1;
}

ColorImage MakeImage(int w, int h, double shiftX = 0.0, double shiftY = 0.0)
{
  ColorImage image;
  image.Width = w;
  image.Height = h;
  image.RGB.resize(3 * static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        image.RGB[3 * (static_cast<std::size_t>(y) * w + x) + c] =
          Picture(x - shiftX, y - shiftY, c);
  return image;
}

TEST(CompareImages, IdenticalImagesHaveInfinitePSNR)
{
  const ColorImage a = MakeImage(32, 24);
  const apvReference::ErrorFigures f = apvReference::Compare(a, a);
  EXPECT_EQ(f.MSE, 0.0);
  EXPECT_EQ(f.PSNR, std::numeric_limits<double>::infinity());
  const apvReference::ShiftSearch s = apvReference::SearchShift(a, a, 2);
  EXPECT_EQ(s.Dx, 0);
  EXPECT_EQ(s.Dy, 0);
  EXPECT_EQ(s.AtBest.PSNR, std::numeric_limits<double>::infinity());
}

TEST(CompareImages, KnownErrorFigures)
{
  const ColorImage a = MakeImage(16, 16);
  ColorImage b = a;
  for (double& v : b.RGB)
  {
    v += 0.1;
  }
  b.RGB[5] += 0.2; // one value off by 0.3
  const apvReference::ErrorFigures f = apvReference::Compare(a, b);
  const double n = 3.0 * 16 * 16;
  EXPECT_NEAR(f.Mean, 0.1 + 0.2 / n, 1e-12);
  EXPECT_NEAR(f.Max, 0.3, 1e-12);
  EXPECT_NEAR(f.MSE, (0.01 * (n - 1) + 0.09) / n, 1e-12);
  EXPECT_NEAR(f.PSNR, 10.0 * std::log10(1.0 / f.MSE), 1e-12);
  ColorImage c = a;
  for (double& v : c.RGB)
  {
    v -= 0.1;
  }
  EXPECT_NEAR(apvReference::Compare(a, c).PSNR, 20.0, 1e-9);
  EXPECT_NEAR(apvReference::Compare(a, c).Mean, -0.1, 1e-12); // image minus reference
  EXPECT_THROW(apvReference::Compare(a, MakeImage(16, 15)), std::invalid_argument);
}

TEST(CompareImages, FindsAKnownShift)
{
  // The image's content lies 2 pixels right of and 1 below the reference's.
  const ColorImage reference = MakeImage(32, 30);
  const ColorImage image = MakeImage(32, 30, 2.0, -1.0);
  const apvReference::ShiftSearch s = apvReference::SearchShift(reference, image, 3);
  EXPECT_EQ(s.Dx, 2);
  EXPECT_EQ(s.Dy, -1);
  EXPECT_NEAR(s.AtBest.MSE, 0.0, 1e-20);
  EXPECT_LT(s.AtZero.PSNR, 40.0);
  EXPECT_NEAR(s.SubpixelDx, 2.0, 0.2);
  EXPECT_NEAR(s.SubpixelDy, -1.0, 0.2);
  // A half-pixel shift shows in the sub-pixel estimate.
  const apvReference::ShiftSearch half =
    apvReference::SearchShift(reference, MakeImage(32, 30, 0.5, 0.0), 2);
  EXPECT_NEAR(half.SubpixelDx, 0.5, 0.15);
  EXPECT_NEAR(half.SubpixelDy, 0.0, 0.1);
}

TEST(CompareImages, OpenEXRRoundTripWritesTheTopRowFirst)
{
  const std::filesystem::path folder = TemporaryFolder();
  const std::string path = (folder / "round-trip.exr").string();
  const int w = 5, h = 3;
  std::vector<double> rgba(4 * w * h);
  for (int p = 0; p < w * h; ++p)
  {
    for (int c = 0; c < 4; ++c)
    {
      rgba[4 * p + c] = 0.01 * p + 0.001 * c; // row y = p / w, bottom first
    }
  }
  apvReference::WriteRGBAOpenEXR(path, w, h, rgba.data());
  const ColorImage back = apvReference::ReadOpenEXR(path);
  ASSERT_EQ(back.Width, w);
  ASSERT_EQ(back.Height, h);
  ASSERT_EQ(back.Alpha.size(), static_cast<std::size_t>(w * h));
  for (int p = 0; p < w * h; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_FLOAT_EQ(static_cast<float>(back.RGB[3 * p + c]), static_cast<float>(rgba[4 * p + c]));
    }
    EXPECT_FLOAT_EQ(static_cast<float>(back.Alpha[p]), static_cast<float>(rgba[4 * p + 3]));
  }
  // Line 0 of the file is the top row (y = h - 1) of the image.
  Imf::InputFile file(path.c_str());
  std::vector<float> line(w);
  Imf::FrameBuffer frame;
  frame.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(line.data()), sizeof(float), 0));
  file.setFrameBuffer(frame);
  file.readPixels(0, 0);
  EXPECT_FLOAT_EQ(line[0], static_cast<float>(rgba[4 * (h - 1) * w]));
  std::filesystem::remove_all(folder);
}

TEST(CompareImages, VTKPNGIsReadBottomRowFirst)
{
  // A PNG as apvRenderVolume writes it (vtkPNGWriter of a bottom-first
  // vtkImageData): the bottom row red, the top row blue.
  const std::filesystem::path folder = TemporaryFolder();
  const std::string path = (folder / "rows.png").string();
  const int w = 4, h = 3;
  vtkNew<vtkImageData> data;
  data->SetDimensions(w, h, 1);
  vtkNew<vtkUnsignedCharArray> values;
  values->SetNumberOfComponents(3);
  values->SetNumberOfTuples(w * h);
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      const unsigned char rgb[3] = { static_cast<unsigned char>(y == 0 ? 255 : 0),
        static_cast<unsigned char>(10 * x), static_cast<unsigned char>(y == h - 1 ? 255 : 0) };
      for (int c = 0; c < 3; ++c)
      {
        values->SetTypedComponent(y * w + x, c, rgb[c]);
      }
    }
  }
  data->GetPointData()->SetScalars(values);
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(data);
  writer->Write();
  const ColorImage image = apvReference::ReadImage(path);
  ASSERT_EQ(image.Width, w);
  ASSERT_EQ(image.Height, h);
  EXPECT_TRUE(image.Alpha.empty());
  EXPECT_DOUBLE_EQ(image.Pixel(1, 0)[0], 1.0);
  EXPECT_DOUBLE_EQ(image.Pixel(1, 0)[2], 0.0);
  EXPECT_DOUBLE_EQ(image.Pixel(1, h - 1)[2], 1.0);
  EXPECT_DOUBLE_EQ(image.Pixel(3, 1)[1], 30.0 / 255.0);
  std::filesystem::remove_all(folder);
}

TEST(CompareImages, AtomicWritesLeaveNothingBehind)
{
  const std::filesystem::path folder = TemporaryFolder();
  const std::string path = (folder / "sidecar.json").string();
  apvReference::WriteTextFile(path, "first\n");
  apvReference::WriteTextFile(path, "second\n");
  EXPECT_EQ(std::filesystem::file_size(path), 7u);
  // An unwritable target (no such folder) throws and leaves no file.
  EXPECT_THROW(
    apvReference::WriteTextFile((folder / "missing" / "x.json").string(), "x"), std::runtime_error);
  const std::vector<double> rgba(4, 0.5);
  EXPECT_THROW(
    apvReference::WriteRGBAOpenEXR((folder / "missing" / "x.exr").string(), 1, 1, rgba.data()),
    std::runtime_error);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
  {
    EXPECT_EQ(entry.path().filename(), "sidecar.json");
    ++files;
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(folder);
}

// A short write (a full disk): in a child whose file-size limit is 1 KiB,
// with SIGXFSZ ignored so that write() fails with EFBIG, each writer fails
// over a file written before, naming the path; that file stays as it was
// and no temporary is left.
TEST(CompareImages, AShortWriteLeavesThePreviousFile)
{
  const std::filesystem::path folder = TemporaryFolder();
  const std::string text = (folder / "sidecar.json").string();
  const std::string exr = (folder / "image.exr").string();
  apvReference::WriteTextFile(text, "first\n");
  const std::vector<double> small(4, 0.5);
  apvReference::WriteRGBAOpenEXR(exr, 1, 1, small.data());
  const auto before = std::filesystem::file_size(exr);
  int pipeEnds[2];
  ASSERT_EQ(pipe(pipeEnds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0)
  {
    close(pipeEnds[0]);
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{ 1024, 1024 };
    setrlimit(RLIMIT_FSIZE, &limit);
    std::string report;
    try
    {
      apvReference::WriteTextFile(text, std::string(100000, 'x'));
      report += "text written whole;";
    }
    catch (const std::exception& e)
    {
      report +=
        std::string(e.what()).find(text) != std::string::npos ? "text ok;" : "text unnamed;";
    }
    const std::vector<double> large(4 * 200 * 200, 0.25);
    try
    {
      apvReference::WriteRGBAOpenEXR(exr, 200, 200, large.data());
      report += "exr written whole;";
    }
    catch (const std::exception& e)
    {
      report += std::string(e.what()).find(exr) != std::string::npos ? "exr ok;" : "exr unnamed;";
    }
    const ssize_t written = write(pipeEnds[1], report.data(), report.size());
    _exit(written == ssize_t(report.size()) ? 0 : 1);
  }
  close(pipeEnds[1]);
  char buffer[256] = {};
  const ssize_t got = read(pipeEnds[0], buffer, sizeof(buffer) - 1);
  close(pipeEnds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_GT(got, 0);
  EXPECT_STREQ(buffer, "text ok;exr ok;");
  EXPECT_EQ(std::filesystem::file_size(text), 6u);
  EXPECT_EQ(std::filesystem::file_size(exr), before);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
  {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "sidecar.json" || name == "image.exr") << "left behind: " << name;
    ++files;
  }
  EXPECT_EQ(files, 2);
  std::filesystem::remove_all(folder);
}

TEST(CompareImages, CompositeOverBackground)
{
  ColorImage image;
  image.Width = image.Height = 1;
  image.RGB = { 0.2, 0.0, 0.1 };
  image.Alpha = { 0.25 };
  const double background[3] = { 1.0, 0.5, 0.0 };
  apvReference::CompositeOver(image, background);
  EXPECT_DOUBLE_EQ(image.RGB[0], 0.95);
  EXPECT_DOUBLE_EQ(image.RGB[1], 0.375);
  EXPECT_DOUBLE_EQ(image.RGB[2], 0.1);
}

} // namespace
