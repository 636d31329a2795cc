#include "hal/flightlog/log_writer.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hal/flightlog/crc32.h"

namespace kestrel::hal::flightlog {

namespace {
void put_ring_header(std::uint8_t* h, std::uint16_t type, std::uint32_t len, std::int64_t t_ns) {
  std::uint8_t* p = h;
  put<std::uint16_t>(p, type);
  put<std::uint16_t>(p, 0);
  put<std::uint32_t>(p, len);
  put<std::int64_t>(p, t_ns);
}

bool parse_seq(const char* name, const char* prefix, std::uint32_t& seq) {
  const std::size_t pl = std::strlen(prefix);
  if (std::strncmp(name, prefix, pl) != 0 || name[pl] != '_') return false;
  const char* d = name + pl + 1;
  std::uint32_t v = 0;
  int n = 0;
  while (*d >= '0' && *d <= '9' && n < 9) {
    v = v * 10 + static_cast<std::uint32_t>(*d - '0');
    ++d;
    ++n;
  }
  if (n != 6 || std::strcmp(d, ".klog") != 0) return false;
  seq = v;
  return true;
}
}  // namespace

FlightRecorder::~FlightRecorder() { close_file(); }

void FlightRecorder::make_path(std::uint32_t seq, char* out) const {
  std::snprintf(out, kPathMax + 96, "%s/%s_%06u.klog", dir_, prefix_, static_cast<unsigned>(seq));
}

LogStatus FlightRecorder::open(const RecorderConfig& cfg) {
  if (open_) return LogStatus::kInvalidArgument;
  if (!ring_.valid() || cfg.dir == nullptr || cfg.prefix == nullptr || cfg.prefix[0] == '\0' ||
      std::strlen(cfg.dir) >= kPathMax - 1 || std::strlen(cfg.prefix) >= sizeof prefix_ || cfg.max_files == 0 ||
      cfg.max_file_bytes < kFileHeaderBytes + kRecordHeaderBytes || std::strchr(cfg.prefix, '/') != nullptr)
    return LogStatus::kInvalidArgument;
  cfg_ = cfg;
  std::snprintf(dir_, sizeof dir_, "%s", cfg.dir);
  std::snprintf(prefix_, sizeof prefix_, "%s", cfg.prefix);
  if (::mkdir(dir_, 0755) != 0 && errno != EEXIST) {
    io_errors_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kIoError;
  }
  DIR* d = ::opendir(dir_);
  if (d == nullptr) {
    io_errors_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kIoError;
  }
  // Continue numbering after the newest existing file; delete what falls out of max_files.
  std::uint32_t max_seq = 0;
  bool any = false;
  while (const dirent* e = ::readdir(d)) {
    std::uint32_t s;
    if (parse_seq(e->d_name, prefix_, s)) {
      any = true;
      if (s > max_seq) max_seq = s;
    }
  }
  ::closedir(d);
  seq_ = any ? max_seq + 1 : 0;
  first_seq_ = seq_;
  if (any && seq_ >= cfg_.max_files) {
    char p[kPathMax + 96];
    const std::uint32_t last = seq_ - cfg_.max_files;  // delete seq <= last
    const std::uint32_t first = last > 100000 ? last - 100000 : 0;  // bounded scan
    for (std::uint32_t s = first; s <= last; ++s) {
      make_path(s, p);
      if (::unlink(p) == 0) files_deleted_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  open_ = true;
  return LogStatus::kOk;
}

LogStatus FlightRecorder::commit_record(std::uint16_t type, std::int64_t t_ns, const void* a, std::size_t na,
                                        const void* b, std::size_t nb) {
  if (!open_) return LogStatus::kNotOpen;
  const std::size_t len = na + nb;
  if (len > kMaxPayloadBytes || len + kRingHeaderBytes > ring_.capacity()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kTooLarge;
  }
  if (!ring_.begin(kRingHeaderBytes + len)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kDropped;
  }
  std::uint8_t h[kRingHeaderBytes];
  put_ring_header(h, type, static_cast<std::uint32_t>(len), t_ns);
  ring_.append(h, sizeof h);
  if (na) ring_.append(a, na);
  if (nb) ring_.append(b, nb);
  ring_.commit();
  logged_.fetch_add(1, std::memory_order_relaxed);
  return LogStatus::kOk;
}

LogStatus FlightRecorder::log_record(std::uint16_t type, std::int64_t t_ns, const void* payload, std::size_t n) {
  if (n > 0 && payload == nullptr) return LogStatus::kInvalidArgument;
  return commit_record(type, t_ns, payload, n, nullptr, 0);
}

LogStatus FlightRecorder::log_camera_info(std::int64_t t_ns, const CameraInfo& info) {
  std::uint8_t b[kCameraInfoBytes];
  return commit_record(to_u16(RecordType::kCameraInfo), t_ns, b, encode_camera_info(info, b), nullptr, 0);
}

LogStatus FlightRecorder::log_camera_event(std::int64_t t_ns, CameraStatus status) {
  std::uint8_t b[kCameraEventBytes];
  return commit_record(to_u16(RecordType::kCameraEvent), t_ns, b, encode_camera_event({status}, b), nullptr, 0);
}

LogStatus FlightRecorder::log_imu(std::int64_t t_ns, const ImuSample& s) {
  std::uint8_t b[kImuBytes];
  return commit_record(to_u16(RecordType::kImu), t_ns, b, encode_imu(s, b), nullptr, 0);
}

LogStatus FlightRecorder::log_range(std::int64_t t_ns, const RangeSample& s) {
  std::uint8_t b[kRangeBytes];
  return commit_record(to_u16(RecordType::kRange), t_ns, b, encode_range(s, b), nullptr, 0);
}

LogStatus FlightRecorder::log_bytes(RecordType type, std::int64_t t_ns, const std::uint8_t* data, std::size_t n) {
  if (n > 0 && data == nullptr) return LogStatus::kInvalidArgument;
  return commit_record(to_u16(type), t_ns, data, n, nullptr, 0);
}

LogStatus FlightRecorder::log_fcu_rx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n) {
  return log_bytes(RecordType::kFcuRx, t_ns, data, n);
}

LogStatus FlightRecorder::log_fcu_tx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n) {
  return log_bytes(RecordType::kFcuTx, t_ns, data, n);
}

LogStatus FlightRecorder::log_gcs_rx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n) {
  return log_bytes(RecordType::kGcsRx, t_ns, data, n);
}

LogStatus FlightRecorder::log_gcs_tx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n) {
  return log_bytes(RecordType::kGcsTx, t_ns, data, n);
}

LogStatus FlightRecorder::log_frame(std::int64_t t_ns, const FrameView& f) {
  if (!open_) return LogStatus::kNotOpen;
  if (!f.valid()) return LogStatus::kInvalidArgument;
  frames_seen_.fetch_add(1, std::memory_order_relaxed);
  FrameHeaderPayload fh;
  fh.width = f.width;
  fh.height = f.height;
  fh.frame_counter = f.frame_counter;
  fh.t_ns = f.t_ns;
  const bool colour = cfg_.frame_colour && f.chroma != ChromaLayout::kNone && f.u != nullptr &&
                      (f.chroma == ChromaLayout::kNv12 || f.v != nullptr);
  fh.chroma = colour ? f.chroma : ChromaLayout::kNone;
  std::uint8_t hb[kFrameHeaderBytes];
  const std::uint64_t idx = frame_index_++;
  if (cfg_.frame_decimation == 0 || idx % cfg_.frame_decimation != 0) {
    const LogStatus s = commit_record(to_u16(RecordType::kFrameDecimated), t_ns, hb, encode_frame_header(fh, hb),
                                      nullptr, 0);
    return s == LogStatus::kOk ? LogStatus::kSkipped : s;
  }
  const std::size_t len = kFrameHeaderBytes + frame_plane_bytes(f.width, f.height, fh.chroma);
  if (len > kMaxPayloadBytes || len + kRingHeaderBytes > ring_.capacity()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kTooLarge;
  }
  if (!ring_.begin(kRingHeaderBytes + len)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return LogStatus::kDropped;
  }
  std::uint8_t h[kRingHeaderBytes];
  put_ring_header(h, to_u16(RecordType::kFrame), static_cast<std::uint32_t>(len), t_ns);
  ring_.append(h, sizeof h);
  ring_.append(hb, encode_frame_header(fh, hb));
  for (std::int32_t r = 0; r < f.height; ++r)
    ring_.append(f.y + static_cast<std::size_t>(r) * static_cast<std::size_t>(f.stride), static_cast<std::size_t>(f.width));
  if (colour) {
    const std::int32_t cw = (f.width + 1) / 2, ch = (f.height + 1) / 2;
    if (fh.chroma == ChromaLayout::kI420) {
      for (const std::uint8_t* plane : {f.u, f.v})
        for (std::int32_t r = 0; r < ch; ++r)
          ring_.append(plane + static_cast<std::size_t>(r) * static_cast<std::size_t>(f.chroma_stride),
                       static_cast<std::size_t>(cw));
    } else {
      for (std::int32_t r = 0; r < ch; ++r)
        ring_.append(f.u + static_cast<std::size_t>(r) * static_cast<std::size_t>(f.chroma_stride),
                     static_cast<std::size_t>(2 * cw));
    }
  }
  ring_.commit();
  logged_.fetch_add(1, std::memory_order_relaxed);
  frames_stored_.fetch_add(1, std::memory_order_relaxed);
  return LogStatus::kOk;
}

// ------------------------------------------------------------------- consumer side --------

bool FlightRecorder::write_all(const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      io_errors_.fetch_add(1, std::memory_order_relaxed);
      close_file();
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    file_bytes_ += static_cast<std::uint64_t>(w);
    bytes_.fetch_add(static_cast<std::uint64_t>(w), std::memory_order_relaxed);
  }
  return true;
}

void FlightRecorder::close_file() {
  if (fd_ >= 0) {
    if (cfg_.sync_on_flush) (void)::fdatasync(fd_);
    ::close(fd_);
    fd_ = -1;
  }
}

bool FlightRecorder::open_next_file() {
  close_file();
  make_path(seq_, path_);
  fd_ = ::open(path_, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    io_errors_.fetch_add(1, std::memory_order_relaxed);
    path_[0] = '\0';
    ++seq_;
    return false;
  }
  files_opened_.fetch_add(1, std::memory_order_relaxed);
  if (seq_ >= cfg_.max_files) {
    char old[kPathMax + 96];
    make_path(seq_ - cfg_.max_files, old);
    if (::unlink(old) == 0) files_deleted_.fetch_add(1, std::memory_order_relaxed);
  }
  file_bytes_ = 0;
  std::uint8_t h[kFileHeaderBytes];
  std::uint8_t* p = h;
  std::memcpy(p, kFileMagic, 8);
  p += 8;
  put<std::uint16_t>(p, kFormatVersion);
  put<std::uint16_t>(p, static_cast<std::uint16_t>(kFileHeaderBytes));
  put<std::uint32_t>(p, seq_);
  put<std::uint64_t>(p, cfg_.session_id);
  put<std::uint32_t>(p, 0);
  put<std::uint32_t>(p, crc32(h, kFileHeaderBytes - 4));
  const bool first = seq_ == first_seq_;
  ++seq_;
  if (!write_all(h, sizeof h)) return false;
  if (!first && preamble_set_.load(std::memory_order_acquire) && !write_preamble()) return false;
  file_start_bytes_ = file_bytes_;
  return true;
}

LogStatus FlightRecorder::set_file_preamble(std::uint16_t type, std::int64_t t_ns, const void* payload, std::size_t n) {
  if (preamble_set_.load(std::memory_order_acquire)) return LogStatus::kInvalidArgument;  // once
  if (n > preamble_.size() || (n > 0 && payload == nullptr)) return LogStatus::kTooLarge;
  if (n > 0) std::memcpy(preamble_.data(), payload, n);
  preamble_len_ = n;
  preamble_type_ = type;
  preamble_t_ns_ = t_ns;
  preamble_set_.store(true, std::memory_order_release);
  return LogStatus::kOk;
}

bool FlightRecorder::write_preamble() {
  std::uint8_t dh[kRecordHeaderBytes];
  std::uint8_t* p = dh;
  put<std::uint32_t>(p, kRecordMagic);
  put<std::uint16_t>(p, preamble_type_);
  put<std::uint16_t>(p, kRecordFlagPreamble);
  put<std::uint32_t>(p, static_cast<std::uint32_t>(preamble_len_));
  put<std::int64_t>(p, preamble_t_ns_);
  put<std::uint32_t>(p, crc32(preamble_.data(), preamble_len_));
  put<std::uint32_t>(p, crc32(dh, kRecordHeaderBytes - 4));
  return write_all(dh, sizeof dh) && write_all(preamble_.data(), preamble_len_);
}

FlushResult FlightRecorder::flush(std::size_t max_bytes) {
  FlushResult r;
  if (!open_) {
    r.status = LogStatus::kNotOpen;
    return r;
  }
  std::size_t budget = max_bytes;
  while (budget > 0) {
    if (rec_remaining_ == 0) {
      // At a record boundary: take the next committed record, if any.
      if (ring_.readable() < kRingHeaderBytes) break;
      std::uint8_t rh[kRingHeaderBytes];
      ring_.copy_out(0, rh, sizeof rh);
      const std::uint8_t* q = rh;
      const std::uint16_t type = get<std::uint16_t>(q);
      (void)get<std::uint16_t>(q);
      const std::uint32_t len = get<std::uint32_t>(q);
      const std::int64_t t_ns = get<std::int64_t>(q);
      // CRC of the payload, in place in the ring (one pass, bounded by the record size).
      std::uint32_t c = kCrc32Init;
      for (std::size_t off = 0; off < len;) {
        const std::uint8_t* sp = nullptr;
        const std::size_t k = ring_.span(kRingHeaderBytes + off, len - off, sp);
        c = crc32_update(c, sp, k);
        off += k;
      }
      std::uint8_t dh[kRecordHeaderBytes];
      std::uint8_t* p = dh;
      put<std::uint32_t>(p, kRecordMagic);
      put<std::uint16_t>(p, type);
      put<std::uint16_t>(p, 0);
      put<std::uint32_t>(p, len);
      put<std::int64_t>(p, t_ns);
      put<std::uint32_t>(p, crc32_final(c));
      put<std::uint32_t>(p, crc32(dh, kRecordHeaderBytes - 4));
      ring_.consume(kRingHeaderBytes);
      rec_remaining_ = len;
      rec_discard_ = false;
      const std::uint64_t need = kRecordHeaderBytes + static_cast<std::uint64_t>(len);
      if (fd_ >= 0 && file_bytes_ > file_start_bytes_ && file_bytes_ + need > cfg_.max_file_bytes) close_file();
      if (fd_ < 0 && !open_next_file()) rec_discard_ = true;
      if (!rec_discard_ && !write_all(dh, sizeof dh)) rec_discard_ = true;
      if (rec_discard_) {
        lost_io_.fetch_add(1, std::memory_order_relaxed);
        r.status = LogStatus::kIoError;
      }
      r.bytes += sizeof dh;
      budget = budget > sizeof dh ? budget - sizeof dh : 0;
      if (len == 0) {
        if (!rec_discard_) {
          written_.fetch_add(1, std::memory_order_relaxed);
          ++r.records;
        }
        continue;
      }
      if (budget == 0) break;
    }
    const std::uint8_t* sp = nullptr;
    const std::size_t k = ring_.span(0, rec_remaining_ < budget ? rec_remaining_ : budget, sp);
    if (k == 0) break;  // cannot happen: a record is committed whole
    if (!rec_discard_ && !write_all(sp, k)) {
      rec_discard_ = true;
      lost_io_.fetch_add(1, std::memory_order_relaxed);
      r.status = LogStatus::kIoError;
    }
    ring_.consume(k);
    rec_remaining_ -= k;
    budget -= k;
    r.bytes += k;
    if (rec_remaining_ == 0 && !rec_discard_) {
      written_.fetch_add(1, std::memory_order_relaxed);
      ++r.records;
    }
  }
  if (r.bytes > 0 && fd_ >= 0 && cfg_.sync_on_flush) {
    if (::fdatasync(fd_) != 0 && errno != EINVAL && errno != EROFS) {
      io_errors_.fetch_add(1, std::memory_order_relaxed);
      r.status = LogStatus::kIoError;
    }
  }
  r.more = rec_remaining_ > 0 || ring_.readable() > 0;
  return r;
}

LogStatus FlightRecorder::close() {
  if (!open_) return LogStatus::kNotOpen;
  LogStatus st = LogStatus::kOk;
  for (;;) {
    const FlushResult r = flush(1u << 20);
    if (r.status != LogStatus::kOk) st = r.status;
    if (!r.more) break;
  }
  close_file();
  path_[0] = '\0';
  open_ = false;
  return st;
}

RecorderStats FlightRecorder::stats() const {
  RecorderStats s;
  s.records_logged = logged_.load(std::memory_order_relaxed);
  s.records_dropped = dropped_.load(std::memory_order_relaxed);
  s.records_written = written_.load(std::memory_order_relaxed);
  s.records_lost_io = lost_io_.load(std::memory_order_relaxed);
  s.bytes_written = bytes_.load(std::memory_order_relaxed);
  s.files_opened = files_opened_.load(std::memory_order_relaxed);
  s.files_deleted = files_deleted_.load(std::memory_order_relaxed);
  s.io_errors = io_errors_.load(std::memory_order_relaxed);
  s.frames_seen = frames_seen_.load(std::memory_order_relaxed);
  s.frames_stored = frames_stored_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace kestrel::hal::flightlog
