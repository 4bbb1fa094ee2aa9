#include "omni/io/output_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace omni {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) { return std::strerror(e); }

// Writes all of bytes to fd (retrying short writes and EINTR); returns 0 or the errno.
int write_all(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return ENOSPC;
    p += n;
    left -= std::size_t(n);
  }
  return 0;
}

bool is_link(const fs::path& p) {
  std::error_code ec;
  return fs::is_symlink(fs::symlink_status(p, ec));
}

}  // namespace

std::string dump_json(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (fs::is_directory(fs::symlink_status(path, ec)))
    throw WriteError(path.string(), "", "a file path", "a folder");
  // A name of our own beside the target; O_EXCL never opens an existing file or link, and the
  // kernel applies the umask to the mode as for any new file.
  static std::atomic<unsigned> counter{0};
  fs::path tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0 && attempt < 100; ++attempt) {
    std::string name = ".";
    name += path.filename().string();
    name += ".tmp.";
    name += std::to_string(::getpid());
    name += ".";
    name += std::to_string(counter++);
    tmp = dir / name;
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0)
    throw WriteError(path.string(), "", "a writable file (its folder must exist and be writable)",
                     errno_text(errno));
  int err = write_all(fd, bytes);
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && std::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    throw WriteError(path.string(), "", "a writable file",
                     errno_text(err) + " (not written; a previous file there is unchanged)");
  }
}

void write_json_atomic(const fs::path& path, const nlohmann::json& j) {
  write_file_atomic(path, dump_json(j, 2) + "\n");
}

void write_image_atomic(const fs::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> buf;
  bool ok = false;
  try {
    ok = cv::imencode(path.extension().string(), image, buf);
  } catch (const cv::Exception& e) {
    throw WriteError(path.string(), "", "an image OpenCV can encode by its extension", e.what());
  }
  if (!ok) throw WriteError(path.string(), "", "an image OpenCV can encode by its extension");
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

void remove_symlink(const fs::path& path) {
  std::error_code ec;
  if (is_link(path)) fs::remove(path, ec);  // the link only, never its target
}

int open_output_fd(const fs::path& path, bool append) {
  if (!append) remove_symlink(path);
  const int flags = O_WRONLY | O_CREAT | O_NOFOLLOW | O_CLOEXEC | (append ? O_APPEND : O_TRUNC);
  const int fd = ::open(path.c_str(), flags, 0666);
  if (fd < 0) {
    const int e = errno;
    if (e == ELOOP)
      throw WriteError(path.string(), "", "a file (outputs are never written through a link)",
                       "a symbolic link");
    throw WriteError(path.string(), "", "a writable file", errno_text(e));
  }
  return fd;
}

void make_output_subdir(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (fs::is_symlink(st))
    throw WriteError(dir.string(), "", "a folder (outputs are never written through a link)",
                     "a symbolic link");
  if (fs::exists(st) && !fs::is_directory(st))
    throw WriteError(dir.string(), "", "a folder", "a file");
  fs::create_directories(dir, ec);
  if (ec) throw WriteError(dir.string(), "", "a folder that can be created", ec.message());
}

void check_output_file(const fs::path& path, bool force, const std::string& option) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (!fs::exists(st) && !fs::is_symlink(st)) return;
  if (fs::is_directory(st)) throw Error(path.string(), option, "a file path", "a folder");
  if (!force)
    throw Error(path.string(), option, "a path that does not exist yet (or --force to replace it)",
                fs::is_symlink(st) ? "an existing symbolic link" : "an existing file");
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const fs::path ca = fs::weakly_canonical(fs::absolute(a, ec), ec);
  const fs::path cb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  return ca == cb;
}

OutputDir::OutputDir(fs::path dir, bool force, const std::string& option) : dir_(std::move(dir)) {
  std::error_code ec;
  const auto holds_outputs = [&] {
    for (const auto& e : fs::directory_iterator(dir_, ec))
      if (e.path().filename() != kLockName) return true;
    return false;
  };
  const fs::file_status st = fs::status(dir_, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw Error(dir_.string(), option, "a folder (new or empty, or --force)", "a file");
  if (fs::exists(st) && !force && holds_outputs())
    throw Error(dir_.string(), option, "an empty or new folder (or --force to write into it)",
                "a non-empty folder");
  fs::create_directories(dir_, ec);
  if (ec) throw Error(dir_.string(), option, "a folder that can be created", ec.message());
  const fs::path lock = dir_ / kLockName;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (lock_fd_ < 0)
    throw Error(lock.string(), option, "a lock file that can be created in the output folder",
                errno_text(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (e == EWOULDBLOCK)
      throw Error(dir_.string(), option, "an output folder no other run is writing to",
                  "a folder another omnistereo run holds (its lock " + lock.string() + ")");
    throw Error(lock.string(), option, "a lockable file", errno_text(e));
  }
  // Checked again under the lock: a run that held it a moment ago may have filled the folder.
  if (!force && holds_outputs()) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw Error(dir_.string(), option, "an empty or new folder (or --force to write into it)",
                "a non-empty folder");
  }
}

OutputDir::~OutputDir() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock; the file stays (see kLockName)
}

}  // namespace omni
