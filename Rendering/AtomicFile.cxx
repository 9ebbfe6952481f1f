#include "AtomicFile.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

namespace apv
{

void WriteAtomically(
  const std::string& path, const std::function<void(const std::string& temporary)>& write)
{
  const std::filesystem::path target(path);
  const std::filesystem::path folder =
    target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string pattern = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = mkstemp(name.data());
  if (fd < 0)
  {
    throw std::runtime_error(
      "cannot create a temporary file next to '" + path + "': " + std::strerror(errno));
  }
  // mkstemp creates the file private (0600); give it what a plain create
  // would (0666 less the umask), as the renamed file replaces a normal one.
  const mode_t mask = umask(0);
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  close(fd);
  const std::string temporary(name.data());
  try
  {
    write(temporary);
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
    {
      throw std::runtime_error(
        "cannot rename '" + temporary + "' to '" + path + "': " + std::strerror(errno));
    }
  }
  catch (...)
  {
    std::remove(temporary.c_str());
    throw;
  }
}

} // namespace apv
