// OpenEXR round trip: the file the mapper writes is read back with the
// OpenEXR library; its channel names, types and values must be the mapper's
// result image. Writes are atomic: a write into a folder that does not
// exist fails without a file, and a rewrite replaces the file and leaves no
// temporary file beside it.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkFloatArray.h"
#include "vtkPointData.h"
#include "vtkTestErrorObserver.h"
#include "vtkTypeUInt32Array.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

int TestAdaptiveVolumeMapperOpenEXR(int argc, char* argv[])
{
  const std::string temp = apvTest::ArgumentAfter(argc, argv, "-T", ".");
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(41);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  apvTest::SceneWindow view(scene, mapper, 64, 48);
  view.Window->Render();
  const std::string file = temp + "/TestAdaptiveVolumeMapperOpenEXR.exr";
  if (!mapper->WriteOpenEXR(file.c_str()))
  {
    return 1;
  }
  vtkNew<vtkImageData> result;
  if (!mapper->GetResultImage(result))
  {
    std::cerr << "no result image\n";
    return 1;
  }

  Imf::InputFile in(file.c_str());
  const Imath::Box2i window = in.header().dataWindow();
  const int width = window.max.x - window.min.x + 1;
  const int height = window.max.y - window.min.y + 1;
  if (width != 64 || height != 48)
  {
    std::cerr << "size " << width << "x" << height << ", expected 64x48\n";
    return 1;
  }
  std::set<std::string> names;
  for (auto c = in.header().channels().begin(); c != in.header().channels().end(); ++c)
  {
    names.insert(c.name());
    const bool wantUInt = std::string(c.name()) == "SampleCount";
    if ((c.channel().type == Imf::UINT) != wantUInt)
    {
      std::cerr << "channel " << c.name() << " has the wrong pixel type\n";
      return 1;
    }
  }
  const std::set<std::string> expected = { "R", "G", "B", "A", "Z", "SampleCount" };
  if (names != expected)
  {
    std::cerr << "unexpected channel names\n";
    return 1;
  }

  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  std::vector<float> rgba(4 * pixels), z(pixels);
  std::vector<unsigned int> count(pixels);
  Imf::FrameBuffer frame;
  const char* rgbaNames[4] = { "R", "G", "B", "A" };
  for (int c = 0; c < 4; ++c)
  {
    frame.insert(rgbaNames[c],
      Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(rgba.data() + c), 4 * sizeof(float),
        4 * sizeof(float) * width));
  }
  frame.insert("Z",
    Imf::Slice(
      Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float), sizeof(float) * width));
  frame.insert("SampleCount",
    Imf::Slice(Imf::UINT, reinterpret_cast<char*>(count.data()), sizeof(unsigned int),
      sizeof(unsigned int) * width));
  in.setFrameBuffer(frame);
  in.readPixels(window.min.y, window.max.y);

  auto* wantRGBA = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("RGBA"));
  auto* wantZ = vtkFloatArray::SafeDownCast(result->GetPointData()->GetArray("Depth"));
  auto* wantCount =
    vtkTypeUInt32Array::SafeDownCast(result->GetPointData()->GetArray("SampleCount"));
  if (!wantRGBA || !wantZ || !wantCount)
  {
    std::cerr << "result image lacks its arrays\n";
    return 1;
  }
  int visible = 0;
  for (int y = 0; y < height; ++y)
  {
    for (int x = 0; x < width; ++x)
    {
      // EXR's first line is the top; VTK's first row is the bottom.
      const std::size_t file_i = static_cast<std::size_t>(y) * width + x;
      const vtkIdType vtk_i = static_cast<vtkIdType>(height - 1 - y) * width + x;
      for (int c = 0; c < 4; ++c)
      {
        if (rgba[4 * file_i + c] != wantRGBA->GetValue(4 * vtk_i + c))
        {
          std::cerr << "RGBA differs at " << x << "," << y << "\n";
          return 1;
        }
      }
      const float wz = wantZ->GetValue(vtk_i);
      if (!(z[file_i] == wz || (std::isinf(wz) && std::isinf(z[file_i]))))
      {
        std::cerr << "Z differs at " << x << "," << y << "\n";
        return 1;
      }
      if (count[file_i] != wantCount->GetValue(vtk_i))
      {
        std::cerr << "SampleCount differs at " << x << "," << y << "\n";
        return 1;
      }
      visible += rgba[4 * file_i + 3] > 0.0f ? 1 : 0;
    }
  }
  if (visible == 0)
  {
    std::cerr << "the image is empty: a round trip of nothing proves nothing\n";
    return 1;
  }

  // A folder that does not exist: the write fails with an error naming the
  // file, and creates nothing.
  const std::string missing = temp + "/no-such-folder-apv/TestAdaptiveVolumeMapperOpenEXR.exr";
  vtkNew<vtkTest::ErrorObserver> errors;
  const unsigned long observer = mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  if (mapper->WriteOpenEXR(missing.c_str()) || std::filesystem::exists(missing))
  {
    std::cerr << "a write into a missing folder succeeded or left a file\n";
    return 1;
  }
  const std::string message = errors->GetErrorMessage();
  if (errors->CheckErrorMessage(missing) != 0)
  {
    std::cerr << "the error does not name the file\n";
    return 1;
  }
  std::cout << "ok: " << message << "\n";
  mapper->RemoveObserver(observer);
  // Rewriting the file replaces it in one step; nothing else is left in the
  // folder under its name.
  if (!mapper->WriteOpenEXR(file.c_str()))
  {
    return 1;
  }
  const std::string stem = ".TestAdaptiveVolumeMapperOpenEXR.exr.tmp";
  for (const auto& entry : std::filesystem::directory_iterator(temp))
  {
    if (entry.path().filename().string().rfind(stem, 0) == 0)
    {
      std::cerr << "temporary file left behind: " << entry.path() << "\n";
      return 1;
    }
  }
  // A short write (a full disk) of the very last byte: in a child whose
  // file-size limit is one byte below the file's size, with SIGXFSZ
  // ignored so that write() fails with EFBIG. The write must fail and the
  // file stay byte for byte, with no temporary left. OpenEXR hands the
  // last chunks to a buffered stream, flushed when its OutputFile is
  // destroyed, where it swallows a failure: a small file (an 8 x 8 image,
  // all of it buffered) was renamed over the good one cut short; in a
  // larger one the last chunk is written at once and the failure showed.
  const auto readAll = [](const std::string& path)
  {
    std::ifstream stream(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
  };
  const auto shortWriteFails =
    [&](vtkAdaptivePreintegratedVolumeMapper* writer, const std::string& path, const char* what)
  {
    const std::string good = readAll(path);
    const pid_t child = fork();
    if (child == 0)
    {
      signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{ good.size() - 1, good.size() - 1 };
      setrlimit(RLIMIT_FSIZE, &limit);
      _exit(writer->WriteOpenEXR(path.c_str()) ? 1 : 0);
    }
    int status = -1;
    waitpid(child, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    {
      std::cerr << what << ": a write cut short by one byte was not reported as failed\n";
      return false;
    }
    if (readAll(path) != good)
    {
      std::cerr << what << ": a write cut short by one byte replaced the file\n";
      return false;
    }
    for (const auto& entry : std::filesystem::directory_iterator(temp))
    {
      if (entry.path().filename().string().find(".exr.tmp") != std::string::npos)
      {
        std::cerr << what << ": temporary file left behind: " << entry.path() << "\n";
        return false;
      }
    }
    std::cout << "ok: " << what << " (" << good.size()
              << " bytes) cut short by its last byte fails and leaves the file\n";
    return true;
  };
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> small;
  apvTest::SceneWindow tiny(scene, small, 8, 8);
  tiny.Window->Render();
  const std::string smallFile = temp + "/TestAdaptiveVolumeMapperOpenEXR-8x8.exr";
  if (!small->WriteOpenEXR(smallFile.c_str()) || !shortWriteFails(small, smallFile, "8 x 8") ||
    !shortWriteFails(mapper, file, "64 x 48"))
  {
    return 1;
  }
  std::cout << "OpenEXR round trip of " << pixels << " pixels (" << visible << " visible) ok\n";
  return 0;
}
