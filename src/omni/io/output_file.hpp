#pragma once
// Writing outputs safely (docs/reliability.md, section Output). Every file a command writes goes
// through here, so that:
// - a failed write (disk full, no permission, file size limit) is a WriteError naming the file,
//   never ignored;
// - a whole file (report, summary, timing, picture) is written to a temporary file in the same
//   folder and renamed into place, so a failure never leaves it truncated nor loses the previous
//   version;
// - nothing is written through a symbolic link: a link where a file goes is replaced by the file
//   (the rename replaces the link itself), a link where a folder goes is refused;
// - an output folder is locked for the run (flock on OUT/.omnistereo.lock), so two runs cannot
//   interleave their lines;
// - an existing output is replaced only with --force, and an output is never one of the inputs.
// POSIX calls (open with O_NOFOLLOW, mkstemp, flock, rename): std::filesystem has no no-follow
// open, no exclusive temporary file and no file lock.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "omni/core/error.hpp"

namespace omni {

// An output could not be written. Distinct from bad input (omni::Error), so that a loop which
// skips a bad frame and carries on stops at a write failure instead.
class WriteError : public Error {
 public:
  using Error::Error;
};

// JSON text for a file or a message: invalid UTF-8 in a string (a bad input line quoted in a
// message) becomes U+FFFD instead of throwing. indent < 0: one line.
std::string dump_json(const nlohmann::json& j, int indent = -1);

// Replaces path by a file holding bytes, atomically: written to a temporary file in the same
// folder (created exclusively, so never through a link), then renamed over path. A symlink at
// path is replaced, its target untouched. Throws WriteError naming path when anything fails; then
// the temporary is removed and a previous file at path is unchanged.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);
// dump_json(j, 2) and a newline, through write_file_atomic.
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& j);
// The image encoded by path's extension (cv::imencode: .png, .jpg, .tiff...), through
// write_file_atomic. Throws WriteError naming path when it cannot be encoded or written.
void write_image_atomic(const std::filesystem::path& path, const cv::Mat& image);

// Opens path for writing without following a symlink at it (O_NOFOLLOW): without append an
// existing file is emptied and a symlink there is removed first (the new file replaces it); with
// append a symlink is an error. Returns the file descriptor (the caller closes it). Throws
// WriteError naming path.
int open_output_fd(const std::filesystem::path& path, bool append);

// Removes a symbolic link at path (never its target), so that a writer which follows links
// (cv::VideoWriter) creates a file there instead. Nothing happens when path is not a link.
void remove_symlink(const std::filesystem::path& path);

// Creates a folder inside an output folder (and its parents). Throws WriteError naming it when it
// is a symbolic link or not a folder (outputs are never written through a link) or when it cannot
// be created. Only dir itself is checked: for OUT/a/b, call it for OUT/a first.
void make_output_subdir(const std::filesystem::path& dir);

// Refuses an output file path that already exists (a file, or a link, even a dangling one)
// unless force; a folder is refused even with force. option names the flag in the message.
// Throws omni::Error.
void check_output_file(const std::filesystem::path& path, bool force, const std::string& option);

// True when a and b name the same file: the same inode when both exist (hard links and symlinks
// included), else the same path once made absolute and normalised (std::filesystem::weakly_canonical).
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

// The output folder of one run, locked while the object lives.
class OutputDir {
 public:
  static constexpr const char* kLockName = ".omnistereo.lock";

  // Refuses a path that is a file, and a folder holding anything but the lock file unless force;
  // creates the folder; takes an exclusive flock on DIR/.omnistereo.lock (non-blocking: a folder
  // another run holds is refused at once). option names the flag in messages. Throws omni::Error.
  OutputDir(std::filesystem::path dir, bool force, const std::string& option = "--out");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
  int lock_fd_ = -1;
};

}  // namespace omni
