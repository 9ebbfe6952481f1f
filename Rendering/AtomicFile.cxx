#include "AtomicFile.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace apv
{
namespace
{
// Flushes a file (or folder) to the disk, so that a rename that follows it
// cannot leave an empty file after a crash. Best effort: a file system that
// cannot fsync still gets the rename.
void SyncPath(const std::string& path, int flags)
{
  const int fd = open(path.c_str(), flags | O_CLOEXEC);
  if (fd >= 0)
  {
    fsync(fd);
    close(fd);
  }
}
}

void WriteAtomically(
  const std::string& path, const std::function<void(const std::string& temporary)>& write)
{
  const std::filesystem::path target(path);
  const std::filesystem::path folder =
    target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  const std::string stem = (folder / ("." + target.filename().string() + ".tmp-")).string();
  // A new file of a name no one else holds. open() with O_EXCL and mode
  // 0666 lets the kernel apply the process's umask, as a plain create
  // would (mkstemp makes 0600 files, and reading the umask means setting it
  // for every thread of the process).
  std::random_device device;
  std::mt19937_64 names(device());
  std::string temporary;
  int fd = -1;
  int error = 0;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt)
  {
    char suffix[17];
    std::snprintf(suffix, sizeof suffix, "%016llx", static_cast<unsigned long long>(names()));
    temporary = stem + suffix;
    fd = open(temporary.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0666);
    error = errno;
    if (fd < 0 && error != EEXIST)
    {
      break;
    }
  }
  if (fd < 0)
  {
    throw std::runtime_error(
      "cannot create a temporary file next to '" + path + "': " + std::strerror(error));
  }
  close(fd);
  try
  {
    write(temporary);
    SyncPath(temporary, O_RDONLY);
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
    {
      throw std::runtime_error(
        "cannot rename '" + temporary + "' to '" + path + "': " + std::strerror(errno));
    }
    SyncPath(folder.string(), O_RDONLY | O_DIRECTORY);
  }
  catch (...)
  {
    std::remove(temporary.c_str());
    throw;
  }
}

} // namespace apv
