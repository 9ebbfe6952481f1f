/**
 * @file AtomicFile.h
 * @brief Writes a file so that a failed or interrupted write leaves the
 * previous file intact: into a temporary file in the same folder, renamed
 * over the target only once complete (a rename within one file system
 * replaces the target in one step).
 */
#ifndef apv_AtomicFile_h
#define apv_AtomicFile_h

#include "vtkAdaptiveVolumeRenderingModule.h" // For export macro

#include <functional>
#include <string>

namespace apv
{

/// Calls write(temporary) for a new file next to `path`, then renames it
/// over `path`. Throws std::runtime_error naming the path when the
/// temporary file cannot be made or renamed, and passes on what `write`
/// throws; either way the temporary file is removed and `path` is as it
/// was.
VTKADAPTIVEVOLUMERENDERING_EXPORT void WriteAtomically(
  const std::string& path, const std::function<void(const std::string& temporary)>& write);

} // namespace apv

#endif
