#pragma once
/// @file The hardware link: a RobotInterface over UDP (docs/protocol.md).
///
/// Each tick sends a command datagram to the configured peer and waits up to the reply
/// timeout for a sensor datagram. Datagrams from any other address, of the wrong size, magic,
/// version or type, or with a bad CRC are rejected and counted; readings whose sequence number
/// is not newer than the last accepted one (duplicates, reordered or stale packets) are
/// dropped and counted. A tick with no fresh reading returns false (the supervisor's watchdog
/// decides what that means). Exchange() is noexcept and allocation-free.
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
  long received = 0;     ///< accepted readings
  long lost = 0;         ///< ticks without a fresh reading
  long rejected = 0;     ///< wrong peer, size, magic, version, type or CRC
  long out_of_order = 0; ///< duplicates and readings not newer than the last
};

class UdpRobot final : public RobotInterface {
 public:
  /// Opens a socket for the peer at `url`; throws InputError if it cannot.
  UdpRobot(const std::string& url, double reply_timeout);
  ~UdpRobot() override;
  UdpRobot(const UdpRobot&) = delete;
  UdpRobot& operator=(const UdpRobot&) = delete;

  bool Exchange(const Command& command, SensorReading& reading) noexcept override;
  const UdpLinkStatistics& statistics() const noexcept { return stats_; }

 private:
  int socket_ = -1;
  UdpAddress peer_;
  double timeout_ = 0.02;
  std::uint32_t last_sequence_ = 0;
  bool have_sequence_ = false;
  UdpLinkStatistics stats_;
};

}  // namespace brachio::runtime
