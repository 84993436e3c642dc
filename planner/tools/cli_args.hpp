#pragma once
// A small command-line parser for the muons tools: --key value options and --flag
// switches; unknown options and bad numbers are errors that name the option.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "muons/vehicle_profile.hpp"

namespace muons::cli {

class Args {
 public:
  // value_options take a value; flags do not. Arguments without -- are positional when
  // allowed, an error otherwise. Throws InputError on anything else.
  Args(int argc, char** argv, const std::set<std::string>& value_options, const std::set<std::string>& flags,
       bool allow_positional = false);
  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> get(const std::string& key) const;
  std::vector<std::string> all(const std::string& key) const;
  bool flag(const std::string& key) const { return flags_.count(key) > 0; }
  std::string require(const std::string& key) const;

 private:
  std::multimap<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

double parse_double(const std::string& field, const std::string& text);
long long parse_int(const std::string& field, const std::string& text);
// An integer within [lo, hi], or InputError naming the field and the range.
long long parse_int(const std::string& field, const std::string& text, long long lo, long long hi);
// A finite number > 0, or InputError "must be > 0 (UNIT), got TEXT" naming the field.
double parse_positive(const std::string& field, const std::string& text, const std::string& unit);
// A seed: any integer in [0, 2^64 - 1] (requests carry uint64 seeds), or InputError naming
// the field. Not parse_int: a negative seed would wrap round to a huge one unseen.
uint64_t parse_seed(const std::string& field, const std::string& text);
// True when argv asks for --help or -h.
bool wants_help(int argc, char** argv);
// When argv asks for --version: prints "PROGRAM VERSION" (the muons version) and returns true.
bool print_version_if_asked(int argc, char** argv, const char* program);
// A whole file, or InputError(field, "cannot read PATH").
std::string read_file(const std::string& path, const std::string& field);
// s without leading and trailing white space.
std::string trim(const std::string& s);

// "a,b[,c...]" -> numbers; the count must be within [min_count, max_count].
std::vector<double> parse_list(const std::string& field, const std::string& text, std::size_t min_count,
                               std::size_t max_count);

// --vehicle NAME|FILE and the per-field vehicle flags every tool takes.
struct VehicleFlag {
  const char* flag;    // "roll-limit": the VehicleLimits / VehicleModel field roll_limit
  double VehicleModel::*field;
};
const std::vector<VehicleFlag>& vehicle_flags();
// The value options above, for Args: "vehicle" and every vehicle flag.
std::set<std::string> vehicle_options();
extern const char* kVehicleUsage;  // their help lines
// A built-in profile's name, or a profile file (one profile; InputError names --vehicle).
VehicleProfile vehicle_profile_arg(const std::string& value);

}  // namespace muons::cli
