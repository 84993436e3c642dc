#include "client.hpp"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <cstdio>

#include "muons/error.hpp"
#include "muons/vehicle_profile.hpp"

namespace muons::client {

std::string to_json(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.always_print_primitive_fields = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

int rpc_failed(const grpc::Status& st) {
  std::fprintf(stderr, "muons-client: %s: %s\n", grpc::StatusCode(st.error_code()) == grpc::StatusCode::UNAVAILABLE
                                                     ? "server unavailable"
                                                     : "rpc failed",
               st.error_message().c_str());
  return 64 + static_cast<int>(st.error_code());
}

v1::VehicleProfile profile_file(const std::string& path) {
  const VehicleProfile p = cli::vehicle_profile_arg(path);
  v1::VehicleProfile out;
  const auto st = google::protobuf::util::JsonStringToMessage(vehicle_profile_json(p), &out);
  if (!st.ok()) throw InputError("--vehicle", path + ": " + std::string(st.message()));
  return out;
}

bool is_file(const std::string& path) { return access(path.c_str(), R_OK) == 0; }

SendProgress::SendProgress(std::string what, std::size_t total)
    : what_(std::move(what)), total_(total), tty_(isatty(STDERR_FILENO)) {}

void SendProgress::sent(std::size_t bytes) {
  if (total_ <= (4u << 20)) return;
  const int pct = static_cast<int>(100.0 * bytes / total_);
  if (tty_ ? pct == last_pct_ : pct / 25 == last_pct_ / 25) return;
  std::fprintf(stderr, tty_ ? "\r%s: %3d%% (%.1f of %.1f MB)" : "%s: %3d%% (%.1f of %.1f MB)\n", what_.c_str(), pct,
               bytes / 1e6, total_ / 1e6);
  last_pct_ = pct;
}

void SendProgress::done() {
  if (tty_ && last_pct_ >= 0) std::fprintf(stderr, "\n");
}

v1::MapFormat file_format(const std::string& path, const std::optional<std::string>& given, const std::string& field) {
  std::string fmt = given.value_or(path.substr(path.find_last_of('.') + 1));
  for (auto& ch : fmt) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (fmt == "pcd") return v1::MAP_FORMAT_PCD;
  if (fmt == "ply") return v1::MAP_FORMAT_PLY;
  if (fmt == "xyz" || fmt == "raw" || fmt == "bin") return v1::MAP_FORMAT_XYZ;
  if (fmt == "las" || fmt == "laz") return v1::MAP_FORMAT_LAS;  // the server explains why LAZ cannot be read
  if (fmt == "tif" || fmt == "tiff" || fmt == "geotiff") return v1::MAP_FORMAT_GEOTIFF;
  throw InputError(field, "unknown format '" + fmt + "' of " + path + " (pcd, ply, las, xyz or tif)");
}

}  // namespace muons::client
