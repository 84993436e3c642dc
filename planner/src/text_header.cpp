#include "text_header.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "muons/error.hpp"

namespace muons::io {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, "cannot open file: " + std::string(std::strerror(errno)));
  const std::streamoff size = in.tellg();
  if (size < 0) throw InputError(path, "cannot tell the file's size");
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(data.data(), size);
  if (in.gcount() != size) throw InputError(path, "read error");
  return data;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

namespace {

void split(const std::string& data, std::size_t begin, std::size_t end, std::vector<std::string>& out) {
  out.clear();
  std::size_t i = begin;
  while (i < end) {
    while (i < end && std::isspace(static_cast<unsigned char>(data[i]))) ++i;
    const std::size_t start = i;
    while (i < end && !std::isspace(static_cast<unsigned char>(data[i]))) ++i;
    if (i > start) out.emplace_back(data, start, i - start);
  }
}

}  // namespace

TextHeader read_text_header(const std::string& path, const std::string& data, const std::string& last_key,
                            std::size_t max_bytes) {
  TextHeader h;
  std::vector<std::string> tok;
  std::size_t pos = 0;
  while (pos < data.size() && pos < max_bytes) {
    std::size_t eol = data.find('\n', pos);
    const std::size_t end = eol == std::string::npos ? data.size() : eol;
    if (std::memchr(data.data() + pos, '\0', end - pos))
      throw InputError(path, "header line " + std::to_string(h.line_count + 1) + " holds a NUL byte: not a text header");
    split(data, pos, end, tok);
    ++h.line_count;
    pos = eol == std::string::npos ? data.size() : eol + 1;
    h.bytes = pos;
    if (tok.empty() || tok[0][0] == '#') continue;
    h.lines.push_back(tok);
    if (lower(tok[0]) == last_key) {
      h.complete = true;
      break;
    }
  }
  return h;
}

std::size_t to_count(const std::string& path, const std::string& key, const std::string& v, std::size_t limit) {
  std::size_t n = 0;
  bool ok = !v.empty() && v.size() <= 19;
  for (char c : v) {
    if (!std::isdigit(static_cast<unsigned char>(c))) ok = false;
    else n = n * 10 + static_cast<std::size_t>(c - '0');
  }
  if (!ok) throw InputError(path, "header field " + key + " is not a non-negative integer: '" + v + "'");
  if (n > limit)
    throw InputError(path, "header field " + key + " is " + v + ", more than this reader takes (" +
                               std::to_string(limit) + ")");
  return n;
}

AsciiLines::AsciiLines(const std::string& path, const std::string& data, std::size_t from, std::size_t first_line)
    : path_(path), data_(data), pos_(from), line_(first_line) {}

bool AsciiLines::next(std::vector<std::string>& tokens) {
  while (pos_ < data_.size()) {
    const std::size_t eol = data_.find('\n', pos_);
    const std::size_t end = eol == std::string::npos ? data_.size() : eol;
    split(data_, pos_, end, tokens);
    ++line_;
    pos_ = eol == std::string::npos ? data_.size() : eol + 1;
    if (!tokens.empty()) return true;
  }
  return false;
}

double AsciiLines::number(const std::string& tok, bool single) const {
  const char* s = tok.c_str();
  char* end = nullptr;
  // strtof for float fields: a decimal rounded once to float, as the writer meant it.
  const double v = single ? static_cast<double>(std::strtof(s, &end)) : std::strtod(s, &end);
  if (end == s || *end != '\0') throw InputError(path_, "line " + std::to_string(line_) + ": '" + tok + "' is not a number");
  return v;
}

}  // namespace muons::io
