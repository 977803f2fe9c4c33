// The wire protocol (docs/protocol.md, runtime/protocol.h): CRC32, encoding and decoding of the
// sensor reading (56 bytes) and the command (32 bytes).
//
// Expected values come from outside the code under test: the CRC check value is the published
// one for CRC-32/ISO-HDLC (IEEE 802.3, zlib), the byte layout is the table of docs/protocol.md,
// and the IEEE 754 bit patterns of the doubles are written out by hand.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "brachio/runtime/protocol.h"
#include "brachio/runtime/robot_interface.h"

namespace {

namespace rt = brachio::runtime;
namespace pr = brachio::runtime::protocol;
using pr::DecodeStatus;

std::uint32_t Crc(const std::string& s) {
  return pr::Crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

std::uint32_t Le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

std::uint64_t Bits(double d) {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, sizeof v);
  return v;
}

// Exact equality, doubles compared bit for bit (so -0.0 and 0.0 differ).
void ExpectSame(const rt::SensorReading& a, const rt::SensorReading& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(Bits(a.robot_time), Bits(b.robot_time)) << a.robot_time << " vs " << b.robot_time;
  EXPECT_EQ(Bits(a.gyro_rate), Bits(b.gyro_rate)) << a.gyro_rate << " vs " << b.gyro_rate;
  EXPECT_EQ(a.elbow_counts, b.elbow_counts);
  EXPECT_EQ(a.gripper_closed[0], b.gripper_closed[0]);
  EXPECT_EQ(a.gripper_closed[1], b.gripper_closed[1]);
  EXPECT_EQ(a.echoed_command, b.echoed_command);
  EXPECT_EQ(a.status, b.status);
}

void ExpectSame(const rt::Command& a, const rt::Command& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.echoed_sensor, b.echoed_sensor);
  EXPECT_EQ(Bits(a.voltage), Bits(b.voltage)) << a.voltage << " vs " << b.voltage;
  EXPECT_EQ(a.gripper_open[0], b.gripper_open[0]);
  EXPECT_EQ(a.gripper_open[1], b.gripper_open[1]);
  EXPECT_EQ(a.enable, b.enable);
}

rt::SensorReading SampleReading() {
  rt::SensorReading r;
  r.sequence = 0x01020304u;
  r.robot_time = 1.0;  // 0x3FF0000000000000
  r.gyro_rate = -0.123456789012345678;
  r.elbow_counts = -5903;
  r.gripper_closed[0] = true;
  r.gripper_closed[1] = false;
  r.echoed_command = 0xA1B2C3D4u;
  r.status = 1;
  return r;
}

rt::Command SampleCommand() {
  rt::Command c;
  c.sequence = 0x01020304u;
  c.echoed_sensor = 0xCAFEF00Du;
  c.voltage = -2.5;  // 0xC004000000000000
  c.gripper_open[0] = false;
  c.gripper_open[1] = true;
  c.enable = true;
  return c;
}

// --- CRC32 -------------------------------------------------------------------------------

TEST(Crc32, PublishedCheckValue) {
  EXPECT_EQ(Crc("123456789"), 0xCBF43926u);  // CRC-32/ISO-HDLC check value
}

TEST(Crc32, OtherKnownValues) {
  EXPECT_EQ(Crc(""), 0x00000000u);
  EXPECT_EQ(Crc("a"), 0xE8B7BE43u);
  EXPECT_EQ(Crc("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
}

// --- Round trips -------------------------------------------------------------------------

TEST(ProtocolRoundTrip, SensorReadingIsExact) {
  std::vector<rt::SensorReading> cases;
  cases.push_back(SampleReading());
  rt::SensorReading zero;  // all defaults
  cases.push_back(zero);
  for (int flags = 0; flags < 4; ++flags) {
    rt::SensorReading r = SampleReading();
    r.gripper_closed[0] = (flags & 1) != 0;
    r.gripper_closed[1] = (flags & 2) != 0;
    cases.push_back(r);
  }
  rt::SensorReading extremes;
  extremes.sequence = 0xFFFFFFFFu;
  extremes.robot_time = std::numeric_limits<double>::max();
  extremes.gyro_rate = -std::numeric_limits<double>::denorm_min();
  extremes.elbow_counts = std::numeric_limits<std::int32_t>::min();
  extremes.gripper_closed[0] = extremes.gripper_closed[1] = true;
  extremes.echoed_command = 0xFFFFFFFFu;
  extremes.status = 0xFFFFFFFFu;  // every fault bit
  cases.push_back(extremes);
  rt::SensorReading others;
  others.sequence = 0x80000000u;
  others.robot_time = -0.0;
  others.gyro_rate = std::numeric_limits<double>::lowest();
  others.elbow_counts = std::numeric_limits<std::int32_t>::max();
  others.status = 0x80000001u;
  cases.push_back(others);
  rt::SensorReading small_negative;
  small_negative.elbow_counts = -1;
  small_negative.gyro_rate = 3.141592653589793;
  small_negative.robot_time = 1e-300;
  cases.push_back(small_negative);

  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    pr::SensorPacket packet;
    pr::Encode(cases[i], packet);
    rt::SensorReading back;
    back.sequence = 777;  // garbage to be overwritten
    back.status = 777;
    ASSERT_EQ(pr::Decode(packet.data(), packet.size(), back), DecodeStatus::kOk);
    ExpectSame(back, cases[i]);
  }
}

TEST(ProtocolRoundTrip, CommandIsExact) {
  std::vector<rt::Command> cases;
  cases.push_back(SampleCommand());
  cases.push_back(rt::Command{});
  for (int flags = 0; flags < 8; ++flags) {  // both gripper bits and enable
    rt::Command c = SampleCommand();
    c.gripper_open[0] = (flags & 1) != 0;
    c.gripper_open[1] = (flags & 2) != 0;
    c.enable = (flags & 4) != 0;
    cases.push_back(c);
  }
  rt::Command extremes;
  extremes.sequence = 0xFFFFFFFFu;
  extremes.echoed_sensor = 0xFFFFFFFFu;
  extremes.voltage = -10.0;
  extremes.gripper_open[0] = extremes.gripper_open[1] = true;
  extremes.enable = true;
  cases.push_back(extremes);
  rt::Command odd;
  odd.voltage = 9.999999999999998;
  odd.sequence = 0x80000000u;
  cases.push_back(odd);
  rt::Command negative_zero;
  negative_zero.voltage = -0.0;
  cases.push_back(negative_zero);

  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    pr::CommandPacket packet;
    pr::Encode(cases[i], packet);
    rt::Command back;
    back.sequence = 777;
    back.enable = !cases[i].enable;
    ASSERT_EQ(pr::Decode(packet.data(), packet.size(), back), DecodeStatus::kOk);
    ExpectSame(back, cases[i]);
  }
}

// --- Layout: fixed sizes, little-endian, the offsets of docs/protocol.md ------------------

TEST(ProtocolLayout, SizesAreFixed) {
  EXPECT_EQ(pr::kSensorSize, 56u);
  EXPECT_EQ(pr::kCommandSize, 32u);
  EXPECT_EQ(sizeof(pr::SensorPacket), 56u);
  EXPECT_EQ(sizeof(pr::CommandPacket), 32u);
}

TEST(ProtocolLayout, SensorReadingIsLittleEndian) {
  pr::SensorPacket p;
  p.fill(0xEE);  // Encode must overwrite everything, reserved bytes included
  pr::Encode(SampleReading(), p);
  // Magic: the bytes "BRCH".
  EXPECT_EQ(p[0], 'B');
  EXPECT_EQ(p[1], 'R');
  EXPECT_EQ(p[2], 'C');
  EXPECT_EQ(p[3], 'H');
  // Version 1, type 1, as u16 LE.
  EXPECT_EQ(p[4], 1);
  EXPECT_EQ(p[5], 0);
  EXPECT_EQ(p[6], 1);
  EXPECT_EQ(p[7], 0);
  // Sequence 0x01020304 at 8: least significant byte first.
  EXPECT_EQ(p[8], 0x04);
  EXPECT_EQ(p[9], 0x03);
  EXPECT_EQ(p[10], 0x02);
  EXPECT_EQ(p[11], 0x01);
  // robot_time 1.0 = 0x3FF0000000000000 at 12.
  for (int i = 12; i < 18; ++i) EXPECT_EQ(p[i], 0) << i;
  EXPECT_EQ(p[18], 0xF0);
  EXPECT_EQ(p[19], 0x3F);
  // gyro_rate at 20 (bit pattern of the double, LE).
  const std::uint64_t g = Bits(SampleReading().gyro_rate);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(p[20 + i], static_cast<std::uint8_t>(g >> (8 * i))) << i;
  // elbow_counts -5903 = 0xFFFFE8F1 as i32 LE at 28.
  EXPECT_EQ(p[28], 0xF1);
  EXPECT_EQ(p[29], 0xE8);
  EXPECT_EQ(p[30], 0xFF);
  EXPECT_EQ(p[31], 0xFF);
  // Gripper encoders (not modelled) and reserved bytes are 0.
  for (int i = 32; i < 40; ++i) EXPECT_EQ(p[i], 0) << i;
  EXPECT_EQ(p[40], 0x01);  // gripper A closed, B open
  for (int i = 41; i < 44; ++i) EXPECT_EQ(p[i], 0) << i;
  // echoed_command 0xA1B2C3D4 at 44, status 1 at 48.
  EXPECT_EQ(p[44], 0xD4);
  EXPECT_EQ(p[45], 0xC3);
  EXPECT_EQ(p[46], 0xB2);
  EXPECT_EQ(p[47], 0xA1);
  EXPECT_EQ(p[48], 0x01);
  EXPECT_EQ(p[49], 0);
  EXPECT_EQ(p[50], 0);
  EXPECT_EQ(p[51], 0);
  // CRC32 over bytes 0-51, LE at 52.
  EXPECT_EQ(Le32(p.data() + 52), pr::Crc32(p.data(), 52));
  EXPECT_EQ(Le32(p.data()), pr::kMagic);
}

TEST(ProtocolLayout, CommandIsLittleEndian) {
  pr::CommandPacket p;
  p.fill(0xEE);
  pr::Encode(SampleCommand(), p);
  EXPECT_EQ(p[0], 'B');
  EXPECT_EQ(p[1], 'R');
  EXPECT_EQ(p[2], 'C');
  EXPECT_EQ(p[3], 'H');
  EXPECT_EQ(p[4], 1);
  EXPECT_EQ(p[5], 0);
  EXPECT_EQ(p[6], 2);  // type 2 = command
  EXPECT_EQ(p[7], 0);
  EXPECT_EQ(p[8], 0x04);
  EXPECT_EQ(p[9], 0x03);
  EXPECT_EQ(p[10], 0x02);
  EXPECT_EQ(p[11], 0x01);
  // echoed_sensor 0xCAFEF00D at 12.
  EXPECT_EQ(p[12], 0x0D);
  EXPECT_EQ(p[13], 0xF0);
  EXPECT_EQ(p[14], 0xFE);
  EXPECT_EQ(p[15], 0xCA);
  // voltage -2.5 = 0xC004000000000000 at 16.
  for (int i = 16; i < 22; ++i) EXPECT_EQ(p[i], 0) << i;
  EXPECT_EQ(p[22], 0x04);
  EXPECT_EQ(p[23], 0xC0);
  EXPECT_EQ(p[24], 0x02);  // open gripper B only
  EXPECT_EQ(p[25], 0x01);  // enabled
  EXPECT_EQ(p[26], 0);
  EXPECT_EQ(p[27], 0);
  EXPECT_EQ(Le32(p.data() + 28), pr::Crc32(p.data(), 28));
}

// A packet built by hand from the documented layout (not by Encode) decodes to its fields.
TEST(ProtocolLayout, HandBuiltSensorPacketDecodes) {
  std::uint8_t p[56] = {};
  const std::uint8_t head[] = {'B', 'R', 'C', 'H', 1, 0, 1, 0, 0x2A, 0, 0, 0};
  std::memcpy(p, head, sizeof head);
  // robot_time 2.0 = 0x4000000000000000; gyro_rate -1.0 = 0xBFF0000000000000.
  p[19] = 0x40;
  p[26] = 0xF0;
  p[27] = 0xBF;
  p[28] = 0xFE;  // elbow_counts -2 = 0xFFFFFFFE
  p[29] = 0xFF;
  p[30] = 0xFF;
  p[31] = 0xFF;
  p[40] = 0x03;  // both grippers closed
  p[44] = 0x07;  // echoed_command 7
  p[50] = 0x01;  // status 0x00010000
  const std::uint32_t crc = pr::Crc32(p, 52);
  for (int i = 0; i < 4; ++i) p[52 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  rt::SensorReading r;
  ASSERT_EQ(pr::Decode(p, sizeof p, r), DecodeStatus::kOk);
  EXPECT_EQ(r.sequence, 42u);
  EXPECT_EQ(r.robot_time, 2.0);
  EXPECT_EQ(r.gyro_rate, -1.0);
  EXPECT_EQ(r.elbow_counts, -2);
  EXPECT_TRUE(r.gripper_closed[0]);
  EXPECT_TRUE(r.gripper_closed[1]);
  EXPECT_EQ(r.echoed_command, 7u);
  EXPECT_EQ(r.status, 0x00010000u);
}

// --- Rejection -------------------------------------------------------------------------

// Every single-byte corruption (each byte, each of its 255 other values) of a valid packet is
// rejected: CRC32 detects every burst error of up to 32 bits.
TEST(ProtocolRejects, EverySingleByteCorruptionOfASensorPacket) {
  pr::SensorPacket good;
  pr::Encode(SampleReading(), good);
  long accepted = 0, tried = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (int delta = 1; delta < 256; ++delta) {
      pr::SensorPacket bad = good;
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ delta);
      rt::SensorReading r;
      ++tried;
      if (pr::Decode(bad.data(), bad.size(), r) == DecodeStatus::kOk) {
        ++accepted;
        ADD_FAILURE() << "accepted with byte " << i << " ^ " << delta;
      }
    }
  }
  EXPECT_EQ(tried, 56 * 255);
  EXPECT_EQ(accepted, 0);
}

TEST(ProtocolRejects, EverySingleByteCorruptionOfACommandPacket) {
  pr::CommandPacket good;
  pr::Encode(SampleCommand(), good);
  long accepted = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (int delta = 1; delta < 256; ++delta) {
      pr::CommandPacket bad = good;
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ delta);
      rt::Command c;
      if (pr::Decode(bad.data(), bad.size(), c) == DecodeStatus::kOk) {
        ++accepted;
        ADD_FAILURE() << "accepted with byte " << i << " ^ " << delta;
      }
    }
  }
  EXPECT_EQ(accepted, 0);
}

// A corruption in the payload (not the header) is reported as a bad CRC specifically.
TEST(ProtocolRejects, PayloadCorruptionIsBadCrc) {
  pr::SensorPacket s;
  pr::Encode(SampleReading(), s);
  for (std::size_t i = 8; i < s.size(); ++i) {
    pr::SensorPacket bad = s;
    bad[i] ^= 0x01;
    rt::SensorReading r;
    EXPECT_EQ(pr::Decode(bad.data(), bad.size(), r), DecodeStatus::kBadCrc) << i;
  }
  pr::CommandPacket c;
  pr::Encode(SampleCommand(), c);
  for (std::size_t i = 8; i < c.size(); ++i) {
    pr::CommandPacket bad = c;
    bad[i] ^= 0x80;
    rt::Command out;
    EXPECT_EQ(pr::Decode(bad.data(), bad.size(), out), DecodeStatus::kBadCrc) << i;
  }
}

// Rewrites the CRC so that only the intended defect remains.
template <std::size_t N>
void Reseal(std::array<std::uint8_t, N>& p) {
  const std::uint32_t crc = pr::Crc32(p.data(), N - 4);
  for (int i = 0; i < 4; ++i) p[N - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

TEST(ProtocolRejects, WrongSize) {
  pr::SensorPacket s;
  pr::Encode(SampleReading(), s);
  std::uint8_t big[64] = {};
  std::memcpy(big, s.data(), s.size());
  rt::SensorReading r;
  for (std::size_t n : {0u, 1u, 8u, 32u, 55u}) EXPECT_EQ(pr::Decode(s.data(), n, r), DecodeStatus::kWrongSize) << n;
  EXPECT_EQ(pr::Decode(big, 57, r), DecodeStatus::kWrongSize);
  EXPECT_EQ(pr::Decode(big, 64, r), DecodeStatus::kWrongSize);

  pr::CommandPacket c;
  pr::Encode(SampleCommand(), c);
  rt::Command out;
  for (std::size_t n : {0u, 4u, 31u}) EXPECT_EQ(pr::Decode(c.data(), n, out), DecodeStatus::kWrongSize) << n;
  std::uint8_t cbig[40] = {};
  std::memcpy(cbig, c.data(), c.size());
  EXPECT_EQ(pr::Decode(cbig, 33, out), DecodeStatus::kWrongSize);
  // A sensor reading is not a command and vice versa (sizes differ).
  EXPECT_EQ(pr::Decode(s.data(), s.size(), out), DecodeStatus::kWrongSize);
  EXPECT_EQ(pr::Decode(c.data(), c.size(), r), DecodeStatus::kWrongSize);
}

TEST(ProtocolRejects, WrongMagicVersionTypeEvenWithAValidCrc) {
  rt::SensorReading r;
  {
    pr::SensorPacket p;
    pr::Encode(SampleReading(), p);
    p[3] = 'X';
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), r), DecodeStatus::kWrongMagic);
  }
  {
    pr::SensorPacket p;
    pr::Encode(SampleReading(), p);
    std::swap(p[0], p[3]);  // big-endian magic
    std::swap(p[1], p[2]);
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), r), DecodeStatus::kWrongMagic);
  }
  {
    pr::SensorPacket p;
    pr::Encode(SampleReading(), p);
    p[4] = 2;  // version 2
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), r), DecodeStatus::kWrongVersion);
    p[4] = 0;
    p[5] = 1;  // version 256 (big-endian 1)
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), r), DecodeStatus::kWrongVersion);
  }
  {
    pr::SensorPacket p;
    pr::Encode(SampleReading(), p);
    p[6] = 2;  // command type on a sensor-sized packet
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), r), DecodeStatus::kWrongType);
  }
  rt::Command c;
  {
    pr::CommandPacket p;
    pr::Encode(SampleCommand(), p);
    p[0] = 'b';
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), c), DecodeStatus::kWrongMagic);
  }
  {
    pr::CommandPacket p;
    pr::Encode(SampleCommand(), p);
    p[4] = 0;  // version 0
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), c), DecodeStatus::kWrongVersion);
  }
  {
    pr::CommandPacket p;
    pr::Encode(SampleCommand(), p);
    p[6] = 1;  // sensor type on a command-sized packet
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), c), DecodeStatus::kWrongType);
    p[6] = 3;
    Reseal(p);
    EXPECT_EQ(pr::Decode(p.data(), p.size(), c), DecodeStatus::kWrongType);
  }
}

// A rejected datagram leaves the output untouched (the caller's last good reading survives).
TEST(ProtocolRejects, RejectionLeavesTheOutputAlone) {
  pr::SensorPacket p;
  pr::Encode(SampleReading(), p);
  p[20] ^= 0x10;
  rt::SensorReading r;
  r.sequence = 99;
  r.gyro_rate = 0.25;
  r.elbow_counts = 12;
  EXPECT_NE(pr::Decode(p.data(), p.size(), r), DecodeStatus::kOk);
  EXPECT_EQ(r.sequence, 99u);
  EXPECT_EQ(r.gyro_rate, 0.25);
  EXPECT_EQ(r.elbow_counts, 12);
}

}  // namespace
