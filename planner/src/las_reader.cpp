#include "las_reader.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

#include "muons/error.hpp"

namespace muons {
namespace {

// Byte offsets in the public header block (all versions share the first 227 bytes).
constexpr std::size_t kHeaderSize = 94, kPointOffset = 96, kVlrCount = 100, kFormat = 104, kRecordLength = 105,
                      kLegacyCount = 107, kScale = 131, kOffset = 155, kCount14 = 247;
constexpr std::size_t kVlrHeader = 54;  // reserved, user id, record id, length after header, description

// Minimum record length of each point data format (LAS 1.4 R15, section 2.6).
constexpr int kFormatLength[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

template <typename T>
T get(const std::vector<char>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);  // LAS is little endian, as Debian's amd64/arm64 are
  return v;
}

}  // namespace

LasRead read_las(const std::string& path, std::size_t size, bool ground_only) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<char> head(std::min<std::size_t>(size, 375));
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (head.size() < 4 || std::memcmp(head.data(), "LASF", 4) != 0)
    throw InputError(path, "not a LAS file: it does not start with 'LASF'");
  if (head.size() < 227) throw InputError(path, "truncated: a LAS header has at least 227 bytes, the file " + std::to_string(size));
  const int major = static_cast<uint8_t>(head[24]), minor = static_cast<uint8_t>(head[25]);
  const std::string version = std::to_string(major) + "." + std::to_string(minor);
  if (major != 1 || minor > 4) throw InputError(path, "LAS version " + version + " is not supported (1.0 to 1.4 are)");
  const std::size_t header_size = get<uint16_t>(head, kHeaderSize);
  const std::size_t need = minor <= 2 ? 227 : minor == 3 ? 235 : 375;
  if (header_size < need || header_size > size)
    throw InputError(path, "LAS " + version + " header size " + std::to_string(header_size) + " is invalid (at least " +
                               std::to_string(need) + " bytes, within the file's " + std::to_string(size) + ")");
  const uint8_t format_byte = static_cast<uint8_t>(head[kFormat]);
  if (format_byte & 0xC0)  // LASzip marks compressed data with the top bits of the format id
    throw InputError(path, "LAZ (compressed LAS) cannot be read: Debian ships no LASzip library; decompress it "
                           "first, e.g. `pdal translate in.laz out.las` or `laszip -i in.laz -o out.las`");
  const int format = format_byte;
  if (format > 10) throw InputError(path, "LAS point data format " + std::to_string(format) + " is not defined (0 to 10 are)");
  const std::size_t record = get<uint16_t>(head, kRecordLength);
  if (record < static_cast<std::size_t>(kFormatLength[format]))
    throw InputError(path, "point record length " + std::to_string(record) + " is shorter than point data format " +
                               std::to_string(format) + " needs (" + std::to_string(kFormatLength[format]) + " bytes)");
  const std::size_t data_at = get<uint32_t>(head, kPointOffset);
  if (data_at < header_size || data_at > size)
    throw InputError(path, "offset to point data " + std::to_string(data_at) + " lies outside the file (header " +
                               std::to_string(header_size) + " bytes, file " + std::to_string(size) + ")");
  uint64_t count = get<uint32_t>(head, kLegacyCount);
  if (minor == 4 && get<uint64_t>(head, kCount14) != 0) count = get<uint64_t>(head, kCount14);

  // The variable-length records sit between the header and the point data; walking them
  // catches a VLR count the file does not hold.
  const uint32_t vlrs = get<uint32_t>(head, kVlrCount);
  std::size_t at = header_size;
  for (uint32_t i = 0; i < vlrs; ++i) {
    std::vector<char> vh(kVlrHeader);
    in.seekg(static_cast<std::streamoff>(at));
    if (at + kVlrHeader > data_at || !in.read(vh.data(), kVlrHeader))
      throw InputError(path, "the header declares " + std::to_string(vlrs) + " variable-length records but record " +
                                 std::to_string(i + 1) + " would overrun the point data at byte " + std::to_string(data_at));
    at += kVlrHeader + get<uint16_t>(vh, 20);  // record length after the header
    if (at > data_at)
      throw InputError(path, "variable-length record " + std::to_string(i + 1) + " of " + std::to_string(vlrs) +
                                 " ends at byte " + std::to_string(at) + ", past the point data at byte " + std::to_string(data_at));
  }

  if (count == 0) throw InputError(path, "the map is empty: the LAS header declares 0 points");
  const std::size_t have = size - data_at;
  if (count > have / record)
    throw InputError(path, "truncated: the header declares " + std::to_string(count) + " points of " + std::to_string(record) +
                               " bytes but only " + std::to_string(have) + " bytes of point data follow");
  double scale[3], offset[3];
  for (int a = 0; a < 3; ++a) {
    scale[a] = get<double>(head, kScale + 8 * a);
    offset[a] = get<double>(head, kOffset + 8 * a);
    if (!std::isfinite(scale[a]) || scale[a] == 0 || !std::isfinite(offset[a]))
      throw InputError(path, std::string("LAS ") + "xyz"[a] + " scale factor and offset must be finite and the scale non-zero");
  }
  // Classification: the low five bits of byte 15 in formats 0-5, all of byte 16 in 6-10.
  const std::size_t class_at = format <= 5 ? 15 : 16;
  const uint8_t class_mask = format <= 5 ? 0x1F : 0xFF;

  LasRead out;
  out.points_in_file = count;
  out.points.reserve(count);
  in.seekg(static_cast<std::streamoff>(data_at));
  constexpr std::size_t kChunk = 65536;
  constexpr double kLargeCoordinate = 1e4;  // m
  bool have_origin = false;
  std::vector<char> buf;
  for (uint64_t done = 0; done < count;) {
    const std::size_t n = static_cast<std::size_t>(std::min<uint64_t>(kChunk, count - done));
    buf.resize(n * record);
    if (!in.read(buf.data(), static_cast<std::streamsize>(buf.size()))) throw InputError(path, "read error in the point data");
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t r = i * record;
      if (ground_only && (static_cast<uint8_t>(buf[r + class_at]) & class_mask) != 2) {
        ++out.not_ground;
        continue;
      }
      const Eigen::Vector3d p(get<int32_t>(buf, r) * scale[0] + offset[0], get<int32_t>(buf, r + 4) * scale[1] + offset[1],
                              get<int32_t>(buf, r + 8) * scale[2] + offset[2]);
      if (!have_origin) {  // float32 has 1 mm steps up to 16 km: large coordinates get a local origin
        for (int a = 0; a < 2; ++a)
          if (std::abs(p[a]) > kLargeCoordinate) out.origin[a] = 1000.0 * std::floor(p[a] / 1000.0);
        have_origin = true;
      }
      out.points.emplace_back((p - out.origin).cast<float>());
    }
    done += n;
  }
  if (out.points.empty())
    throw InputError(path, "the map is empty: none of the " + std::to_string(count) +
                               " points is classified ground (class 2); upload without ground_only");
  return out;
}

}  // namespace muons
