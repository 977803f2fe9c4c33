// Fuzz target: the wire protocol's decoders (runtime::protocol::Decode for the sensor reading
// and the command, docs/protocol.md). Each input is decoded as it is and, so that the fuzzer
// reaches the fields behind the CRC, once more with its CRC made right. A datagram is accepted
// only with the right size, magic, version, type and CRC; an accepted one re-encodes to the same
// bytes except the reserved ones and unused flag bits, and that encoding decodes to the same
// fields (doubles bit for bit).

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "brachio/runtime/protocol.h"
#include "fuzz_util.h"

namespace {

using namespace brachio::runtime;
namespace fz = brachio::fuzz;

std::uint64_t Bits(double d) {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, sizeof v);
  return v;
}

std::uint32_t Le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

bool Same(const SensorReading& a, const SensorReading& b) {
  return a.sequence == b.sequence && Bits(a.robot_time) == Bits(b.robot_time) && Bits(a.gyro_rate) == Bits(b.gyro_rate) &&
         a.elbow_counts == b.elbow_counts && a.gripper_closed[0] == b.gripper_closed[0] &&
         a.gripper_closed[1] == b.gripper_closed[1] && a.echoed_command == b.echoed_command && a.status == b.status;
}

bool Same(const Command& a, const Command& b) {
  return a.sequence == b.sequence && a.echoed_sensor == b.echoed_sensor && Bits(a.voltage) == Bits(b.voltage) &&
         a.gripper_open[0] == b.gripper_open[0] && a.gripper_open[1] == b.gripper_open[1] && a.enable == b.enable;
}

// Whether an accepted datagram of `size` bytes passed every check the protocol names.
void RequireHeader(const std::uint8_t* d, std::size_t size, std::size_t expected, std::uint16_t type) {
  fz::Require(size == expected, "accepted datagram has the packet's size");
  fz::Require(Le32(d) == protocol::kMagic, "accepted datagram has the magic");
  fz::Require((d[4] | d[5] << 8) == protocol::kVersion, "accepted datagram has the version");
  fz::Require((d[6] | d[7] << 8) == type, "accepted datagram has the type");
  fz::Require(Le32(d + size - 4) == protocol::Crc32(d, size - 4), "accepted datagram has a right CRC");
}

void Sensor(const std::uint8_t* d, std::size_t size) {
  SensorReading r;
  if (protocol::Decode(d, size, r) != protocol::DecodeStatus::kOk) return;
  RequireHeader(d, size, protocol::kSensorSize, protocol::kSensorType);
  protocol::SensorPacket packet;
  protocol::Encode(r, packet);
  for (std::size_t i = 0; i < packet.size(); ++i) {
    const bool reserved = (i >= 32 && i < 40) || (i >= 41 && i < 44) || i >= 52;  // gripper counts, reserved, CRC
    if (i == 40) {
      fz::Require(packet[i] == (d[i] & 3), "sensor switches re-encode");
    } else if (!reserved) {
      fz::Require(packet[i] == d[i], "sensor reading re-encodes to the same bytes");
    }
  }
  SensorReading again;
  fz::Require(protocol::Decode(packet.data(), packet.size(), again) == protocol::DecodeStatus::kOk,
              "Encode(Decode(x)) decodes");
  fz::Require(Same(again, r), "Decode(Encode(Decode(x))) == Decode(x) for a sensor reading");
}

void CommandPacket(const std::uint8_t* d, std::size_t size) {
  Command c;
  if (protocol::Decode(d, size, c) != protocol::DecodeStatus::kOk) return;
  RequireHeader(d, size, protocol::kCommandSize, protocol::kCommandType);
  protocol::CommandPacket packet;
  protocol::Encode(c, packet);
  for (std::size_t i = 0; i < packet.size(); ++i) {
    if (i == 24) {
      fz::Require(packet[i] == (d[i] & 3), "command grippers re-encode");
    } else if (i == 25) {
      fz::Require(packet[i] == (d[i] != 0 ? 1 : 0), "command enable re-encodes");
    } else if (i < 26) {
      fz::Require(packet[i] == d[i], "command re-encodes to the same bytes");
    }
  }
  Command again;
  fz::Require(protocol::Decode(packet.data(), packet.size(), again) == protocol::DecodeStatus::kOk,
              "Encode(Decode(x)) decodes");
  fz::Require(Same(again, c), "Decode(Encode(Decode(x))) == Decode(x) for a command");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Sensor(data, size);
  CommandPacket(data, size);
  if (size >= 4) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::uint32_t crc = protocol::Crc32(fixed.data(), size - 4);
    for (int i = 0; i < 4; ++i) fixed[size - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    Sensor(fixed.data(), size);
    CommandPacket(fixed.data(), size);
  }
  return 0;
}
