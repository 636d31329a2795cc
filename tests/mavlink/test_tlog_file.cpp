// TlogFile: one new file per run named after its UTC start, never overwriting, rotated before
// it passes the size cap so that every file starts at a record; stamps are what the writer got.
#include <catch2/catch.hpp>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/tlog_file.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;

namespace {
std::vector<std::uint8_t> slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
std::string fresh_dir(const char* name) {
  const std::string d = std::string("/tmp/kestrel_tlog_") + name + "_" + std::to_string(::getpid());
  std::system(("rm -rf " + d).c_str());
  ::mkdir(d.c_str(), 0755);
  return d;
}
}  // namespace

TEST_CASE("tlog files: a new one per run, Unix-epoch names, rotation at the cap", "[tlog]") {
  const std::string dir = fresh_dir("rot");
  constexpr std::int64_t kStart = 1797595200;  // 2026-12-18T12:00:00Z
  LinkEncoder enc(1, 191);
  Heartbeat hb;
  std::uint8_t frame[kMaxFrameLen];
  const std::size_t n = enc.encode(hb, frame, sizeof frame);
  const std::uint64_t t_us = static_cast<std::uint64_t>(kStart) * 1000000 + 123;
  auto w = std::make_unique<TlogWriter>();

  TlogFile f;
  REQUIRE(f.open((dir + "/flight.tlog").c_str(), kStart, 1000));
  REQUIRE(std::string(f.path()) == dir + "/flight-20261218-120000.tlog");
  for (int k = 0; k < 10; ++k) {  // 10 flushes of 10 records (10 x (8 + n) bytes each)
    for (int i = 0; i < 10; ++i) REQUIRE(w->append(t_us + static_cast<std::uint64_t>(k), frame, n) == rt::Status::kOk);
    REQUIRE(f.flush(*w) == rt::Status::kOk);
    REQUIRE(w->size() == 0);
  }
  const std::size_t per_flush = 10 * (8 + n);
  const std::size_t per_file = 1000 / per_flush;  // flushes that fit under the cap
  REQUIRE(f.files() == (10 + per_file - 1) / per_file);
  f.close();
  // Every file on its own: whole records, epoch stamps, none above the cap.
  std::size_t records = 0;
  for (std::uint32_t i = 1; i <= 10 / per_file + 1; ++i) {
    char p[256];
    if (i == 1) {
      std::snprintf(p, sizeof p, "%s/flight-20261218-120000.tlog", dir.c_str());
    } else {
      std::snprintf(p, sizeof p, "%s/flight-20261218-120000-%u.tlog", dir.c_str(), i);
    }
    const auto bytes = slurp(p);
    if (bytes.empty()) continue;
    REQUIRE(bytes.size() <= 1000);
    TlogReader rd(bytes.data(), bytes.size());
    TlogRecord rec;
    while (rd.next(rec) == rt::Status::kOk) {
      REQUIRE(rec.t_us / 1000000 == static_cast<std::uint64_t>(kStart));
      ++records;
    }
    REQUIRE(rd.offset() == bytes.size());
  }
  REQUIRE(records == 100);
  // A second run in the same second gets a name of its own: nothing is overwritten or appended.
  TlogFile g;
  REQUIRE(g.open((dir + "/flight").c_str(), kStart, 1000));
  REQUIRE(std::string(g.path()) != dir + "/flight-20261218-120000.tlog");
  REQUIRE(slurp(dir + "/flight-20261218-120000.tlog").size() > 0);
  // Unwritable place: a status, not a crash.
  TlogFile h;
  REQUIRE_FALSE(h.open("/nonexistent/dir/x.tlog", kStart, 1000));
  REQUIRE(h.flush(*w) == rt::Status::kIoError);
}
