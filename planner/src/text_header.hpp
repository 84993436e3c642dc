#pragma once
// What the PCD and PLY readers share: the whole file in memory, a text header read line by
// line up to its last keyword, counts that must be whole numbers, numbers that must be
// numbers, and floats from raw bytes. Internal to the planner library.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace muons::io {

// A float32 (size 4) or float64 (size 8) in the machine's byte order, from unaligned bytes.
inline double float_at(const uint8_t* p, std::size_t size) {
  if (size == 4) {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  double v;
  std::memcpy(&v, p, 8);
  return v;
}

// The file's bytes; throws InputError naming the file when it cannot be read.
std::string read_file(const std::string& path);

std::string lower(std::string s);

struct TextHeader {
  std::vector<std::vector<std::string>> lines;  // tokenized; blank lines and '#' comments dropped
  std::size_t bytes = 0;                        // header length including the last line's newline
  std::size_t line_count = 0;                   // lines in the header, comments included
  bool complete = false;                        // the line starting with last_key was found
};
// Reads header lines from `data` up to and including the one whose first token is last_key
// (case-insensitive), within max_bytes. A NUL byte in the header makes it not text: refused.
TextHeader read_text_header(const std::string& path, const std::string& data, const std::string& last_key,
                            std::size_t max_bytes = 65536);

// A non-negative integer header value, at most `limit`.
std::size_t to_count(const std::string& path, const std::string& key, const std::string& value,
                     std::size_t limit = std::size_t(1) << 40);

// Cursor over ASCII data lines after a header: next() gives the tokens of the next non-blank
// line and its line number in the file; number() parses one as float or double, or throws
// "line N: 'tok' is not a number".
class AsciiLines {
 public:
  AsciiLines(const std::string& path, const std::string& data, std::size_t from, std::size_t first_line);
  bool next(std::vector<std::string>& tokens);
  std::size_t line() const { return line_; }
  double number(const std::string& token, bool single) const;

 private:
  const std::string& path_;
  const std::string& data_;
  std::size_t pos_;
  std::size_t line_;
};

}  // namespace muons::io
