// Flight recorder: CRC, record round trip (all HAL record types, strided and colour frames),
// bounded flush, ring overflow, rotation with max files, crash safety (truncation at every byte
// of the last record, single-byte flips everywhere), I/O errors, threads, no heap in the loop.
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <random>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>

#include "hal/flightlog/crc32.h"
#include "hal/flightlog/log_reader.h"
#include "hal/flightlog/log_writer.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal;
using namespace kestrel::hal::flightlog;

namespace {

std::string fresh_dir(const std::string& tag) {
  const std::string d = "/tmp/kestrel_flightlog_" + std::to_string(::getpid()) + "_" + tag;
  if (DIR* h = ::opendir(d.c_str())) {
    while (const dirent* e = ::readdir(h)) {
      const std::string n = e->d_name;
      if (n != "." && n != "..") ::unlink((d + "/" + n).c_str());
    }
    ::closedir(h);
  }
  ::mkdir(d.c_str(), 0755);
  return d;
}

std::vector<std::uint8_t> slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

struct Rec {
  std::uint16_t type;
  std::int64_t t_ns;
  std::vector<std::uint8_t> payload;
};

std::vector<Rec> read_all(LogReader& r, std::vector<ReadStatus>* statuses = nullptr) {
  std::vector<Rec> out;
  RecordView v;
  for (int guard = 0; guard < 1000000; ++guard) {
    const ReadStatus s = r.next(v);
    if (statuses) statuses->push_back(s);
    if (s == ReadStatus::kEnd) break;
    if (s == ReadStatus::kOk) out.push_back({v.type, v.t_ns, std::vector<std::uint8_t>(v.payload, v.payload + v.len)});
  }
  return out;
}

// A recorder with a 1 MiB ring (static storage: large, allocated once).
alignas(64) std::uint8_t g_ring[1u << 20];

// Writes `n` opaque records of random sizes; returns them.
std::vector<Rec> write_opaque(FlightRecorder& rec, std::mt19937& rng, int n, std::size_t max_len) {
  std::vector<Rec> out;
  for (int i = 0; i < n; ++i) {
    Rec r;
    r.type = static_cast<std::uint16_t>(0x100 + rng() % 5);
    r.t_ns = 1000 * i;
    r.payload.resize(rng() % (max_len + 1));
    for (auto& b : r.payload) b = static_cast<std::uint8_t>(rng());
    REQUIRE(rec.log_record(r.type, r.t_ns, r.payload.data(), r.payload.size()) == LogStatus::kOk);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

TEST_CASE("crc32 check value and incremental use", "[flightlog]") {
  REQUIRE(crc32("123456789", 9) == 0xCBF43926u);
  REQUIRE(crc32("", 0) == 0u);
  std::mt19937 rng(1);
  std::vector<std::uint8_t> d(1000);
  for (auto& b : d) b = static_cast<std::uint8_t>(rng());
  for (std::size_t cut : {0u, 1u, 3u, 4u, 5u, 500u, 999u, 1000u}) {
    const std::uint32_t a = crc32_final(crc32_update(crc32_update(kCrc32Init, d.data(), cut), d.data() + cut, d.size() - cut));
    REQUIRE(a == crc32(d.data(), d.size()));
  }
  // bitwise reference
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : d) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
  }
  REQUIRE((c ^ 0xFFFFFFFFu) == crc32(d.data(), d.size()));
}

TEST_CASE("every HAL record type round-trips", "[flightlog]") {
  const std::string dir = fresh_dir("roundtrip");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.frame_colour = true;
  cfg.session_id = 77;
  REQUIRE(rec.log_imu(0, ImuSample{}) == LogStatus::kNotOpen);
  REQUIRE(rec.open(cfg) == LogStatus::kOk);

  CameraInfo ci{64, 48, 30.0f, ChromaLayout::kI420};
  REQUIRE(rec.log_camera_info(5, ci) == LogStatus::kOk);
  // strided grey + I420 frame: a 64x48 frame inside 80-byte rows
  std::vector<std::uint8_t> y(80 * 48), u(40 * 24), v(40 * 24);
  std::mt19937 rng(3);
  for (auto& b : y) b = static_cast<std::uint8_t>(rng());
  for (auto& b : u) b = static_cast<std::uint8_t>(rng());
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  FrameView f;
  f.width = 64;
  f.height = 48;
  f.stride = 80;
  f.y = y.data();
  f.chroma = ChromaLayout::kI420;
  f.u = u.data();
  f.v = v.data();
  f.chroma_stride = 40;
  f.t_ns = 123456789;
  f.frame_counter = 9;
  REQUIRE(rec.log_frame(10, f) == LogStatus::kOk);
  REQUIRE(rec.log_camera_event(11, CameraStatus::kNoFrame) == LogStatus::kOk);
  ImuSample imu;
  imu.q_nb[0] = 0.5f;
  imu.q_nb[3] = -0.5f;
  imu.rates_body_rad_s[1] = 0.25f;
  imu.accel_body_m_s2[2] = -9.81f;
  imu.t_ns = 42;
  imu.seq = 7;
  imu.attitude_valid = true;
  imu.accel_valid = true;
  REQUIRE(rec.log_imu(12, imu) == LogStatus::kOk);
  RangeSample rs;
  rs.distance_m = 12.5f;
  rs.max_m = 40;
  rs.t_ns = 43;
  rs.seq = 2;
  rs.quality = 80;
  rs.valid = true;
  REQUIRE(rec.log_range(13, rs) == LogStatus::kOk);
  const std::uint8_t rx[] = {0xFD, 1, 2, 3}, tx[] = {0xFE, 9};
  REQUIRE(rec.log_fcu_rx(14, rx, sizeof rx) == LogStatus::kOk);
  REQUIRE(rec.log_fcu_tx(15, tx, sizeof tx) == LogStatus::kOk);
  REQUIRE(rec.log_record(0x123, 16, nullptr, 0) == LogStatus::kOk);
  REQUIRE(rec.log_record(0x123, 16, nullptr, 5) == LogStatus::kInvalidArgument);
  REQUIRE(rec.close() == LogStatus::kOk);
  const RecorderStats st = rec.stats();
  REQUIRE(st.records_logged == 8);
  REQUIRE(st.records_written == 8);
  REQUIRE(st.records_dropped == 0);

  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  REQUIRE(files.size() == 1);
  LogReader r;
  REQUIRE(r.open(files[0]) == ReadStatus::kOk);
  REQUIRE(r.header().session_id == 77);
  const std::vector<Rec> got = read_all(r);
  REQUIRE(got.size() == 8);
  CameraInfo ci2;
  REQUIRE(got[0].type == to_u16(RecordType::kCameraInfo));
  REQUIRE(decode_camera_info(got[0].payload.data(), got[0].payload.size(), ci2));
  REQUIRE((ci2.width == 64 && ci2.height == 48 && ci2.fps == 30.0f && ci2.chroma == ChromaLayout::kI420));
  REQUIRE(got[1].type == to_u16(RecordType::kFrame));
  REQUIRE(got[1].t_ns == 10);
  FrameHeaderPayload fh;
  REQUIRE(decode_frame_header(got[1].payload.data(), got[1].payload.size(), fh));
  REQUIRE((fh.width == 64 && fh.height == 48 && fh.chroma == ChromaLayout::kI420 && fh.frame_counter == 9 &&
           fh.t_ns == 123456789));
  REQUIRE(got[1].payload.size() == kFrameHeaderBytes + 64 * 48 + 2 * 32 * 24);
  const std::uint8_t* py = got[1].payload.data() + kFrameHeaderBytes;
  for (int row = 0; row < 48; ++row) REQUIRE(std::memcmp(py + row * 64, y.data() + row * 80, 64) == 0);
  const std::uint8_t* pu = py + 64 * 48;
  for (int row = 0; row < 24; ++row) REQUIRE(std::memcmp(pu + row * 32, u.data() + row * 40, 32) == 0);
  const std::uint8_t* pv = pu + 32 * 24;
  for (int row = 0; row < 24; ++row) REQUIRE(std::memcmp(pv + row * 32, v.data() + row * 40, 32) == 0);
  CameraEventPayload ev;
  REQUIRE(decode_camera_event(got[2].payload.data(), got[2].payload.size(), ev));
  REQUIRE(ev.status == CameraStatus::kNoFrame);
  ImuSample imu2;
  REQUIRE(decode_imu(got[3].payload.data(), got[3].payload.size(), imu2));
  REQUIRE(std::memcmp(imu2.q_nb, imu.q_nb, sizeof imu.q_nb) == 0);
  REQUIRE((imu2.rates_body_rad_s[1] == 0.25f && imu2.accel_body_m_s2[2] == -9.81f && imu2.t_ns == 42 &&
           imu2.seq == 7 && imu2.attitude_valid && !imu2.rates_valid && imu2.accel_valid));
  RangeSample rs2;
  REQUIRE(decode_range(got[4].payload.data(), got[4].payload.size(), rs2));
  REQUIRE((rs2.distance_m == 12.5f && rs2.max_m == 40 && rs2.t_ns == 43 && rs2.seq == 2 && rs2.quality == 80 && rs2.valid));
  REQUIRE(got[5].payload == std::vector<std::uint8_t>(rx, rx + 4));
  REQUIRE(got[5].type == to_u16(RecordType::kFcuRx));
  REQUIRE(got[6].payload == std::vector<std::uint8_t>(tx, tx + 2));
  REQUIRE(got[6].type == to_u16(RecordType::kFcuTx));
  REQUIRE(got[7].type == 0x123);
  REQUIRE(got[7].payload.empty());
  // decoders refuse wrong sizes
  REQUIRE_FALSE(decode_imu(got[3].payload.data(), got[3].payload.size() - 1, imu2));
  REQUIRE_FALSE(decode_frame_header(got[1].payload.data(), 10, fh));
}

TEST_CASE("frame decimation stores every Nth frame and marks the rest", "[flightlog]") {
  const std::string dir = fresh_dir("decim");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.frame_decimation = 3;
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  std::vector<std::uint8_t> img(32 * 16, 7);
  FrameView f;
  f.width = 32;
  f.height = 16;
  f.stride = 32;
  f.y = img.data();
  int ok = 0, skipped = 0;
  for (int i = 0; i < 9; ++i) {
    f.frame_counter = static_cast<std::uint64_t>(i);
    const LogStatus s = rec.log_frame(i, f);
    ok += s == LogStatus::kOk;
    skipped += s == LogStatus::kSkipped;
  }
  REQUIRE(ok == 3);
  REQUIRE(skipped == 6);
  REQUIRE(rec.close() == LogStatus::kOk);
  REQUIRE(rec.stats().frames_seen == 9);
  REQUIRE(rec.stats().frames_stored == 3);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  LogReader r;
  REQUIRE(r.open(files[0]) == ReadStatus::kOk);
  const auto got = read_all(r);
  REQUIRE(got.size() == 9);
  for (int i = 0; i < 9; ++i)
    REQUIRE(got[static_cast<std::size_t>(i)].type ==
            to_u16(i % 3 == 0 ? RecordType::kFrame : RecordType::kFrameDecimated));
}

TEST_CASE("flush does a bounded amount of work per call", "[flightlog]") {
  const std::string dir = fresh_dir("bounded");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  std::mt19937 rng(5);
  const auto recs = write_opaque(rec, rng, 200, 3000);
  std::size_t total = 0;
  for (const auto& x : recs) total += kRecordHeaderBytes + x.payload.size();
  std::size_t calls = 0, written = 0;
  for (;;) {
    const FlushResult r = rec.flush(1000);
    REQUIRE(r.bytes <= 1000 + kRecordHeaderBytes);
    written += r.bytes;
    ++calls;
    if (!r.more) break;
    REQUIRE(calls < 100000);
  }
  REQUIRE(written == total);
  REQUIRE(calls >= total / (1000 + kRecordHeaderBytes));
  REQUIRE(rec.flush(1000).bytes == 0);  // nothing left
  REQUIRE(rec.close() == LogStatus::kOk);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  LogReader r;
  REQUIRE(r.open(files[0]) == ReadStatus::kOk);
  const auto got = read_all(r);
  REQUIRE(got.size() == recs.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    REQUIRE(got[i].type == recs[i].type);
    REQUIRE(got[i].t_ns == recs[i].t_ns);
    REQUIRE(got[i].payload == recs[i].payload);
  }
}

TEST_CASE("a full ring drops and counts records, never blocks", "[flightlog]") {
  const std::string dir = fresh_dir("full");
  alignas(64) static std::uint8_t small[4096];
  FlightRecorder rec(small, sizeof small);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  std::vector<std::uint8_t> p(1000, 1);
  int ok = 0, dropped = 0;
  for (int i = 0; i < 10; ++i) {
    const LogStatus s = rec.log_record(0x200, i, p.data(), p.size());
    ok += s == LogStatus::kOk;
    dropped += s == LogStatus::kDropped;
  }
  REQUIRE(ok == 4);  // 4 x (16 + 1000) fit into 4096
  REQUIRE(dropped == 6);
  REQUIRE(rec.stats().records_dropped == 6);
  std::vector<std::uint8_t> big(5000, 2);
  REQUIRE(rec.log_record(0x200, 0, big.data(), big.size()) == LogStatus::kTooLarge);
  rec.flush(1u << 20);
  REQUIRE(rec.log_record(0x200, 11, p.data(), p.size()) == LogStatus::kOk);  // room again
  REQUIRE(rec.close() == LogStatus::kOk);
  REQUIRE(rec.stats().records_written == 5);
  // a ring that is not a power of two is refused
  static std::uint8_t odd[1000];
  FlightRecorder bad(odd, sizeof odd);
  REQUIRE(bad.open(cfg) == LogStatus::kInvalidArgument);
}

TEST_CASE("rotation bounds file size and count; the newest records survive", "[flightlog]") {
  const std::string dir = fresh_dir("rotate");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.prefix = "rot";
  cfg.max_file_bytes = 4096;
  cfg.max_files = 3;
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  std::mt19937 rng(9);
  std::vector<Rec> all;
  for (int round = 0; round < 20; ++round) {
    auto v = write_opaque(rec, rng, 10, 400);
    for (auto& x : v) all.push_back(std::move(x));
    rec.flush(1u << 20);
  }
  REQUIRE(rec.close() == LogStatus::kOk);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  REQUIRE(files.size() == 3);
  const RecorderStats st = rec.stats();
  REQUIRE(st.files_deleted == st.files_opened - 3);
  std::vector<Rec> got;
  std::uint32_t prev_seq = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    struct stat sb{};
    REQUIRE(::stat(files[i].c_str(), &sb) == 0);
    REQUIRE(static_cast<std::uint64_t>(sb.st_size) <= cfg.max_file_bytes);
    LogReader r;
    REQUIRE(r.open(files[i]) == ReadStatus::kOk);
    if (i > 0) REQUIRE(r.header().file_seq == prev_seq + 1);
    prev_seq = r.header().file_seq;
    std::vector<ReadStatus> ss;
    for (auto& x : read_all(r, &ss)) got.push_back(std::move(x));
    for (ReadStatus s : ss) REQUIRE((s == ReadStatus::kOk || s == ReadStatus::kEnd));
  }
  // What is left is exactly the newest records, in order.
  REQUIRE(!got.empty());
  REQUIRE(got.size() < all.size());
  const std::size_t off = all.size() - got.size();
  for (std::size_t i = 0; i < got.size(); ++i) {
    REQUIRE(got[i].t_ns == all[off + i].t_ns);
    REQUIRE(got[i].payload == all[off + i].payload);
  }
  // A new session continues the numbering and still keeps max_files.
  FlightRecorder rec2(g_ring, sizeof g_ring);
  REQUIRE(rec2.open(cfg) == LogStatus::kOk);
  write_opaque(rec2, rng, 3, 10);
  REQUIRE(rec2.close() == LogStatus::kOk);
  REQUIRE(list_log_files(dir, files, err));
  REQUIRE(files.size() == 3);
  LogReader r;
  REQUIRE(r.open(files.back()) == ReadStatus::kOk);
  REQUIRE(r.header().file_seq == prev_seq + 1);
}

namespace {
// A small log with records of assorted sizes; returns the file bytes and the record bounds.
std::vector<std::uint8_t> make_small_log(std::vector<Rec>& recs, std::vector<std::size_t>& starts) {
  const std::string dir = fresh_dir("crash");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  std::mt19937 rng(11);
  recs = write_opaque(rec, rng, 12, 60);
  REQUIRE(rec.close() == LogStatus::kOk);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  std::vector<std::uint8_t> bytes = slurp(files[0]);
  starts.clear();
  std::size_t pos = kFileHeaderBytes;
  for (const Rec& r : recs) {
    starts.push_back(pos);
    pos += kRecordHeaderBytes + r.payload.size();
  }
  REQUIRE(pos == bytes.size());
  return bytes;
}
}  // namespace

TEST_CASE("power loss: a log cut at every byte of its last record reads back the rest", "[flightlog]") {
  std::vector<Rec> recs;
  std::vector<std::size_t> starts;
  const std::vector<std::uint8_t> bytes = make_small_log(recs, starts);
  const std::size_t last = starts.back();
  for (std::size_t cut = last; cut <= bytes.size(); ++cut) {
    LogReader r;
    REQUIRE(r.open_memory(bytes.data(), cut) == ReadStatus::kOk);
    std::vector<ReadStatus> ss;
    const auto got = read_all(r, &ss);
    const bool whole = cut == bytes.size();
    REQUIRE(got.size() == (whole ? recs.size() : recs.size() - 1));
    for (std::size_t i = 0; i < got.size(); ++i) REQUIRE(got[i].payload == recs[i].payload);
    if (whole || cut == last) {
      REQUIRE(ss.back() == ReadStatus::kEnd);
      REQUIRE(r.stats().torn == 0);
    } else {
      REQUIRE(ss[ss.size() - 2] == ReadStatus::kTornTail);
      REQUIRE(r.stats().torn == 1);
      REQUIRE(r.stats().corrupt == 0);
    }
  }
  // Also: every cut anywhere in the file never fails and keeps every whole record before it.
  for (std::size_t cut = 0; cut <= bytes.size(); ++cut) {
    LogReader r;
    if (r.open_memory(bytes.data(), cut) != ReadStatus::kOk) FAIL("cut " << cut);
    const auto got = read_all(r);
    std::size_t whole = 0;
    for (std::size_t i = 0; i < recs.size(); ++i)
      if (starts[i] + kRecordHeaderBytes + recs[i].payload.size() <= cut) whole = i + 1;
    REQUIRE(got.size() == whole);
  }
}

TEST_CASE("a flipped byte loses exactly the record it hits", "[flightlog]") {
  std::vector<Rec> recs;
  std::vector<std::size_t> starts;
  std::vector<std::uint8_t> bytes = make_small_log(recs, starts);
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    for (std::uint8_t mask : {std::uint8_t{0x01}, std::uint8_t{0xFF}}) {
      std::vector<std::uint8_t> b = bytes;
      b[at] ^= mask;
      LogReader r;
      const ReadStatus os = r.open_memory(b.data(), b.size());
      if (at < kFileHeaderBytes) {
        REQUIRE(os == ReadStatus::kBadFileHeader);  // refused, never a crash
        continue;
      }
      REQUIRE(os == ReadStatus::kOk);
      std::size_t hit = 0;
      while (hit + 1 < starts.size() && starts[hit + 1] <= at) ++hit;
      std::vector<ReadStatus> ss;
      const auto got = read_all(r, &ss);
      REQUIRE(got.size() == recs.size() - 1);
      std::size_t j = 0;
      for (std::size_t i = 0; i < recs.size(); ++i) {
        if (i == hit) continue;
        REQUIRE(got[j].payload == recs[i].payload);
        REQUIRE(got[j].t_ns == recs[i].t_ns);
        ++j;
      }
      REQUIRE(r.stats().corrupt + r.stats().torn == 1);
      REQUIRE(ss.back() == ReadStatus::kEnd);
    }
  }
  // Files that are not logs are refused with a status.
  const std::uint8_t junk[] = "this is not a flight log at all, definitely not";
  LogReader r;
  REQUIRE(r.open_memory(junk, sizeof junk) == ReadStatus::kBadFileHeader);
  REQUIRE(r.open("/nonexistent/kestrel.klog") == ReadStatus::kIoError);
  REQUIRE(!r.error().empty());
}

TEST_CASE("an I/O error is counted and never reaches the loop", "[flightlog]") {
  const std::string dir = fresh_dir("ioerr");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  // Files may not grow past 2000 bytes: write() fails with EFBIG.
  struct rlimit old{};
  REQUIRE(::getrlimit(RLIMIT_FSIZE, &old) == 0);
  auto prev = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit lim = old;
  lim.rlim_cur = 2000;
  REQUIRE(::setrlimit(RLIMIT_FSIZE, &lim) == 0);
  std::vector<std::uint8_t> p(300, 3);
  for (int i = 0; i < 20; ++i) REQUIRE(rec.log_record(0x300, i, p.data(), p.size()) == LogStatus::kOk);
  FlushResult fr;
  for (int i = 0; i < 100; ++i) {
    fr = rec.flush(1u << 20);
    if (!fr.more) break;
  }
  REQUIRE(::setrlimit(RLIMIT_FSIZE, &old) == 0);
  std::signal(SIGXFSZ, prev);
  REQUIRE_FALSE(fr.more);
  const RecorderStats st = rec.stats();
  REQUIRE(st.io_errors > 0);
  REQUIRE(st.records_lost_io > 0);
  REQUIRE(st.records_written + st.records_lost_io == 20);
  // the recorder keeps working once the disk does
  REQUIRE(rec.log_record(0x300, 99, p.data(), p.size()) == LogStatus::kOk);
  REQUIRE(rec.close() == LogStatus::kOk);
  // every file that was written reads back without a fatal status
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  std::size_t ok = 0;
  for (const auto& f : files) {
    LogReader r;
    REQUIRE(r.open(f) == ReadStatus::kOk);
    ok += read_all(r).size();
  }
  REQUIRE(ok == rec.stats().records_written);
  // an unusable directory is refused at open
  FlightRecorder rec2(g_ring, sizeof g_ring);
  RecorderConfig bad = cfg;
  bad.dir = "/proc/kestrel_no_such_dir";
  REQUIRE(rec2.open(bad) == LogStatus::kIoError);
}

TEST_CASE("producer and consumer threads: everything arrives in order", "[flightlog]") {
  const std::string dir = fresh_dir("threads");
  alignas(64) static std::uint8_t ring[1u << 14];
  FlightRecorder rec(ring, sizeof ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.sync_on_flush = false;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  constexpr int kN = 20000;
  std::atomic<bool> done{false};
  std::thread consumer([&] {
    while (!done.load()) rec.flush(2048);
  });
  int logged = 0;
  for (int i = 0; i < kN; ++i) {
    std::uint8_t p[40];
    for (int k = 0; k < 40; ++k) p[k] = static_cast<std::uint8_t>(i + k);
    const std::size_t len = static_cast<std::size_t>(i % 41);
    while (rec.log_record(0x400, i, p, len) != LogStatus::kOk) std::this_thread::yield();
    ++logged;
  }
  done = true;
  consumer.join();
  REQUIRE(rec.close() == LogStatus::kOk);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  LogReader r;
  REQUIRE(r.open(files[0]) == ReadStatus::kOk);
  const auto got = read_all(r);
  REQUIRE(static_cast<int>(got.size()) == logged);
  for (int i = 0; i < kN; ++i) {
    const Rec& g = got[static_cast<std::size_t>(i)];
    REQUIRE(g.t_ns == i);
    REQUIRE(g.payload.size() == static_cast<std::size_t>(i % 41));
    for (std::size_t k = 0; k < g.payload.size(); ++k) REQUIRE(g.payload[k] == static_cast<std::uint8_t>(i + static_cast<int>(k)));
  }
}

TEST_CASE("logging and flushing (with rotation) allocate nothing", "[flightlog]") {
  const std::string dir = fresh_dir("noalloc");
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.max_file_bytes = 20000;
  cfg.max_files = 2;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  static std::uint8_t img[64 * 48];
  FrameView f;
  f.width = 64;
  f.height = 48;
  f.stride = 64;
  f.y = img;
  ImuSample imu;
  RangeSample rs;
  const std::uint8_t bytes[16] = {};
  rec.flush(1u << 20);  // first file opened outside the guard
  kestrel::test::AllocGuard g;
  for (int i = 0; i < 50; ++i) {
    (void)rec.log_frame(i, f);
    (void)rec.log_imu(i, imu);
    (void)rec.log_range(i, rs);
    (void)rec.log_fcu_rx(i, bytes, sizeof bytes);
    (void)rec.log_fcu_tx(i, bytes, sizeof bytes);
    (void)rec.log_record(0x100, i, bytes, 8);
    (void)rec.flush(8192);
  }
  const auto n = g.count();
  g.disarm();
  REQUIRE(n == 0u);
  REQUIRE(rec.stats().files_opened > 2);  // rotation happened inside the guard
  REQUIRE(rec.close() == LogStatus::kOk);
}
