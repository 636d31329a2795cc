#include "hal/mavlink/parser.h"

#include <cstring>

#include "hal/mavlink/crc.h"

namespace kestrel::hal::mavlink {

void Parser::shadow(std::uint64_t end) {
  if (end > shadow_end_) shadow_end_ = end;
}

void Parser::reset() {
  base_ += n_;
  shadow_end_ = base_;
  n_ = 0;
  pos_ = 0;
  total_ = 0;
  info_ = nullptr;
  sources_ = {};
}

Parser::Step Parser::consume(std::size_t i) {
  const std::uint8_t b = buf_[i];
  if (i == 0) {
    if (b != kMagicV2 && b != kMagicV1) {
      ++stats_.garbage_bytes;
      return Step::kFail;
    }
    total_ = 0;
    info_ = nullptr;
    return Step::kMore;
  }
  const bool v2 = buf_[0] == kMagicV2;
  const std::size_t len = buf_[1];
  const std::size_t header = v2 ? kHeaderLenV2 : kHeaderLenV1;
  if (v2 && i == 2) {
    if ((b & ~kIflagSigned) != 0) {
      ++stats_.bad_header;
      return Step::kFail;
    }
    return Step::kMore;
  }
  if (i == header - 1) {  // last header byte: message id complete
    const std::uint32_t msgid =
        v2 ? (static_cast<std::uint32_t>(buf_[7]) | (static_cast<std::uint32_t>(buf_[8]) << 8) |
              (static_cast<std::uint32_t>(buf_[9]) << 16))
           : buf_[5];
    info_ = find_message(msgid);
    const bool is_signed = v2 && (buf_[2] & kIflagSigned) != 0;
    total_ = header + len + kChecksumLen + (is_signed ? kSignatureLen : 0);
    if (info_ == nullptr) {
      ++stats_.unknown_msgid;
      shadow(base_ + total_);
      return Step::kFail;
    }
    return Step::kMore;
  }
  if (i < header - 1) return Step::kMore;
  const std::size_t crc_hi = header + len + 1;
  if (i == crc_hi) {
    std::uint16_t crc = crc16_mcrf4xx(buf_.data() + 1, header - 1 + len);
    crc = crc_accumulate(info_->crc_extra, crc);
    const std::uint16_t got = static_cast<std::uint16_t>(buf_[header + len] | (buf_[crc_hi] << 8));
    if (crc != got) {
      ++stats_.bad_crc;
      return Step::kFail;
    }
  }
  return i + 1 == total_ ? Step::kDone : Step::kMore;
}

void Parser::resync() {
  std::size_t j = 1;
  while (j < n_ && buf_[j] != kMagicV2 && buf_[j] != kMagicV1) ++j;
  if (j < n_) {
    stats_.garbage_bytes += static_cast<std::uint32_t>(j - 1);
    std::memmove(buf_.data(), buf_.data() + j, n_ - j);
    n_ -= j;
    base_ += j;
  } else {
    stats_.garbage_bytes += static_cast<std::uint32_t>(n_ > 1 ? n_ - 1 : 0);
    base_ += n_;
    n_ = 0;
  }
  pos_ = 0;
}

void Parser::track_sequence() {
  Source* free_slot = nullptr;
  for (Source& s : sources_) {
    if (s.used && s.sysid == frame_.sysid && s.compid == frame_.compid) {
      stats_.dropped += static_cast<std::uint8_t>(frame_.seq - s.last_seq - 1);
      s.last_seq = frame_.seq;
      return;
    }
    if (!s.used && free_slot == nullptr) free_slot = &s;
  }
  if (free_slot != nullptr) {
    *free_slot = Source{frame_.sysid, frame_.compid, frame_.seq, true};
  }
}

void Parser::emit() {
  const bool v2 = buf_[0] == kMagicV2;
  const std::size_t header = v2 ? kHeaderLenV2 : kHeaderLenV1;
  frame_.version = v2 ? 2 : 1;
  frame_.len = buf_[1];
  if (v2) {
    frame_.incompat_flags = buf_[2];
    frame_.compat_flags = buf_[3];
    frame_.seq = buf_[4];
    frame_.sysid = buf_[5];
    frame_.compid = buf_[6];
  } else {
    frame_.incompat_flags = 0;
    frame_.compat_flags = 0;
    frame_.seq = buf_[2];
    frame_.sysid = buf_[3];
    frame_.compid = buf_[4];
  }
  frame_.msgid = info_->msgid;
  frame_.is_signed = v2 && (buf_[2] & kIflagSigned) != 0;
  frame_.payload.fill(0);
  // A payload longer than Kestrel's definition (newer extensions) is cut to what we know.
  const std::size_t keep = frame_.len < info_->max_len ? frame_.len : info_->max_len;
  std::memcpy(frame_.payload.data(), buf_.data() + header, keep);
  std::memcpy(frame_.raw.data(), buf_.data(), total_);
  frame_.raw_len = static_cast<std::uint16_t>(total_);
  ++stats_.good;
  track_sequence();
}

bool Parser::run() {
  while (pos_ < n_) {
    const Step s = consume(pos_);
    ++pos_;
    if (s == Step::kMore) continue;
    if (s == Step::kDone) {
      const bool nested = base_ + total_ <= shadow_end_;  // wholly inside a rejected frame
      if (nested) {
        ++stats_.nested;
      } else {
        emit();
      }
      const std::size_t used = pos_;
      std::memmove(buf_.data(), buf_.data() + used, n_ - used);
      n_ -= used;
      base_ += used;
      pos_ = 0;
      if (nested) continue;
      return true;
    }
    resync();
  }
  return false;
}

bool Parser::push(std::uint8_t b) {
  if (n_ == buf_.size()) {
    // Cannot happen (a candidate completes or fails by 280 bytes); stay defined anyway.
    resync();
    if (n_ == buf_.size()) {
      base_ += n_;
      n_ = 0;
    }
  }
  buf_[n_++] = b;
  return run();
}

bool Parser::poll() { return run(); }

}  // namespace kestrel::hal::mavlink
