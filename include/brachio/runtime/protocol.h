#pragma once
/// @file The wire protocol between the runtime controller and the robot (docs/protocol.md).
///
/// Fixed-size little-endian UDP datagrams with a magic, a version, a type and a CRC32
/// (IEEE 802.3, the zlib polynomial) over everything before it. Encoding and decoding are
/// noexcept and allocation-free.

#include <array>
#include <cstddef>
#include <cstdint>

#include "brachio/runtime/robot_interface.h"

namespace brachio::runtime::protocol {

inline constexpr std::uint32_t kMagic = 0x48435242;  // bytes "BRCH"
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::uint16_t kSensorType = 1;
inline constexpr std::uint16_t kCommandType = 2;
inline constexpr std::size_t kSensorSize = 56;
inline constexpr std::size_t kCommandSize = 32;
/// The reading's status bits (0: healthy).
inline constexpr std::uint32_t kStatusFallen = 1u << 0;    ///< the robot has fallen / cannot be integrated
inline constexpr std::uint32_t kStatusStopping = 1u << 1;  ///< the robot was stopped (its drive is disabled)

using SensorPacket = std::array<std::uint8_t, kSensorSize>;
using CommandPacket = std::array<std::uint8_t, kCommandSize>;

/// CRC32 (reflected, polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF): zlib's crc32.
std::uint32_t Crc32(const std::uint8_t* data, std::size_t size) noexcept;

void Encode(const SensorReading& reading, SensorPacket& packet) noexcept;
void Encode(const Command& command, CommandPacket& packet) noexcept;

/// Why a datagram was rejected.
enum class DecodeStatus { kOk, kWrongSize, kWrongMagic, kWrongVersion, kWrongType, kBadCrc };

DecodeStatus Decode(const std::uint8_t* data, std::size_t size, SensorReading& reading) noexcept;
DecodeStatus Decode(const std::uint8_t* data, std::size_t size, Command& command) noexcept;

}  // namespace brachio::runtime::protocol
