// Files: existence checks, glob expansion, and writes that never leave a
// half-written file behind.
#pragma once

#include <functional>
#include <string>
#include <string_view>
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

// A set of output files written all-or-nothing: each file is written to a
// temporary name beside its target, and only Commit() renames them into
// place. Destroying an uncommitted set removes its temporaries, so a run
// that fails midway leaves no output file at all. Paths are checked when
// they are added, before any long work: not empty, not a folder, not one
// of the protected inputs, not added twice; their folders are created.
class OutputSet {
 public:
  // `inputs`: files this run reads, which it must never overwrite.
  explicit OutputSet(const std::vector<std::string>& inputs);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Validates and registers `path`; throws InvalidInput / IoError.
  void Add(const std::string& path);
  // Calls write(temp_path) for a registered path.
  void Write(const std::string& path,
             const std::function<void(const std::string&)>& write);
  // Renames every written file into place, in the order added; returns the
  // paths written.
  std::vector<std::string> Commit();

 private:
  std::vector<std::string> inputs_;       // canonical
  std::vector<std::string> targets_;      // as given
  std::vector<std::string> canonical_;    // of targets_
  std::vector<std::string> temporaries_;  // "" until written
  std::vector<std::string> created_;      // folders made, outermost first
  bool committed_ = false;
};

// Reads a whole file; throws IoError naming the path.
std::string ReadFile(const std::string& path);

// The deepest nesting in a JSON, YAML or XML text, counted conservatively:
// brackets and braces outside quoted strings, "- " block items (each
// counted until the end of its line), and XML elements. The parsers underneath recurse: OpenCV's
// FileStorage (YAML and XML) and nlohmann's dump overflow the stack at
// about 50 000 levels, which fit in 100 KB (measured with OpenCV 4.6 and
// nlohmann 3.11: a segmentation fault, not an exception).
int NestingDepth(std::string_view text);

// Every file stereocell reads as JSON, YAML or XML nests at most this deep
// (its own files at most 6).
inline constexpr int kMaxNesting = 64;

// Throws InvalidInput naming `path` when `text` nests deeper than
// kMaxNesting.
void RequireShallow(std::string_view text, const std::string& path);

}  // namespace stereocell::io
