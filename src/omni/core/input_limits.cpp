#include "omni/core/input_limits.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include "omni/core/error.hpp"

namespace omni {

namespace fs = std::filesystem;

namespace {

std::string bytes_text(std::uintmax_t n) {
  if (n >= (1u << 20) && n % (1u << 20) == 0) return std::to_string(n >> 20) + " MiB";
  return std::to_string(n) + " bytes";
}

}  // namespace

std::string describe_path(const fs::path& path) {
  std::error_code ec;
  const fs::file_status s = fs::status(path, ec);
  if (ec) {
    if (ec == std::errc::too_many_symbolic_link_levels) return "a symlink loop";
    if (ec == std::errc::no_such_file_or_directory || ec == std::errc::not_a_directory) {
      std::error_code lec;
      if (fs::is_symlink(fs::symlink_status(path, lec))) return "a dangling symlink";
      return "no such file";
    }
    if (ec == std::errc::permission_denied) return "a path that may not be read (permission denied)";
    return "an unreadable path (" + ec.message() + ")";
  }
  switch (s.type()) {
    case fs::file_type::regular: return "a regular file";
    case fs::file_type::directory: return "a folder";
    case fs::file_type::fifo: return "a FIFO (named pipe)";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    case fs::file_type::not_found: return "no such file";
    default: return "not a regular file";
  }
}

std::uintmax_t check_readable_file(const fs::path& path, const std::string& expected,
                                   std::uintmax_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || ec) throw Error(path.string(), "", expected, describe_path(path));
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw Error(path.string(), "", expected, "an unreadable file (" + ec.message() + ")");
  if (size > max_bytes)
    throw Error(path.string(), "", expected + " of at most " + bytes_text(max_bytes),
                std::to_string(size) + " bytes");
  return size;
}

std::string read_text_file(const fs::path& path, const std::string& expected,
                           std::uintmax_t max_bytes) {
  const std::uintmax_t size = check_readable_file(path, expected, max_bytes);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path.string(), "", expected, std::strerror(errno));
  std::string text;
  text.reserve(std::size_t(size));
  char buf[1 << 16];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    if (text.size() + n > max_bytes) {
      std::fclose(f);
      throw Error(path.string(), "", expected + " of at most " + bytes_text(max_bytes),
                  "a file that grows while read");
    }
    text.append(buf, n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw Error(path.string(), "", expected, "a read error");
  return text;
}

LineReader::LineReader(const fs::path& path, const std::string& expected,
                       std::uintmax_t max_file_bytes, std::size_t max_line_bytes)
    : path_(path.string()), max_line_bytes_(max_line_bytes), buf_(1 << 16) {
  check_readable_file(path, expected, max_file_bytes);
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw Error(path_, "", expected, std::strerror(errno));
}

LineReader::LineReader(InMemory text, std::string name, std::size_t max_line_bytes)
    : path_(std::move(name)),
      max_line_bytes_(max_line_bytes),
      buf_(text.text.begin(), text.text.end()),
      end_(text.text.size()) {}

LineReader::~LineReader() {
  if (file_) std::fclose(file_);
}

bool LineReader::next(std::string& line) {
  line.clear();
  bool any = false;
  for (;;) {
    if (pos_ == end_) {
      if (!file_) break;  // text in memory: all of it is in buf_
      end_ = std::fread(buf_.data(), 1, buf_.size(), file_);
      pos_ = 0;
      if (end_ == 0) {
        if (std::ferror(file_)) throw Error(path_, "", "a readable file", "a read error");
        break;
      }
    }
    any = true;
    const char* begin = buf_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', end_ - pos_);
    const std::size_t n = nl ? std::size_t(static_cast<const char*>(nl) - begin) : end_ - pos_;
    if (line.size() + n > max_line_bytes_)
      throw Error(path_ + ":" + std::to_string(line_number_ + 1), "",
                  "a line of at most " + bytes_text(max_line_bytes_), "a longer line");
    line.append(begin, n);
    pos_ += n;
    if (nl) {
      ++pos_;
      break;
    }
  }
  if (!any) return false;
  ++line_number_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

std::string truncate_for_message(std::string_view text, std::size_t max_chars) {
  if (text.size() <= max_chars) return std::string(text);
  return std::string(text.substr(0, max_chars)) + "... (" + std::to_string(text.size()) +
         " characters)";
}

std::string quote_for_message(std::string_view text, std::size_t max_chars) {
  std::string out(1, '\'');
  out.append(truncate_for_message(text, max_chars)).push_back('\'');
  return out;
}

int json_nesting_depth(std::string_view text, int limit) {
  int depth = 0, max_depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) max_depth = depth;
      if (max_depth > limit) return max_depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return max_depth;
}

void check_storage_nesting(std::string_view text, const std::string& file) {
  // OpenCV 4.6's XML parser dereferences a null pointer when an attribute's '=' is followed by
  // nothing but white space up to the end of the text (found by fuzz_corner_file: "<?xml n=").
  // OpenCV reads the text up to its first NUL byte: a text file has none.
  if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos)
    throw Error(file, "", "a text file", "a NUL byte at offset " + std::to_string(nul));
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const std::size_t last = text.find_last_not_of(" \t\r\n");
  if (first != std::string_view::npos && text[first] == '<' && text[last] == '=')
    throw Error(file, "", "complete XML (an attribute value after '=')", "the end of the file");
  const std::string expected =
      "nesting of at most " + std::to_string(limits::kMaxNestingDepth) + " levels";
  int flow = 0, xml = 0, line = 1;
  std::size_t line_start = 0;
  bool at_line_start = true;
  char quote = 0;
  char prev = '\n';  // the previous character on this line, '\n' at its start
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
      at_line_start = true;
      quote = 0;  // OpenCV's quoted strings end on their line
      prev = '\n';
      continue;
    }
    if (at_line_start) {
      if (c == ' ' || c == '-' || c == '\t') {
        if (int(i - line_start) >= limits::kMaxIndentColumns)
          throw Error(file + ":" + std::to_string(line), "",
                      "indentation of at most " + std::to_string(limits::kMaxIndentColumns) +
                          " columns (" + expected + ")");
        continue;
      }
      at_line_start = false;
    }
    if (quote) {
      if (c == '\\' && quote == '"') ++i;
      else if (c == quote) quote = 0;
      continue;
    }
    if ((c == '"' || c == '\'') && prev != '\0' && std::strchr("\n:-[{,=> \t", prev)) {
      quote = c;
    } else if (c == '#' && (prev == '\n' || prev == ' ' || prev == '\t')) {
      // A YAML comment: skip to the end of the line.
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    } else if (c == '[' || c == '{') {
      if (++flow > limits::kMaxNestingDepth)
        throw Error(file + ":" + std::to_string(line), "", expected, "deeper nesting");
    } else if ((c == ']' || c == '}') && flow > 0) {
      --flow;
    } else if (c == '<' && i + 1 < text.size()) {
      const char n = text[i + 1];
      if (n == '/') {
        if (xml > 0) --xml;
      } else if (std::isalpha(static_cast<unsigned char>(n)) || n == '_') {
        if (++xml > limits::kMaxNestingDepth)
          throw Error(file + ":" + std::to_string(line), "", expected, "deeper XML elements");
      }
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '>' && xml > 0) {
      --xml;  // a self-closing element
    }
    prev = c;
  }
}

}  // namespace omni
