#include "stereocell/io/file_util.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <glob.h>
#include <sstream>
#include <system_error>
#include <unistd.h>

namespace stereocell::io {
namespace fs = std::filesystem;

namespace {

std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<int> counter{0};
  const fs::path target(path);
  fs::path parent = target.parent_path();
  if (parent.empty()) parent = ".";
  std::ostringstream name;
  name << "." << target.stem().string() << ".tmp" << getpid() << "_"
       << counter++ << target.extension().string();
  return (parent / name.str()).string();
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? path : p.string();
}

}  // namespace

void RequireReadableFile(const std::string& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw IoError::Missing(path);
  if (fs::is_directory(status)) {
    throw InvalidInput::InFile(path, "is a folder, expected a file");
  }
  if (!fs::is_regular_file(status)) {
    throw InvalidInput::InFile(path,
                               "is not a regular file (a pipe or device?)");
  }
  if (fs::file_size(path, ec) == 0 && !ec) {
    throw InvalidInput::InFile(path, "file is empty");
  }
  if (access(path.c_str(), R_OK) != 0) {
    throw IoError::CannotRead(path, std::generic_category().message(errno));
  }
}

std::vector<std::string> ExpandGlob(const std::string& pattern) {
  glob_t result{};
  const int rc = glob(pattern.c_str(), GLOB_NOSORT, nullptr, &result);
  std::vector<std::string> paths;
  if (rc == 0) {
    for (std::size_t i = 0; i < result.gl_pathc; ++i) {
      if (fs::is_regular_file(result.gl_pathv[i])) {
        paths.emplace_back(result.gl_pathv[i]);
      }
    }
  }
  globfree(&result);
  if (paths.empty()) {
    throw InvalidInput("'" + pattern +
                       "': matches no file (quote the pattern so the shell "
                       "passes it unexpanded, and check the folder)");
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

void MakeDirectories(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw IoError::CannotWrite(dir, "cannot create folder: " + ec.message());
  }
}

void WriteAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  const fs::path target(path);
  fs::path parent = target.parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent)) {
    throw IoError::CannotWrite(
        path, "folder '" + parent.string() + "' does not exist");
  }
  const fs::path temp = TemporaryPathFor(path);
  try {
    write(temp.string());
  } catch (...) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw;
  }
  std::error_code ec;
  if (!fs::exists(temp, ec)) {
    throw IoError::CannotWrite(path, "the writer produced no file");
  }
  fs::rename(temp, target, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(temp, ec);
    throw IoError::CannotWrite(path, why);
  }
}

OutputSet::OutputSet(const std::vector<std::string>& inputs) {
  for (const auto& input : inputs) inputs_.push_back(Canonical(input));
}

OutputSet::~OutputSet() {
  std::error_code ec;
  for (const auto& temp : temporaries_) {
    if (!temp.empty()) fs::remove(temp, ec);
  }
  if (committed_) return;
  // Folders this set created, deepest first, if nothing else is in them.
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    if (fs::is_empty(*it, ec)) fs::remove(*it, ec);
  }
}

void OutputSet::Add(const std::string& path) {
  if (path.empty()) throw InvalidInput("an output path is empty");
  const std::string canonical = Canonical(path);
  for (const auto& input : inputs_) {
    if (input == canonical) {
      throw InvalidInput::InFile(path,
                                 "is also an input of this run; "
                                 "refusing to overwrite it");
    }
  }
  for (const auto& other : canonical_) {
    if (other == canonical) {
      throw InvalidInput::InFile(path, "is given for two outputs");
    }
  }
  if (fs::is_directory(path)) {
    throw InvalidInput::InFile(path, "is a folder; expected a file name");
  }
  // The nearest existing folder on the way must be writable; missing
  // folders are created only when a file is written.
  fs::path folder = fs::path(canonical).parent_path();
  while (!folder.empty() && !fs::exists(folder)) folder = folder.parent_path();
  if (!fs::is_directory(folder) || access(folder.c_str(), W_OK) != 0) {
    throw IoError::CannotWrite(
        path, "'" + folder.string() + "' is not a writable folder");
  }
  targets_.push_back(path);
  canonical_.push_back(canonical);
  temporaries_.emplace_back();
}

void OutputSet::Write(const std::string& path,
                      const std::function<void(const std::string&)>& write) {
  const auto it = std::find(targets_.begin(), targets_.end(), path);
  STEREOCELL_CHECK(it != targets_.end()) << path << " was not added";
  std::string& temp =
      temporaries_[static_cast<std::size_t>(it - targets_.begin())];
  if (temp.empty()) temp = TemporaryPathFor(path);
  // Create the missing folders, remembering them for the destructor.
  std::vector<fs::path> missing;
  for (fs::path f = fs::path(temp).parent_path(); !f.empty() && !fs::exists(f);
       f = f.parent_path()) {
    missing.push_back(f);
  }
  MakeDirectories(fs::path(temp).parent_path().string());
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    created_.push_back(it->string());
  }
  write(temp);
  if (!fs::exists(temp)) {
    throw IoError::CannotWrite(path, "the writer produced no file");
  }
}

std::vector<std::string> OutputSet::Commit() {
  std::vector<std::string> written;
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    if (temporaries_[i].empty()) continue;
    std::error_code ec;
    fs::rename(temporaries_[i], targets_[i], ec);
    if (ec) throw IoError::CannotWrite(targets_[i], ec.message());
    temporaries_[i].clear();
    written.push_back(targets_[i]);
  }
  committed_ = true;
  return written;
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  WriteAtomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError::CannotWrite(path, "write failed");
  });
}

std::string ReadFile(const std::string& path) {
  RequireReadableFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError::CannotRead(path, std::generic_category().message(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int NestingDepth(std::string_view text) {
  // Flow and block nesting (JSON, YAML) and XML elements are counted apart,
  // so that closers of one kind cannot hide openers of the other.
  int flow = 0, xml = 0, deepest = 0;
  char quote = 0;             // the quote of the string we are in, or 0
  bool item_may_open = true;  // a "- " here would open a block item
  bool in_tag = false;        // between an XML "<name" and its ">"
  int line_items = 0;         // "- " items opened on this line
  auto open = [&](int* depth) {
    ++*depth;
    deepest = std::max(deepest, *depth);
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    if (quote != 0 && c != '\n') {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
      continue;
    }
    quote = 0;  // strings end at the line's end here
    if (c == '\n') {
      flow -= line_items;
      line_items = 0;
      item_may_open = true;
      continue;
    }
    if (c == '-' && (next == ' ' || next == '\t') && item_may_open) {
      ++line_items;
      open(&flow);
      continue;
    }
    item_may_open = c == ' ' || c == '\t' || c == ':';
    switch (c) {
      case '"':
      case '\'':
        if (!in_tag) quote = c;
        break;
      case '[':
      case '{':
        open(&flow);
        break;
      case ']':
      case '}':
        flow = std::max(flow - 1, line_items);
        break;
      case '<':
        if (next == '/') {
          xml = std::max(xml - 1, 0);
        } else if (std::isalpha(static_cast<unsigned char>(next))) {
          in_tag = true;
          open(&xml);
        }
        break;
      case '/':
        if (in_tag && next == '>') xml = std::max(xml - 1, 0);
        break;
      case '>':
        in_tag = false;
        break;
      default:
        break;
    }
  }
  return deepest;
}

void RequireShallow(std::string_view text, const std::string& path) {
  const int depth = NestingDepth(text);
  if (depth > kMaxNesting) {
    throw InvalidInput::InFile(path,
                               "nests " + std::to_string(depth) +
                                   " levels deep; at most " +
                                   std::to_string(kMaxNesting) + " are read");
  }
}

}  // namespace stereocell::io
