#pragma once
/// @file The hardware link: a RobotInterface over UDP (docs/protocol.md).
///
/// Each tick sends a command datagram to the configured peer, takes the newest reading that has
/// arrived since the last tick, and, when none has, waits for one up to the reply timeout and no
/// longer (in real time a fraction of the control period, so that a tick keeps its deadline).
/// Datagrams from any other address, of the wrong size, magic, version or type, or with a bad
/// CRC are rejected and counted; readings whose sequence number is not newer than the last
/// accepted one (duplicates, reordered or stale packets) are dropped and counted. Readings that
/// never arrived are counted from the gaps in the sequence numbers: `lost` is exact, whatever the
/// ticks' phase. A tick with no fresh reading returns false (the supervisor predicts and its
/// watchdog decides what that means). Exchange() is noexcept and allocation-free.
///
/// The header carries no system socket types: an address is a UdpAddress of plain integers,
/// turned into a sockaddr_in only where the socket calls are made.

#include <cstdint>
#include <string>

#include "brachio/runtime/robot_interface.h"

namespace brachio::runtime {

/// An IPv4 UDP endpoint, in host byte order.
struct UdpAddress {
  std::uint32_t host = 0;  ///< IPv4 address, host byte order (127.0.0.1 is 0x7f000001)
  std::uint16_t port = 0;  ///< UDP port, 1 to 65535
};

/// Parses "udp://HOST:PORT" (HOST an IPv4 address or "localhost"). Throws InputError naming
/// `flag` otherwise.
UdpAddress ParseUdpAddress(const std::string& url, const std::string& flag);

struct UdpLinkStatistics {
  long sent = 0;
  long received = 0;     ///< valid readings newer than all before them (the taken and the superseded)
  long lost = 0;         ///< readings that never arrived valid: gaps in the sequence numbers received
  long superseded = 0;   ///< valid readings a newer one replaced within the same tick
  long stale_ticks = 0;  ///< ticks without a fresh reading (the estimate was predicted)
  long rejected = 0;     ///< wrong peer, size, magic, version, type or CRC
  long out_of_order = 0; ///< duplicates and readings not newer than the last
  std::uint32_t first_sequence = 0;  ///< of the first valid reading
  std::uint32_t last_sequence = 0;   ///< of the newest
};

class UdpRobot final : public RobotInterface {
 public:
  /// Opens a socket for the peer at `url`; throws InputError if it cannot.
  UdpRobot(const std::string& url, double reply_timeout);
  ~UdpRobot() override;
  UdpRobot(const UdpRobot&) = delete;
  UdpRobot& operator=(const UdpRobot&) = delete;

  bool Exchange(const Command& command, SensorReading& reading) noexcept override;
  long ReadingsLost() const noexcept override { return stats_.lost; }
  const UdpLinkStatistics& statistics() const noexcept { return stats_; }

 private:
  // Takes every datagram waiting, without blocking; true when a fresh reading was among them
  // (the newest is left in `newest`).
  bool Receive(SensorReading& newest) noexcept;

  UdpLinkStatistics stats_;
  int socket_ = -1;
  UdpAddress peer_;
  double timeout_ = 0.02;
  bool have_sequence_ = false;
};

}  // namespace brachio::runtime
