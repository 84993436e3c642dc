#pragma once
// A small JSON reader for the planner's own files (vehicle profiles): objects, arrays,
// strings, numbers, true, false, null. Errors name the source and the line.
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace muons::json {

struct Value {
  enum class Kind { Null, Bool, Number, String, Array, Object } kind = Kind::Null;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<Value> array;
  std::vector<std::pair<std::string, Value>> object;  // in the file's order
  int line = 1;                                        // where the value starts

  const char* kind_name() const;
};

// InputError naming `source` (and the line) on malformed text or a key given twice.
Value parse(const std::string& text, const std::string& source);

}  // namespace muons::json
