// FcuProtocol against a scripted FCU and ground station on an in-memory link, in virtual time
// (shared by the FCU protocol and link security tests).
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "hal/mavlink/fcu_protocol.h"
#include "tests/mavlink/fake_link.h"

namespace kestrel::test {

using namespace kestrel::hal::mavlink;

struct Fixture {
  std::unique_ptr<test::FakeLink> link = std::make_unique<test::FakeLink>();
  rt::VirtualClock clock{0};
  FcuConfig cfg;
  std::unique_ptr<FcuProtocol> fcu;
  LinkEncoder fcu_enc{1, 1};     // the autopilot
  LinkEncoder gcs_enc{255, 190}; // a ground station
  Parser wire;                   // what Kestrel sent
  std::vector<Frame> sent;
  std::uint8_t other_seq = 0;    // sequence of from()

  explicit Fixture(FcuConfig c = {}) : cfg(c) { fcu = std::make_unique<FcuProtocol>(*link, clock, cfg); }
  template <typename M>
  void from_fcu(const M& m) {
    std::uint8_t b[kMaxFrameLen];
    const std::size_t n = fcu_enc.encode(m, b, sizeof b);
    link->inject(b, n);
  }
  template <typename M>
  void from_gcs(const M& m) {
    std::uint8_t b[kMaxFrameLen];
    const std::size_t n = gcs_enc.encode(m, b, sizeof b);
    link->inject(b, n);
  }
  // One frame from any sender (version 1: MAVLink 1 with the base payload).
  template <typename M>
  void from(std::uint8_t sysid, std::uint8_t compid, const M& m, int version = 2) {
    std::uint8_t p[kMaxPayloadLen] = {};
    pack(m, p);
    std::uint8_t b[kMaxFrameLen];
    const std::size_t n = version == 1 ? encode_v1(M::kId, p, sysid, compid, other_seq++, b, sizeof b)
                                       : encode_v2(M::kId, p, sysid, compid, other_seq++, b, sizeof b);
    link->inject(b, n);
  }
  void fcu_heartbeat(std::uint8_t autopilot = kMavAutopilotPx4, std::uint32_t custom_mode = 0,
                     std::uint8_t base_mode = 0) {
    Heartbeat hb;
    hb.type = 2;  // quadrotor
    hb.autopilot = autopilot;
    hb.custom_mode = custom_mode;
    hb.base_mode = base_mode;
    from_fcu(hb);
  }
  // Drains what Kestrel wrote into `sent`.
  void collect() {
    std::uint8_t b[4096];
    std::size_t n;
    while ((n = link->take(b, sizeof b)) > 0) {
      wire.parse(b, n, [&](const Frame& f) { sent.push_back(f); });
    }
  }
  std::vector<Frame> sent_of(std::uint32_t msgid) {
    collect();
    std::vector<Frame> out;
    for (const Frame& f : sent) {
      if (f.msgid == msgid) out.push_back(f);
    }
    return out;
  }
  void run_for(std::int64_t dt_ns, std::int64_t step_ns = 10 * rt::kNsPerMs) {
    const std::int64_t end = clock.now_ns() + dt_ns;
    while (clock.now_ns() < end) {
      fcu->poll_rx();
      fcu->step_tx();
      clock.advance_ns(step_ns);
    }
  }
};

inline FcuConfig cfg_with(bool dry_run, std::uint8_t sysid = 1) {
  FcuConfig c;
  c.dry_run = dry_run;
  c.system_id = sysid;
  return c;
}

}  // namespace kestrel::test
