#include "brachio/runtime/udp_link.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "brachio/common/error.h"
#include "brachio/runtime/protocol.h"

namespace brachio::runtime {

namespace {
sockaddr_in SocketAddress(const UdpAddress& address) noexcept {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(address.host);
  a.sin_port = htons(address.port);
  return a;
}
}  // namespace

UdpAddress ParseUdpAddress(const std::string& url, const std::string& flag) {
  const std::string prefix = "udp://";
  const std::string expected = "udp://HOST:PORT with an IPv4 HOST (or localhost) and a PORT from 1 to 65535";
  if (url.rfind(prefix, 0) != 0) throw InputError(flag, "", fmt::format("'{}': expected {}", url, expected));
  const std::string rest = url.substr(prefix.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos) throw InputError(flag, "", fmt::format("'{}': expected {}", url, expected));
  std::string host = rest.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  const std::string port_text = rest.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  in_addr host_address{};
  if (port_text.empty() || *end != '\0' || port < 1 || port > 65535 ||
      inet_pton(AF_INET, host.c_str(), &host_address) != 1) {
    throw InputError(flag, "", fmt::format("'{}': expected {}", url, expected));
  }
  UdpAddress address;
  address.host = ntohl(host_address.s_addr);
  address.port = static_cast<std::uint16_t>(port);
  return address;
}

UdpRobot::UdpRobot(const std::string& url, double reply_timeout) : peer_(ParseUdpAddress(url, "robot address")), timeout_(reply_timeout) {
  socket_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (socket_ < 0) throw InputError(url, "", std::string("cannot open a UDP socket: ") + std::strerror(errno));
}

UdpRobot::~UdpRobot() {
  if (socket_ >= 0) ::close(socket_);
}

namespace {
double Now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

bool UdpRobot::Receive(SensorReading& newest) noexcept {
  std::uint8_t buffer[512];
  const sockaddr_in peer = SocketAddress(peer_);
  bool got = false;
  for (;;) {
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n =
        ::recvfrom(socket_, buffer, sizeof buffer, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return got;  // nothing more waiting (EAGAIN) or a socket error
    }
    if (from.sin_addr.s_addr != peer.sin_addr.s_addr || from.sin_port != peer.sin_port) {
      ++stats_.rejected;  // only the configured peer speaks for the robot
      continue;
    }
    SensorReading candidate;
    if (protocol::Decode(buffer, static_cast<std::size_t>(n), candidate) != protocol::DecodeStatus::kOk) {
      ++stats_.rejected;
      continue;
    }
    if (have_sequence_ && static_cast<std::int32_t>(candidate.sequence - stats_.last_sequence) <= 0) {
      ++stats_.out_of_order;  // a duplicate, or older than one already taken
      continue;
    }
    if (!have_sequence_) stats_.first_sequence = candidate.sequence;
    if (got) ++stats_.superseded;  // a newer one arrived in the same tick
    have_sequence_ = true;
    stats_.last_sequence = candidate.sequence;
    newest = candidate;
    got = true;
    ++stats_.received;
    // Sequence numbers between the first and the newest that never arrived valid: lost.
    stats_.lost = static_cast<long>(static_cast<std::uint32_t>(stats_.last_sequence - stats_.first_sequence)) + 1 - stats_.received;
  }
}

bool UdpRobot::Exchange(const Command& command, SensorReading& reading) noexcept {
  protocol::CommandPacket out;
  protocol::Encode(command, out);
  const sockaddr_in peer = SocketAddress(peer_);
  if (::sendto(socket_, out.data(), out.size(), 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) ==
      static_cast<ssize_t>(out.size())) {
    ++stats_.sent;
  }
  // Whatever has arrived since the last tick, the newest kept; if nothing has, wait for a
  // reading until the reply timeout, never longer.
  const double deadline = Now() + timeout_;
  for (;;) {
    if (Receive(reading)) return true;
    const double remaining = deadline - Now();
    if (remaining <= 0.0) break;
    pollfd p{socket_, POLLIN, 0};
    timespec wait{};
    wait.tv_sec = static_cast<time_t>(remaining);
    wait.tv_nsec = static_cast<long>((remaining - static_cast<double>(wait.tv_sec)) * 1e9);
    if (::ppoll(&p, 1, &wait, nullptr) < 0 && errno != EINTR) break;
  }
  ++stats_.stale_ticks;
  return false;
}

}  // namespace brachio::runtime
