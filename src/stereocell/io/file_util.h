// Files: existence checks, glob expansion, and writes that never leave a
// half-written file behind.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace stereocell::io {

// Throws IoError::Missing unless `path` is an existing regular file, and
// InvalidInput if it is empty.
void RequireReadableFile(const std::string& path);

// Expands a shell glob ("data/left*.png") into sorted paths. A pattern with
// no wildcard that names an existing file returns that file. Throws
// InvalidInput naming the pattern when nothing matches.
std::vector<std::string> ExpandGlob(const std::string& pattern);

// Creates `dir` and its parents if needed; throws IoError on failure.
void MakeDirectories(const std::string& dir);

// Writes a file atomically: `write` is called with a temporary path in the
// same folder (same extension, so extension-dispatching writers still work);
// when it returns, the temporary file is renamed onto `path`. If `write`
// throws, or leaves no file, the temporary file is removed and `path` is
// untouched.
void WriteAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write);

// Atomically writes `bytes` to `path`.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Reads a whole file; throws IoError naming the path.
std::string ReadFile(const std::string& path);

}  // namespace stereocell::io
