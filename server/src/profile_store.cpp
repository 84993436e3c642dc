#include "profile_store.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "durable_file.hpp"
#include "muons/error.hpp"
#include "service_errors.hpp"

namespace muons::server {
namespace {

constexpr const char* kSuffix = ".json";

bool is_profile_file(const std::string& f) {
  return f.size() > 5 && f.compare(f.size() - 5, 5, kSuffix) == 0;
}

// The stored profiles, and the files that are not one.
void read_all(const std::string& dir, std::vector<KnownProfile>* good, std::vector<std::string>* bad) {
  for (const std::string& f : list_dir(dir)) {
    if (!is_profile_file(f)) continue;
    std::ifstream in(dir + "/" + f, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    try {
      VehicleProfile p = parse_vehicle_profile(text.str(), f);
      if (p.name + kSuffix != f) throw InputError(f, "holds profile \"" + p.name + "\"");
      if (good) good->push_back({std::move(p), false});
    } catch (const InputError& e) {
      if (bad) bad->push_back(dir + "/" + f + ": " + e.what());
    }
  }
}

std::string names(const std::vector<KnownProfile>& all) {
  std::string out;
  for (const auto& k : all) out += (out.empty() ? "" : ", ") + k.profile.name;
  return out;
}

}  // namespace

ProfileStore::ProfileStore(std::string data_dir) : dir_(data_dir + "/profiles"), tmp_(data_dir + "/tmp") {
  make_dir(data_dir);
  make_dir(dir_);
  make_dir(tmp_);
}

std::string ProfileStore::path_of(const std::string& name) const { return dir_ + "/" + name + kSuffix; }

std::vector<KnownProfile> ProfileStore::list() const {
  std::vector<KnownProfile> all;
  for (const auto& p : builtin_vehicle_profiles()) all.push_back({p, true});
  read_all(dir_, &all, nullptr);
  return all;
}

std::vector<std::string> ProfileStore::damaged() const {
  std::vector<std::string> bad;
  read_all(dir_, nullptr, &bad);
  return bad;
}

VehicleProfile ProfileStore::find(const std::string& name, const std::string& field) const {
  const std::string wanted = name.empty() ? std::string(kDefaultVehicleProfile) : name;
  if (const VehicleProfile* b = find_builtin_profile(wanted)) return *b;
  validate_profile_name(wanted, field);  // a valid name is a safe file name
  // One file per request (read afresh: a replica's put is seen at once); the directory only
  // to name the known ones when it is missing or damaged.
  if (std::ifstream in{path_of(wanted), std::ios::binary}) {
    std::ostringstream text;
    text << in.rdbuf();
    try {
      VehicleProfile p = parse_vehicle_profile(text.str(), wanted + kSuffix);
      if (p.name == wanted) return p;
    } catch (const InputError&) {
      // damaged: as unknown (damaged() lists it for the operator)
    }
  }
  throw InputError(field, "unknown vehicle profile \"" + wanted + "\" (known: " + names(list()) + ")");
}

void ProfileStore::put(const VehicleProfile& profile) {
  try {
    profile.validate();
  } catch (const InputError& e) {
    throw e.within("profile.");
  }
  if (find_builtin_profile(profile.name))
    throw InputError("profile.name", "\"" + profile.name + "\" is a built-in profile; choose another name");
  std::lock_guard<std::mutex> lock(mu_);
  const std::string tmp = tmp_ + "/profile-" + profile.name + "-" + std::to_string(getpid()) + ".partial";
  write_file_durably(dir_, profile.name + kSuffix, {vehicle_profile_json(profile)}, tmp);
}

void ProfileStore::remove(const std::string& name) {
  if (find_builtin_profile(name)) throw InputError("name", "\"" + name + "\" is a built-in profile and cannot be deleted");
  validate_profile_name(name, "name");
  std::lock_guard<std::mutex> lock(mu_);
  if (std::remove(path_of(name).c_str()) != 0) throw NotFoundError("no vehicle profile \"" + name + "\"");
  fsync_dir(dir_);
}

}  // namespace muons::server
