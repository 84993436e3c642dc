#pragma once
// Vehicle profiles the service knows: the built-in ones and those operators add (a file at
// start, PutVehicleProfile), stored as data_dir/profiles/NAME.json, durably like maps. Every
// call reads the directory, so replicas sharing it see each other's profiles.
#include <mutex>
#include <string>
#include <vector>

#include "muons/vehicle_profile.hpp"

namespace muons::server {

struct KnownProfile {
  VehicleProfile profile;
  bool builtin = false;
};

class ProfileStore {
 public:
  explicit ProfileStore(std::string data_dir);

  // Built-ins first, then the stored ones by name. A damaged file is skipped (and logged
  // by the caller through damaged()).
  std::vector<KnownProfile> list() const;
  // The named profile (empty: the default, husky); InputError naming `field` with the known
  // names when there is none.
  VehicleProfile find(const std::string& name, const std::string& field) const;
  // Validates (InputError naming "profile.<field>"), refuses built-in names, stores.
  void put(const VehicleProfile& profile);
  // NotFoundError when no stored profile has the name; InputError for a built-in one.
  void remove(const std::string& name);
  // Files under profiles/ that did not parse, with the reason (for the log and health).
  std::vector<std::string> damaged() const;

 private:
  std::string path_of(const std::string& name) const;
  std::string dir_, tmp_;
  mutable std::mutex mu_;  // serializes writers in this process; rename keeps readers whole
};

}  // namespace muons::server
