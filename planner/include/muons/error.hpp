#pragma once
// Errors for bad input: every message names the offending field (or file) and the problem,
// so that a server can hand it back verbatim as INVALID_ARGUMENT.
#include <stdexcept>
#include <string>

namespace muons {

class InputError : public std::invalid_argument {
 public:
  InputError(std::string field, const std::string& problem)
      : std::invalid_argument(field + ": " + problem), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

}  // namespace muons
