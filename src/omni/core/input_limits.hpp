#pragma once
// Limits on what the readers of outside data accept, and the bounded reading that enforces them
// (docs/reliability.md lists each limit and the reaction to it). Every reader of a file from
// outside goes through read_text_file / check_readable_file, so a FIFO, a device such as
// /dev/zero, a folder or a huge file is a clear omni::Error naming the path, never a hang, an
// unbounded allocation or a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace omni::limits {

// Containers inside containers (YAML, JSON, OpenCV FileStorage): real files nest under 10 levels;
// recursive parsers and printers overflow the stack somewhere past 10^4.
inline constexpr int kMaxNestingDepth = 64;
// Leading indentation (spaces and "- " sequence markers) of a block-style YAML line, columns: a
// bound on block nesting for OpenCV FileStorage, which recurses per level.
inline constexpr int kMaxIndentColumns = 256;
// YAML nodes after expanding aliases (an alias bomb expands exponentially).
inline constexpr std::size_t kMaxYamlNodes = 200'000;
// Configuration-like YAML: options, rig.yaml, Kalibr camchain, scenarios.
inline constexpr std::uintmax_t kMaxConfigBytes = 4u << 20;
// Calibration corner files (OpenCV FileStorage): 100 views of 10^4 corners fit.
inline constexpr std::uintmax_t kMaxCornerFileBytes = 64u << 20;
// frames.csv and JSON Lines files (obstacles.jsonl, scan.jsonl, gt/objects.jsonl) are read line
// by line; one line may hold this much.
inline constexpr std::size_t kMaxLineBytes = 16u << 20;
inline constexpr std::uintmax_t kMaxTableBytes = 4ull << 30;
// Frames of a sequence (frames.csv lines, a scenario's duration times its frame rate).
inline constexpr std::int64_t kMaxFrames = 1'000'000;
// Width or height of any image a reader accepts (rig image_size, PNG, PFM), px.
inline constexpr int kMaxImageSide = 16384;
// Small JSON files read whole (dem/grid.json, timing.json).
inline constexpr std::uintmax_t kMaxSmallJsonBytes = 1u << 20;
// Images (PNG, TIFF, PFM) on disk.
inline constexpr std::uintmax_t kMaxImageBytes = 2ull << 30;

}  // namespace omni::limits

namespace omni {

// What is at path, for messages: "a regular file", "no such file", "a folder", "a FIFO",
// "a character device", "a block device", "a socket", "a symlink loop", ...; never throws.
std::string describe_path(const std::filesystem::path& path);

// Throws omni::Error(path, "", expected, what is there) unless path is a regular file (after
// symlinks) of at most max_bytes. Returns its size.
std::uintmax_t check_readable_file(const std::filesystem::path& path, const std::string& expected,
                                   std::uintmax_t max_bytes);

// The whole file as text, after check_readable_file; throws omni::Error naming the path when it
// cannot be read or grows past max_bytes while being read.
std::string read_text_file(const std::filesystem::path& path, const std::string& expected,
                           std::uintmax_t max_bytes);

// Reads a file line by line with a bound on the line length (limits::kMaxLineBytes): a longer
// line is an omni::Error naming file:line. A trailing '\r' is removed.
class LineReader {
 public:
  LineReader(const std::filesystem::path& path, const std::string& expected,
             std::uintmax_t max_file_bytes = limits::kMaxTableBytes,
             std::size_t max_line_bytes = limits::kMaxLineBytes);
  // Lines of text already in memory; name is for messages.
  struct InMemory {
    std::string_view text;
  };
  explicit LineReader(InMemory text, std::string name = "text",
                      std::size_t max_line_bytes = limits::kMaxLineBytes);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line into `line`; false at the end of the file.
  bool next(std::string& line);
  int line_number() const { return line_number_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t max_line_bytes_;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  int line_number_ = 0;
};

// text cut to at most max_chars, with "..." and the full length when cut: for messages that echo
// a value from outside.
std::string truncate_for_message(std::string_view text, std::size_t max_chars = 80);

// truncate_for_message in single quotes.
std::string quote_for_message(std::string_view text, std::size_t max_chars = 80);

// Nesting depth of JSON text ('[' and '{' outside strings): the parse of a valid prefix never
// goes deeper than this. Stops counting at limit + 1.
int json_nesting_depth(std::string_view text, int limit = limits::kMaxNestingDepth);

// Throws omni::Error(file, "", ...) when the text, read as OpenCV FileStorage YAML, JSON or XML,
// nests deeper than limits::kMaxNestingDepth (flow brackets, XML elements) or indents a block
// line past limits::kMaxIndentColumns, or is XML ending in an attribute's '=' (OpenCV 4.6's XML
// parser crashes on that). A conservative pre-scan: OpenCV's parsers recurse.
void check_storage_nesting(std::string_view text, const std::string& file);

}  // namespace omni
