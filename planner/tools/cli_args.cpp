#include "cli_args.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "muons/error.hpp"
#include "muons/version.hpp"

namespace muons::cli {

Args::Args(int argc, char** argv, const std::set<std::string>& value_options, const std::set<std::string>& flags,
           bool allow_positional) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) {
      if (!allow_positional) throw InputError(a, "unexpected argument (options start with --)");
      positional_.push_back(a);
      continue;
    }
    a = a.substr(2);
    std::string value;
    bool inline_value = false;
    if (auto eq = a.find('='); eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
      inline_value = true;
    }
    if (flags.count(a)) {
      if (inline_value) throw InputError("--" + a, "takes no value");
      flags_.insert(a);
    } else if (value_options.count(a)) {
      if (!inline_value) {
        if (i + 1 >= argc) throw InputError("--" + a, "needs a value");
        value = argv[++i];
      }
      values_.emplace(a, value);
    } else {
      throw InputError("--" + a, "unknown option (see --help)");
    }
  }
}

std::optional<std::string> Args::get(const std::string& key) const {
  auto it = values_.equal_range(key);
  if (it.first == it.second) return std::nullopt;
  return std::prev(it.second)->second;  // the last one wins
}

std::vector<std::string> Args::all(const std::string& key) const {
  std::vector<std::string> out;
  for (auto [b, e] = values_.equal_range(key); b != e; ++b) out.push_back(b->second);
  return out;
}

std::string Args::require(const std::string& key) const {
  auto v = get(key);
  if (!v) throw InputError("--" + key, "is required");
  return *v;
}

bool wants_help(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) return true;
  return false;
}

bool print_version_if_asked(int argc, char** argv, const char* program) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--version")) {
      std::printf("%s %s\n", program, kVersion);
      return true;
    }
  return false;
}

std::string read_file(const std::string& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(field, "cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

double parse_double(const std::string& field, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
    if (!std::isfinite(v)) throw InputError(field, "must be a finite number, got '" + text + "'");
    return v;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception&) {
    throw InputError(field, "not a number: '" + text + "'");
  }
}

long long parse_int(const std::string& field, const std::string& text) {
  try {
    std::size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InputError(field, "not an integer: '" + text + "'");
  }
}

long long parse_int(const std::string& field, const std::string& text, long long lo, long long hi) {
  const long long v = parse_int(field, text);
  if (v < lo || v > hi) throw InputError(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + text);
  return v;
}

double parse_positive(const std::string& field, const std::string& text, const std::string& unit) {
  const double v = parse_double(field, text);
  if (!(v > 0)) throw InputError(field, "must be > 0 (" + unit + "), got " + text);
  return v;
}

uint64_t parse_seed(const std::string& field, const std::string& text) {
  const std::string range = "must be an integer in [0, 18446744073709551615], got '" + text + "'";
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) throw InputError(field, range);
  try {
    return std::stoull(text);
  } catch (const std::exception&) {  // out of range
    throw InputError(field, range);
  }
}

std::vector<double> parse_list(const std::string& field, const std::string& text, std::size_t min_count,
                               std::size_t max_count) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(parse_double(field, item));
  if (out.size() < min_count || out.size() > max_count)
    throw InputError(field, "expected " + std::to_string(min_count) +
                                (max_count != min_count ? " to " + std::to_string(max_count) : "") +
                                " comma-separated numbers, got '" + text + "'");
  return out;
}

const std::vector<VehicleFlag>& vehicle_flags() {
  static const std::vector<VehicleFlag> all = {
      {"length", &VehicleModel::length},
      {"width", &VehicleModel::width},
      {"roll-limit", &VehicleModel::roll_limit},
      {"pitch-min", &VehicleModel::pitch_min},
      {"pitch-max", &VehicleModel::pitch_max},
      {"roughness-limit", &VehicleModel::roughness_limit},
      {"ground-clearance", &VehicleModel::ground_clearance},
      {"tracking-margin", &VehicleModel::tracking_margin},
      {"drift-margin", &VehicleModel::drift_margin},
      {"slide-per-roll", &VehicleModel::slide_per_roll},
      {"patch-band", &VehicleModel::patch_band},
      {"body-height", &VehicleModel::body_height},
      {"ta-cost-limit", &VehicleModel::ta_cost_limit},
  };
  return all;
}

std::set<std::string> vehicle_options() {
  std::set<std::string> out{"vehicle"};
  for (const VehicleFlag& f : vehicle_flags()) out.insert(f.flag);
  return out;
}

const char* kVehicleUsage = R"(  --vehicle NAME|FILE   vehicle profile: husky (default: the measured Husky and planner),
                        husky-paper (the paper's), or a JSON profile file (docs/VEHICLES.md)
  --length M --width M --roll-limit RAD --pitch-min RAD --pitch-max RAD --roughness-limit M
  --ground-clearance M --tracking-margin M --drift-margin M --slide-per-roll M/RAD
  --patch-band M --body-height M --ta-cost-limit C
                        override one field of the profile's vehicle
)";

VehicleProfile vehicle_profile_arg(const std::string& value) {
  if (const VehicleProfile* p = find_builtin_profile(value)) return *p;
  std::vector<VehicleProfile> in_file;
  try {
    in_file = load_vehicle_profiles(value);
  } catch (const InputError& e) {
    if (value.find('/') == std::string::npos && value.find(".json") == std::string::npos) {
      std::string known;
      for (const auto& p : builtin_vehicle_profiles()) known += (known.empty() ? "" : ", ") + p.name;
      throw InputError("--vehicle", "\"" + value + "\" is neither a built-in profile (" + known + ") nor a profile file");
    }
    throw InputError("--vehicle", e.what());
  }
  if (in_file.size() != 1) throw InputError("--vehicle", value + " holds " + std::to_string(in_file.size()) + " profiles; give a file of one");
  return in_file[0];
}

}  // namespace muons::cli
