// SHA-256 against the FIPS 180 examples; MAVLink 2 signing: sign/verify round trip, tampering,
// replay, new-stream window, require_signing and its RADIO_STATUS exemption, FcuProtocol with a
// key (everything sent is signed, unsigned or forged frames refused), key files (0600 only).
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cstdio>
#include <string>
#include <vector>

#include "hal/mavlink/sha256.h"
#include "hal/mavlink/signing.h"
#include "tests/mavlink/fcu_fixture.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;
using test::cfg_with;
using test::Fixture;

namespace {

std::string hex(const std::uint8_t* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}
std::string sha(const std::string& m) {
  const auto h = Sha256::of(reinterpret_cast<const std::uint8_t*>(m.data()), m.size());
  return hex(h.data(), h.size());
}
SigningKey test_key() {
  SigningKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(3 * i + 1);
  k.set = true;
  return k;
}
SigningConfig signing_cfg(bool require = true, std::uint8_t link_id = 0) {
  SigningConfig c;
  c.key = test_key();
  c.require = require;
  c.link_id = link_id;
  return c;
}
// A frame as the parser delivers it from raw bytes.
Frame parse_one(const std::uint8_t* b, std::size_t n) {
  Parser p;
  Frame out;
  int got = 0;
  p.parse(b, n, [&](const Frame& f) {
    out = f;
    ++got;
  });
  REQUIRE(got == 1);
  return out;
}
template <typename M>
std::vector<std::uint8_t> signed_frame(SigningContext& s, LinkEncoder& e, const M& m) {
  std::uint8_t b[kMaxFrameLen];
  std::size_t n = e.encode(m, b, sizeof b);
  n = s.sign(b, n, sizeof b);
  REQUIRE(n > 0);
  return {b, b + n};
}
Heartbeat px4_hb() {
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = kMavAutopilotPx4;
  return hb;
}

}  // namespace

TEST_CASE("SHA-256 matches the FIPS 180 examples", "[signing][sha256]") {
  REQUIRE(sha("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  REQUIRE(sha("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  REQUIRE(sha("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
          "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // One million 'a', fed in uneven pieces so that updates straddle block boundaries.
  Sha256 h;
  const std::string piece(7, 'a');
  std::size_t left = 1000000;
  while (left > 0) {
    const std::size_t n = left < piece.size() ? left : piece.size();
    h.update(reinterpret_cast<const std::uint8_t*>(piece.data()), n);
    left -= n;
  }
  const auto d = h.final();
  REQUIRE(hex(d.data(), d.size()) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // 55, 56 and 64 bytes: the padding edge cases.
  REQUIRE(sha(std::string(55, 'a')) == "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  REQUIRE(sha(std::string(56, 'a')) == "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
  REQUIRE(sha(std::string(64, 'a')) == "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
}

TEST_CASE("A signed frame verifies once; tampering, replay and old streams are refused", "[signing]") {
  SigningContext tx(signing_cfg(true, 3));
  SigningContext rx(signing_cfg());
  tx.observe_time(signing_timestamp_from_unix_us(1'800'000'000'000'000));
  LinkEncoder e(1, 1);
  const auto a = signed_frame(tx, e, px4_hb());
  REQUIRE(a.size() == kHeaderLenV2 + 9 + kChecksumLen + kSignatureLen);
  REQUIRE((a[2] & kIflagSigned) != 0);
  REQUIRE(a[a.size() - kSignatureLen] == 3);  // link id
  const Frame fa = parse_one(a.data(), a.size());  // the CRC covers the signed flag
  REQUIRE(fa.is_signed);
  REQUIRE(rx.verify(fa) == SignatureCheck::kValid);
  REQUIRE(rx.verify(fa) == SignatureCheck::kReplay);
  REQUIRE(rx.timestamp() == tx.timestamp() - 1);  // follows the newest accepted timestamp
  const auto b = signed_frame(tx, e, px4_hb());
  Frame fb = parse_one(b.data(), b.size());
  Frame forged = fb;
  forged.raw[12] ^= 0x01;  // a payload byte
  REQUIRE(rx.verify(forged) == SignatureCheck::kBadSignature);
  Frame zero = fb;
  for (std::size_t i = 0; i < 6; ++i) zero.raw[zero.raw_len - 6 + i] = 0;
  REQUIRE(rx.verify(zero) == SignatureCheck::kBadSignature);
  SigningConfig other = signing_cfg();
  other.key.bytes[0] ^= 0xFF;
  SigningContext wrong(other);
  REQUIRE(wrong.verify(fb) == SignatureCheck::kBadSignature);
  REQUIRE(rx.verify(fb) == SignatureCheck::kValid);
  // A new stream (other sysid) more than a minute behind the local timestamp: refused.
  SigningContext old_tx(signing_cfg());
  old_tx.observe_time(tx.timestamp() - SigningContext::kNewStreamWindow - 10);
  LinkEncoder e2(2, 1);
  const auto c = signed_frame(old_tx, e2, px4_hb());
  REQUIRE(rx.verify(parse_one(c.data(), c.size())) == SignatureCheck::kReplay);
  // Sender timestamps grow by one per frame.
  const std::uint64_t t0 = tx.timestamp();
  (void)signed_frame(tx, e, px4_hb());
  REQUIRE(tx.timestamp() == t0 + 1);
}

TEST_CASE("require_signing refuses unsigned frames except RADIO_STATUS", "[signing]") {
  SigningContext rx(signing_cfg(true));
  SigningContext lax(signing_cfg(false));
  SigningContext none(SigningConfig{});
  std::uint8_t b[kMaxFrameLen];
  const std::size_t n = encode(px4_hb(), 1, 1, 0, b, sizeof b);
  const Frame f = parse_one(b, n);
  REQUIRE(rx.verify(f) == SignatureCheck::kUnsigned);
  REQUIRE(lax.verify(f) == SignatureCheck::kUnsignedOk);
  REQUIRE(none.verify(f) == SignatureCheck::kNotChecked);
  Frame radio = f;
  radio.msgid = kMsgIdRadioStatus;
  REQUIRE(rx.verify(radio) == SignatureCheck::kUnsignedOk);
  REQUIRE_FALSE(accepted(SignatureCheck::kUnsigned));
  REQUIRE(accepted(SignatureCheck::kUnsignedOk));
}

TEST_CASE("With a key, FcuProtocol signs what it sends and refuses unsigned or forged frames", "[signing][fcu]") {
  FcuConfig c = cfg_with(true);
  c.signing = signing_cfg(true, 1);
  c.unix_offset_us = 1'800'000'000'000'000;
  c.gate.require_signed = true;
  Fixture fx(c);
  SigningContext peer(signing_cfg());  // the autopilot and the ground station share the key
  SigningContext gcs(signing_cfg(true, 2));
  fx.fcu_heartbeat();  // unsigned: refused, not pinned
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->link_state() == LinkState::kNeverSeen);
  REQUIRE(fx.fcu->stats().frames_refused_signing == 1);
  REQUIRE(fx.fcu->last_signature_refusal() == SignatureCheck::kUnsigned);
  peer.observe_time(signing_timestamp_from_unix_us(c.unix_offset_us));
  const auto hb = signed_frame(peer, fx.fcu_enc, px4_hb());
  fx.link->inject(hb.data(), hb.size());
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->fcu_alive());
  // Everything Kestrel sent verifies with the key.
  fx.collect();
  REQUIRE_FALSE(fx.sent.empty());
  SigningContext check(signing_cfg());
  for (const Frame& f : fx.sent) {
    REQUIRE(f.is_signed);
    REQUIRE(check.verify(f) == SignatureCheck::kValid);
  }
  fx.sent.clear();
  CommandLong cmd;
  cmd.command = kMavCmdUser2;
  cmd.target_system = 1;
  cmd.target_component = 191;
  // A command with an all-zero signature: refused before the gate sees it.
  auto forged = signed_frame(gcs, fx.gcs_enc, cmd);
  for (std::size_t i = 0; i < 6; ++i) forged[forged.size() - 6 + i] = 0;
  fx.link->inject(forged.data(), forged.size());
  fx.run_for(50 * rt::kNsPerMs);
  GroundCommand g;
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  REQUIRE(fx.fcu->last_signature_refusal() == SignatureCheck::kBadSignature);
  // The same command properly signed is obeyed and acknowledged (signed).
  gcs.observe_time(fx.fcu->stats().tx_frames + signing_timestamp_from_unix_us(c.unix_offset_us) + 100);
  const auto good = signed_frame(gcs, fx.gcs_enc, cmd);
  fx.link->inject(good.data(), good.size());
  fx.run_for(50 * rt::kNsPerMs);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kStopFollow);
  const auto ack = fx.sent_of(CommandAck::kId);
  REQUIRE(ack.size() == 1);
  REQUIRE(ack[0].is_signed);
  // Replaying the accepted command does nothing.
  fx.link->inject(good.data(), good.size());
  fx.run_for(50 * rt::kNsPerMs);
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  REQUIRE(fx.fcu->last_signature_refusal() == SignatureCheck::kReplay);
}

TEST_CASE("Signing key files: 0600 only, 64 hex digits or a passphrase", "[signing]") {
  const std::string path = "test_signing_key.txt";
  auto write = [&](const std::string& text, mode_t mode) {
    std::remove(path.c_str());
    std::FILE* f = std::fopen(path.c_str(), "w");
    REQUIRE(f != nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
    REQUIRE(::chmod(path.c_str(), mode) == 0);
  };
  SigningKey k;
  std::string err;
  write("kestrel interop\n", 0644);
  REQUIRE_FALSE(load_signing_key(path, k, err));
  REQUIRE(err.find("0644") != std::string::npos);
  REQUIRE(err.find("0600") != std::string::npos);
  REQUIRE_FALSE(k.set);
  write("kestrel interop\n", 0600);
  REQUIRE(load_signing_key(path, k, err));
  REQUIRE(k.set);
  REQUIRE(hex(k.bytes.data(), 32) == sha("kestrel interop"));
  const std::string hk = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
  write(hk + "\n", 0400);
  REQUIRE(load_signing_key(path, k, err));
  REQUIRE(hex(k.bytes.data(), 32) == hk);
  write("\n", 0600);
  REQUIRE_FALSE(load_signing_key(path, k, err));
  REQUIRE(err.find("empty") != std::string::npos);
  std::remove(path.c_str());
  REQUIRE_FALSE(load_signing_key("/nonexistent/key", k, err));
  REQUIRE(err.find("/nonexistent/key") != std::string::npos);
}
