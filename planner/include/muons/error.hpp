#pragma once
// Errors for bad input: every message names the offending field (or file) and the problem,
// so that a server can hand it back verbatim as INVALID_ARGUMENT.
#include <stdexcept>
#include <string>

namespace muons {

class InputError : public std::invalid_argument {
 public:
  InputError(std::string field, const std::string& problem)
      : std::invalid_argument(field + ": " + problem), field_(std::move(field)), problem_(problem) {}
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }
  // The same problem with the field inside a larger message ("profile." + "vehicle.width").
  InputError within(const std::string& prefix) const { return InputError(prefix + field_, problem_); }

 private:
  std::string field_, problem_;
};

}  // namespace muons
