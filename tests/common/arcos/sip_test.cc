// ARCOS status packets: the standard SIP layout's byte offsets, encode/decode
// round trip (with and without sonars), the SYNC2 reply, and the odometry's
// 15-bit unwrap.

#include "common/arcos/sip.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/arcos/sip_odometry.h"
#include "common/arcos/sync2_reply.h"

namespace vsgrasp::arcos {
namespace {

Sip Sample() {
  Sip s;
  s.type = kSipMoving;
  s.x_count = 0x7FF0;
  s.y_count = 1234;
  s.heading = 2048;  // pi
  s.left_velocity = -250;
  s.right_velocity = 300;
  s.battery_dv = 128;  // 12.8 V
  s.left_stalled = true;
  s.right_stalled = false;
  s.rear_bumpers = 0x05;
  s.front_bumpers = 0x40;
  s.control = -100;
  s.flags = kSipFlagMotorsEnabled | kSipFlagSonarsOn;
  s.compass = 90;
  s.timer = 0xBEEF;
  s.analog = 7;
  s.digital_in = 0xA5;
  s.digital_out = 0x5A;
  return s;
}

void ExpectSame(const Sip& a, const Sip& b) {
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.x_count, b.x_count);
  EXPECT_EQ(a.y_count, b.y_count);
  EXPECT_EQ(a.heading, b.heading);
  EXPECT_EQ(a.left_velocity, b.left_velocity);
  EXPECT_EQ(a.right_velocity, b.right_velocity);
  EXPECT_EQ(a.battery_dv, b.battery_dv);
  EXPECT_EQ(a.left_stalled, b.left_stalled);
  EXPECT_EQ(a.right_stalled, b.right_stalled);
  EXPECT_EQ(a.rear_bumpers, b.rear_bumpers);
  EXPECT_EQ(a.front_bumpers, b.front_bumpers);
  EXPECT_EQ(a.control, b.control);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.compass, b.compass);
  ASSERT_EQ(a.sonar_count, b.sonar_count);
  for (int i = 0; i < a.sonar_count; ++i) {
    EXPECT_EQ(a.sonars[i].number, b.sonars[i].number);
    EXPECT_EQ(a.sonars[i].range, b.sonars[i].range);
  }
  EXPECT_EQ(a.timer, b.timer);
  EXPECT_EQ(a.analog, b.analog);
  EXPECT_EQ(a.digital_in, b.digital_in);
  EXPECT_EQ(a.digital_out, b.digital_out);
}

TEST(ArcosSip, ByteOffsetsAreTheStandardLayout) {
  const Packet p = EncodeSip(Sample());
  ASSERT_EQ(p.size, kSipFixedBytes);
  const auto& d = p.data;
  EXPECT_EQ(d[0], 0x33);
  EXPECT_EQ(d[1], 0xF0);  // XPOS low first
  EXPECT_EQ(d[2], 0x7F);
  EXPECT_EQ(d[3], 1234 & 0xFF);
  EXPECT_EQ(d[5], 0x00);  // THPOS 2048 = 0x0800
  EXPECT_EQ(d[6], 0x08);
  EXPECT_EQ(d[7], 0x06);  // L VEL -250 = 0xFF06
  EXPECT_EQ(d[8], 0xFF);
  EXPECT_EQ(d[9], 0x2C);  // R VEL 300 = 0x012C
  EXPECT_EQ(d[10], 0x01);
  EXPECT_EQ(d[11], 128);
  EXPECT_EQ(d[12], (0x05 << 1) | 1);  // rear bumpers, left stall
  EXPECT_EQ(d[13], 0x40 << 1);        // front bumpers, right not stalled
  EXPECT_EQ(d[16], 0x03);             // flags low byte: motors, sonars
  EXPECT_EQ(d[18], 90);
  EXPECT_EQ(d[19], 0);  // no sonar readings
  EXPECT_EQ(d[20], 0xEF);
  EXPECT_EQ(d[21], 0xBE);
  EXPECT_EQ(d[22], 7);
  EXPECT_EQ(d[23], 0xA5);
  EXPECT_EQ(d[24], 0x5A);
}

TEST(ArcosSip, RoundTripWithoutSonars) {
  Sip back;
  ASSERT_EQ(DecodeSip(EncodeSip(Sample()), &back), SipError::kOk);
  ExpectSame(Sample(), back);
  EXPECT_TRUE(back.motors_enabled());
  EXPECT_TRUE(back.moving());
  EXPECT_EQ(back.extra_bytes, 0u);
}

TEST(ArcosSip, RoundTripWithSonars) {
  Sip s = Sample();
  s.sonar_count = 3;
  s.sonars[0] = {0, 500};
  s.sonars[1] = {7, 4999};
  s.sonars[2] = {15, 65535};
  const Packet p = EncodeSip(s);
  EXPECT_EQ(p.size, kSipFixedBytes + 9);
  Sip back;
  ASSERT_EQ(DecodeSip(p, &back), SipError::kOk);
  ExpectSame(s, back);
  s.sonar_count = kMaxSonarReadings;
  Sip full;
  ASSERT_EQ(DecodeSip(EncodeSip(s), &full), SipError::kOk);
  EXPECT_EQ(full.sonar_count, kMaxSonarReadings);
}

TEST(ArcosSip, CountsAreMaskedTo15Bits) {
  Sip s = Sample();
  s.x_count = 0xFFFF;
  Sip back;
  ASSERT_EQ(DecodeSip(EncodeSip(s), &back), SipError::kOk);
  EXPECT_EQ(back.x_count, 0x7FFF);
}

TEST(ArcosSip, DecoderErrors) {
  Sip back;
  Packet p = EncodeSip(Sample());
  p.size = kSipFixedBytes - 1;
  EXPECT_EQ(DecodeSip(p, &back), SipError::kTooShort);
  p = EncodeSip(Sample());
  p.data[19] = 2;  // says two sonar readings, carries none
  EXPECT_EQ(DecodeSip(p, &back), SipError::kTooShort);
  p.data[19] = 33;
  EXPECT_EQ(DecodeSip(p, &back), SipError::kTooManySonars);
  p = EncodeSip(Sample());
  p.data[0] = 0x90;
  EXPECT_EQ(DecodeSip(p, &back), SipError::kNotSip);
  // Newer firmware's extra fields after DIGOUT are ignored.
  p = EncodeSip(Sample());
  p.Push(1);
  p.Push(2);
  ASSERT_EQ(DecodeSip(p, &back), SipError::kOk);
  EXPECT_EQ(back.extra_bytes, 2u);
  ExpectSame(Sample(), back);
}

TEST(ArcosSync2Reply, RoundTripAndErrors) {
  Packet p;
  ASSERT_TRUE(EncodeSync2Reply({"Pioneer", "Pioneer", "p3at"}, &p));
  EXPECT_EQ(p.data[0], 2);
  EXPECT_EQ(p.size, 1u + 8 + 8 + 5);
  RobotIdentity id;
  ASSERT_EQ(DecodeSync2Reply(p, &id), Sync2Error::kOk);
  EXPECT_EQ(id.name, "Pioneer");
  EXPECT_EQ(id.subtype, "p3at");
  Packet bare;
  bare.Push(2);
  EXPECT_EQ(DecodeSync2Reply(bare, &id), Sync2Error::kMissingStrings);
  p.size -= 1;  // the last NUL missing
  EXPECT_EQ(DecodeSync2Reply(p, &id), Sync2Error::kMissingStrings);
  Packet other;
  other.Push(0x32);
  EXPECT_EQ(DecodeSync2Reply(other, &id), Sync2Error::kNotSync2);
  EXPECT_FALSE(EncodeSync2Reply({std::string(200, 'x'), "", ""}, &p));
}

TEST(ArcosOdometry, UnwrapTakesTheShortWayRound) {
  EXPECT_EQ(UnwrapPositionDelta(100, 150), 50);
  EXPECT_EQ(UnwrapPositionDelta(150, 100), -50);
  EXPECT_EQ(UnwrapPositionDelta(32760, 10), 18);    // forward across the wrap
  EXPECT_EQ(UnwrapPositionDelta(10, 32760), -18);   // backward across it
  EXPECT_EQ(UnwrapPositionDelta(0, 16383), 16383);  // the largest forward step
  EXPECT_EQ(UnwrapPositionDelta(0, 16384), -16384);
}

TEST(ArcosOdometry, DrivingAcrossTheWrapIsContinuous) {
  SipOdometry odo(1.0, 0.001534);
  // Start near the top of the 15-bit range, heading 0; drive +x 100 mm a SIP
  // for 10 SIPs: across 32767 -> 0.
  std::uint16_t x = 32500;
  odo.Update(x, 200, 0);
  for (int i = 0; i < 10; ++i) {
    x = static_cast<std::uint16_t>((x + 100) % 32768);
    odo.Update(x, 200, 0);
  }
  EXPECT_NEAR(odo.pose().x_m, 1.0, 1e-9);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-9);
  EXPECT_EQ(odo.x_counts(), 1000);
  // And back again.
  for (int i = 0; i < 10; ++i) {
    x = static_cast<std::uint16_t>((x + 32768 - 100) % 32768);
    odo.Update(x, 200, 0);
  }
  EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-9);
}

TEST(ArcosOdometry, TheFrameIsTheFirstSipsPose) {
  // The robot's own heading is pi/2 at the start (1024 units): driving along
  // its +y is driving forward, +x in the odometry frame.
  const double rad = 2 * M_PI / 4096;
  SipOdometry odo(2.0, rad);  // 2 mm per count
  odo.Update(5000, 5000, 1024);
  odo.Update(5000, 5250, 1024);  // 250 counts = 0.5 m along the robot's y
  EXPECT_NEAR(odo.pose().x_m, 0.5, 1e-9);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(odo.pose().yaw_rad, 0.0, 1e-12);
  odo.Update(5000, 5250, 1024 + 2048 + 10);  // turned by pi + 10 units: wraps to -pi + 10u
  EXPECT_NEAR(odo.pose().yaw_rad, -M_PI + 10 * rad, 1e-9);
  odo.Reset();
  odo.Update(100, 100, 0);
  EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-12);
}

}  // namespace
}  // namespace vsgrasp::arcos
