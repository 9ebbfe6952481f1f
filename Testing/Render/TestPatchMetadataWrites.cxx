// Nothing lost on a failed write, for each file of the patch metadata on
// its own: the JSON patch index, the patch series and the .vtpd collection
// for ParaView. vtkEntropyPatchWriter writes them in that order after the
// patch files, so through the command line a file-size limit always fails
// the index before the smaller collection (Apps.AtomicWrites); here each
// writer is cut short alone.
//
// Each writer replaces a previous file of other content. A child process,
// limited (RLIMIT_FSIZE) to one byte less than the new file, writes it: the
// write must fail with an error naming the path, the previous file must be
// unchanged, and no temporary file may be left beside it. A target that is
// a folder fails the same way. Finally the write succeeds without a limit.
#include "PatchIndex.h"
#include "TestUtilities.h"

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <stdexcept>
#include <string>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace
{
namespace fs = std::filesystem;

std::string ReadAll(const std::string& path)
{
  std::ifstream stream(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
}

/// What a child process's write ended with (its exit status).
enum ChildResult
{
  FailedNamingThePath = 0,
  Succeeded = 1,
  FailedWithoutThePath = 2,
  FailedOtherwise = 3
};

/// Runs write(path) in a child process limited to `limit` bytes per file.
/// The child's error comes back through a pipe: the limit also applies to
/// its standard output when that is a file.
int WriteInChild(const std::function<void(const std::string&)>& write, const std::string& path,
  std::uintmax_t limit)
{
  int message[2];
  if (pipe(message) != 0)
  {
    return -1;
  }
  std::cout.flush();
  std::cerr.flush();
  const pid_t child = fork();
  if (child == 0)
  {
    close(message[0]);
    signal(SIGXFSZ, SIG_IGN);
    const rlimit bytes{ static_cast<rlim_t>(limit), static_cast<rlim_t>(limit) };
    setrlimit(RLIMIT_FSIZE, &bytes);
    int result = Succeeded;
    try
    {
      write(path);
    }
    catch (const std::runtime_error& e)
    {
      const std::string what = e.what();
      result = what.find(path) != std::string::npos ? FailedNamingThePath : FailedWithoutThePath;
      const ssize_t sent = ::write(message[1], what.data(), what.size());
      static_cast<void>(sent);
    }
    catch (...)
    {
      result = FailedOtherwise;
    }
    _exit(result);
  }
  close(message[1]);
  std::string what;
  char buffer[512];
  for (ssize_t got; (got = read(message[0], buffer, sizeof(buffer))) > 0;)
  {
    what.append(buffer, static_cast<std::size_t>(got));
  }
  close(message[0]);
  int status = -1;
  waitpid(child, &status, 0);
  if (!what.empty())
  {
    std::cout << "  the child's error: " << what << "\n";
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool TemporaryLeftIn(const std::string& folder, const std::string& keep)
{
  for (const auto& entry : fs::directory_iterator(folder))
  {
    if (entry.path().filename().string() != keep)
    {
      std::cerr << "  a file was left beside it: " << entry.path() << "\n";
      return true;
    }
  }
  return false;
}

/// Whether `write` is atomic at `name` in a fresh folder under `temp`.
bool CheckWriter(const std::string& temp, const std::string& name,
  const std::function<void(const std::string&)>& writePrevious,
  const std::function<void(const std::string&)>& write)
{
  const std::string folder = temp + "/TestPatchMetadataWrites-" + name;
  fs::remove_all(folder);
  fs::create_directories(folder);
  const std::string path = folder + "/" + name;

  // The new file's size, measured by writing it once elsewhere.
  const std::string measured = temp + "/TestPatchMetadataWrites-measure-" + name;
  fs::remove_all(measured);
  fs::create_directories(measured);
  write(measured + "/" + name);
  const std::string complete = ReadAll(measured + "/" + name);
  fs::remove_all(measured);

  writePrevious(path);
  const std::string previous = ReadAll(path);
  if (previous.empty() || previous == complete)
  {
    std::cerr << name << ": the previous file must differ from the new one\n";
    return false;
  }

  const int result = WriteInChild(write, path, complete.size() - 1);
  if (result != FailedNamingThePath)
  {
    std::cerr << name << ": a write cut short by one byte (" << complete.size()
              << " bytes) ended with " << result
              << " (0 is an error naming the path; 1 success, 2 an error without the path)\n";
    return false;
  }
  if (ReadAll(path) != previous)
  {
    std::cerr << name << ": a write cut short by one byte changed the previous file\n";
    return false;
  }
  if (TemporaryLeftIn(folder, name))
  {
    std::cerr << name << ": a write cut short by one byte left a temporary file\n";
    return false;
  }

  // A target that cannot be replaced: a folder of that name.
  const std::string blocked = folder + "-blocked";
  fs::remove_all(blocked);
  fs::create_directories(blocked + "/" + name);
  if (WriteInChild(write, blocked + "/" + name, RLIM_INFINITY) != FailedNamingThePath ||
    !fs::is_directory(blocked + "/" + name) || TemporaryLeftIn(blocked, name))
  {
    std::cerr << name << ": a write over a folder did not fail cleanly, naming the path\n";
    return false;
  }

  write(path);
  if (ReadAll(path) != complete || TemporaryLeftIn(folder, name))
  {
    std::cerr << name << ": the write without a limit did not give the complete file alone\n";
    return false;
  }
  std::cout << "ok: " << name << " (" << complete.size()
            << " bytes): cut short by its last byte, or over a folder, it fails naming the "
               "path and leaves the previous file\n";
  return true;
}

apv::PatchIndex MakeIndex(int patches)
{
  apv::PatchIndex index;
  index.Array = "density";
  index.Bins.Count = 256;
  index.Bins.Minimum = 0.0;
  index.Bins.Maximum = 1.0;
  index.Generation = "0123456789abcdef";
  for (int i = 0; i < patches; ++i)
  {
    apv::PatchRecord r;
    r.Entropy = 1.0 + i;
    r.Minimum = 0.0;
    r.Maximum = 1.0;
    r.Extent = { 0, 8, 0, 8, 8 * i, 8 * i + 8 };
    r.FiniteValues = 729.0;
    r.File = "rm_0123456789abcdef_p" + std::to_string(i) + ".vti";
    r.FileBytes = 4096.0;
    index.Patches.push_back(r);
  }
  return index;
}

std::vector<apv::PatchSeriesStep> MakeSeries(int steps)
{
  std::vector<apv::PatchSeriesStep> series;
  for (int i = 0; i < steps; ++i)
  {
    series.push_back({ 0.5 * i, "rm_t" + std::to_string(i) + ".patches.json" });
  }
  return series;
}

std::vector<std::string> MakeFiles(int files)
{
  std::vector<std::string> names;
  for (int i = 0; i < files; ++i)
  {
    names.push_back("rm_0123456789abcdef_p" + std::to_string(i) + ".vti");
  }
  return names;
}
} // namespace

int TestPatchMetadataWrites(int argc, char* argv[])
{
  const std::string temp = apvTest::ArgumentAfter(argc, argv, "-T", ".");
  bool ok = true;
  ok &= CheckWriter(
    temp, "rm.patches.json", [](const std::string& p) { apv::WritePatchIndex(p, MakeIndex(2)); },
    [](const std::string& p) { apv::WritePatchIndex(p, MakeIndex(5)); });
  ok &= CheckWriter(
    temp, "rm.series.json", [](const std::string& p) { apv::WritePatchSeries(p, MakeSeries(2)); },
    [](const std::string& p) { apv::WritePatchSeries(p, MakeSeries(5)); });
  ok &= CheckWriter(
    temp, "rm.vtpd", [](const std::string& p) { apv::WritePatchCollection(p, MakeFiles(2)); },
    [](const std::string& p) { apv::WritePatchCollection(p, MakeFiles(5)); });
  return ok ? 0 : 1;
}
