#include "brachio/runtime/protocol.h"

#include <zlib.h>

#include <cstring>

namespace brachio::runtime::protocol {
namespace {

void Put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void Put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void Put64(std::uint8_t* p, double d) noexcept {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, sizeof v);
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t Get32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
std::uint16_t Get16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
double Get64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  double d = 0.0;
  std::memcpy(&d, &v, sizeof d);
  return d;
}

void Header(std::uint8_t* p, std::uint16_t type) noexcept {
  Put32(p, kMagic);
  Put16(p + 4, kVersion);
  Put16(p + 6, type);
}

DecodeStatus Check(const std::uint8_t* data, std::size_t size, std::size_t expected, std::uint16_t type) noexcept {
  if (size != expected) return DecodeStatus::kWrongSize;
  if (Get32(data) != kMagic) return DecodeStatus::kWrongMagic;
  if (Get16(data + 4) != kVersion) return DecodeStatus::kWrongVersion;
  if (Get16(data + 6) != type) return DecodeStatus::kWrongType;
  if (Get32(data + expected - 4) != Crc32(data, expected - 4)) return DecodeStatus::kBadCrc;
  return DecodeStatus::kOk;
}

}  // namespace

// zlib's CRC-32 is this one (IEEE 802.3); crc32_z takes the length as a size_t.
std::uint32_t Crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return static_cast<std::uint32_t>(crc32_z(0UL, data, size));
}

void Encode(const SensorReading& r, SensorPacket& packet) noexcept {
  std::uint8_t* p = packet.data();
  packet.fill(0);
  Header(p, kSensorType);
  Put32(p + 8, r.sequence);
  Put64(p + 12, r.robot_time);
  Put64(p + 20, r.gyro_rate);
  Put32(p + 28, static_cast<std::uint32_t>(r.elbow_counts));
  // p + 32, p + 36: gripper encoder counts (not modelled: 0)
  p[40] = static_cast<std::uint8_t>((r.gripper_closed[0] ? 1 : 0) | (r.gripper_closed[1] ? 2 : 0));
  Put32(p + 44, r.echoed_command);
  Put32(p + 48, r.status);
  Put32(p + 52, Crc32(p, 52));
}

void Encode(const Command& c, CommandPacket& packet) noexcept {
  std::uint8_t* p = packet.data();
  packet.fill(0);
  Header(p, kCommandType);
  Put32(p + 8, c.sequence);
  Put32(p + 12, c.echoed_sensor);
  Put64(p + 16, c.voltage);
  p[24] = static_cast<std::uint8_t>((c.gripper_open[0] ? 1 : 0) | (c.gripper_open[1] ? 2 : 0));
  p[25] = c.enable ? 1 : 0;
  Put32(p + 28, Crc32(p, 28));
}

DecodeStatus Decode(const std::uint8_t* d, std::size_t size, SensorReading& r) noexcept {
  const DecodeStatus s = Check(d, size, kSensorSize, kSensorType);
  if (s != DecodeStatus::kOk) return s;
  r.sequence = Get32(d + 8);
  r.robot_time = Get64(d + 12);
  r.gyro_rate = Get64(d + 20);
  r.elbow_counts = static_cast<std::int32_t>(Get32(d + 28));
  r.gripper_closed[0] = (d[40] & 1) != 0;
  r.gripper_closed[1] = (d[40] & 2) != 0;
  r.echoed_command = Get32(d + 44);
  r.status = Get32(d + 48);
  return DecodeStatus::kOk;
}

DecodeStatus Decode(const std::uint8_t* d, std::size_t size, Command& c) noexcept {
  const DecodeStatus s = Check(d, size, kCommandSize, kCommandType);
  if (s != DecodeStatus::kOk) return s;
  c.sequence = Get32(d + 8);
  c.echoed_sensor = Get32(d + 12);
  c.voltage = Get64(d + 16);
  c.gripper_open[0] = (d[24] & 1) != 0;
  c.gripper_open[1] = (d[24] & 2) != 0;
  c.enable = d[25] != 0;
  return DecodeStatus::kOk;
}

}  // namespace brachio::runtime::protocol
