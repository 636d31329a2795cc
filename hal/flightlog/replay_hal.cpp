#include "hal/flightlog/replay_hal.h"

#include <cstring>

namespace kestrel::hal::flightlog {

// ------------------------------------------------------------------ LogSequence ---------
bool LogSequence::open(const std::string& path, std::string& err) {
  files_.clear();
  headers_.clear();
  index_ = 0;
  file_open_ = false;
  done_ = {};
  error_.clear();
  if (!list_log_files(path, files_, err)) return false;
  // Check every file's header up front so that a wrong file is reported before the run.
  for (const std::string& f : files_) {
    LogReader r;
    const ReadStatus s = r.open(f);
    if (s != ReadStatus::kOk) {
      err = r.error();
      return false;
    }
  }
  return true;
}

ReadStatus LogSequence::next(RecordView& out) {
  for (;;) {
    if (!file_open_) {
      if (index_ >= files_.size()) return ReadStatus::kEnd;
      const ReadStatus s = reader_.open(files_[index_]);
      if (s != ReadStatus::kOk) {
        error_ = reader_.error();
        index_ = files_.size();
        return s;
      }
      file_open_ = true;
      headers_.push_back(reader_.header());
    }
    const ReadStatus s = reader_.next(out);
    if (s != ReadStatus::kEnd) return s;
    const ReaderStats& st = reader_.stats();
    done_.ok += st.ok;
    done_.corrupt += st.corrupt;
    done_.torn += st.torn;
    done_.skipped_bytes += st.skipped_bytes;
    file_open_ = false;
    ++index_;
  }
}

ReaderStats LogSequence::stats() const {
  ReaderStats s = done_;
  if (file_open_) {
    s.ok += reader_.stats().ok;
    s.corrupt += reader_.stats().corrupt;
    s.torn += reader_.stats().torn;
    s.skipped_bytes += reader_.stats().skipped_bytes;
  }
  return s;
}

// ------------------------------------------------------------------ fakes ---------------
void ReplayCamera::set_frame(const FrameHeaderPayload& h, const std::uint8_t* planes, std::size_t n) {
  if (planes_.size() < n) planes_.resize(n);
  std::memcpy(planes_.data(), planes, n);
  frame_ = h;
  have_frame_ = true;
  delivered_ = false;
}

CameraStatus ReplayCamera::grab(FrameBuffer& out, std::int64_t timeout_ns) {
  if (have_frame_ && !delivered_) {
    if (!out.fits(frame_.width, frame_.height, frame_.chroma)) return CameraStatus::kBufferTooSmall;
    out.layout(frame_.width, frame_.height, frame_.chroma);
    const std::size_t luma = static_cast<std::size_t>(frame_.width) * static_cast<std::size_t>(frame_.height);
    std::memcpy(out.y_mut(), planes_.data(), luma);
    const ChromaLayout got = out.view().chroma;
    if (got != ChromaLayout::kNone) {
      const std::size_t chroma = FrameBuffer::bytes_for(frame_.width, frame_.height, got) - luma;
      std::memcpy(out.y_mut() + luma, planes_.data() + luma, chroma);
    }
    out.stamp(frame_.t_ns, frame_.frame_counter);
    delivered_ = true;
    return CameraStatus::kOk;
  }
  if (have_event_) {
    have_event_ = false;
    return event_;
  }
  if (ended_) return CameraStatus::kEndOfStream;
  return timeout_ns > 0 ? CameraStatus::kTimeout : CameraStatus::kNoFrame;
}

void ReplayFcuLink::push_rx(const std::uint8_t* p, std::size_t n) {
  std::uint32_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (rx_size_ == rx_.size()) {
      ++rx_dropped_;
      continue;
    }
    rx_[(rx_head_ + rx_size_) % rx_.size()] = p[i];
    ++rx_size_;
    ++kept;
  }
  if (kept > 0) reads_.push_back(kept);
}

LinkStatus ReplayFcuLink::read(std::uint8_t* buf, std::size_t cap, std::size_t& n) {
  n = 0;
  // One live read at a time: its bytes, never more (a datagram, or what the UART had then).
  const std::size_t want = read_head_ < reads_.size() ? reads_[read_head_] : 0;
  while (n < cap && n < want && rx_size_ > 0) {
    buf[n++] = rx_[rx_head_];
    rx_head_ = (rx_head_ + 1) % rx_.size();
    --rx_size_;
  }
  if (n > 0) {
    reads_[read_head_] -= static_cast<std::uint32_t>(n);
    if (reads_[read_head_] == 0 && ++read_head_ == reads_.size()) {
      reads_.clear();
      read_head_ = 0;
    }
  }
  if (n == 0 && ended_) return LinkStatus::kClosed;
  return LinkStatus::kOk;
}

LinkStatus ReplayFcuLink::write(const std::uint8_t* buf, std::size_t len, std::size_t& n) {
  n = 0;
  if (accept_head_ >= accept_.size()) return ended_ ? LinkStatus::kClosed : LinkStatus::kWouldBlock;
  const std::size_t k = accept_[accept_head_++];
  n = len < k ? len : k;
  tx_.insert(tx_.end(), buf, buf + n);
  return LinkStatus::kOk;
}

// ------------------------------------------------------------------ ReplayHal -----------
bool ReplayHal::open(const std::string& log_path, std::string& err) {
  if (!seq_.open(log_path, err)) return false;
  have_pending_ = false;
  ended_ = false;
  return true;
}

bool ReplayHal::peek() {
  while (!have_pending_ && !ended_) {
    const ReadStatus s = seq_.next(pending_);
    if (s == ReadStatus::kOk) {
      have_pending_ = true;
    } else if (s == ReadStatus::kCorrupt || s == ReadStatus::kTornTail) {
      continue;  // counted in log_stats()
    } else {
      ended_ = true;
      camera_.ended_ = true;
      fcu_.ended_ = true;
      gcs_.ended_ = true;
    }
  }
  return have_pending_;
}

bool ReplayHal::next_time(std::int64_t& t_ns) {
  if (!peek()) return false;
  t_ns = pending_.t_ns;
  return true;
}

bool ReplayHal::at_end() { return !peek(); }

std::size_t ReplayHal::advance_to(std::int64_t t_ns) {
  std::size_t n = 0;
  while (peek() && pending_.t_ns <= t_ns) {
    apply(pending_);
    have_pending_ = false;
    ++n;
  }
  (void)peek();  // so that the fakes know about the end as soon as the last record is applied
  return n;
}

void ReplayHal::apply(const RecordView& v) {
  switch (static_cast<RecordType>(v.type)) {
    case RecordType::kSessionInfo:
      if (session_info_.empty()) session_info_.assign(reinterpret_cast<const char*>(v.payload), v.len);
      break;
    case RecordType::kCameraInfo: {
      CameraInfo ci;
      if (decode_camera_info(v.payload, v.len, ci)) camera_.info_ = ci;
      else ++bad_payloads_;
      break;
    }
    case RecordType::kFrame: {
      FrameHeaderPayload h;
      if (decode_frame_header(v.payload, v.len, h) &&
          v.len == kFrameHeaderBytes + frame_plane_bytes(h.width, h.height, h.chroma)) {
        camera_.set_frame(h, v.payload + kFrameHeaderBytes, v.len - kFrameHeaderBytes);
        ++frames_;
      } else {
        ++bad_payloads_;
      }
      break;
    }
    case RecordType::kFrameDecimated:
      ++frames_missing_;
      break;
    case RecordType::kCameraEvent: {
      CameraEventPayload e;
      if (decode_camera_event(v.payload, v.len, e)) {
        camera_.have_event_ = true;
        camera_.event_ = e.status;
      } else {
        ++bad_payloads_;
      }
      break;
    }
    case RecordType::kImu: {
      ImuSample s;
      if (decode_imu(v.payload, v.len, s)) {
        imu_.s_ = s;
        imu_.have_ = true;
      } else {
        ++bad_payloads_;
      }
      break;
    }
    case RecordType::kRange: {
      RangeSample s;
      if (decode_range(v.payload, v.len, s)) {
        range_.s_ = s;
        range_.have_ = true;
      } else {
        ++bad_payloads_;
      }
      break;
    }
    case RecordType::kFcuRx:
      fcu_.push_rx(v.payload, v.len);
      break;
    case RecordType::kFcuTx:
      fcu_tx_.insert(fcu_tx_.end(), v.payload, v.payload + v.len);
      fcu_.accept_.push_back(v.len);
      break;
    case RecordType::kGcsRx:
      gcs_.push_rx(v.payload, v.len);
      break;
    case RecordType::kGcsTx:
      gcs_tx_.insert(gcs_tx_.end(), v.payload, v.payload + v.len);
      gcs_.accept_.push_back(v.len);
      break;
    default:
      if (v.type >= to_u16(RecordType::kAppFirst) && app_hook_ != nullptr) app_hook_(app_hook_ctx_, v);
      if (v.type >= to_u16(RecordType::kAppFirst))
        outputs_.push_back(RecordedOutput{v.type, v.t_ns, std::vector<std::uint8_t>(v.payload, v.payload + v.len)});
      break;
  }
}

}  // namespace kestrel::hal::flightlog
