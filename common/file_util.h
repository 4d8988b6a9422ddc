// Atomic file output: nothing already written is lost if a run dies.
#pragma once

#include <string>

namespace dpba {

// Writes `content` to `path` via a temporary file in the same directory and
// rename(2). Creates missing parent directories. Throws InputError naming
// the path on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Creates a directory and its parents; throws InputError naming the path.
void CreateDirectories(const std::string& path);

}  // namespace dpba
