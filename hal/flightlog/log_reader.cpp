#include "hal/flightlog/log_reader.h"

#include <algorithm>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <sys/stat.h>

#include "hal/flightlog/crc32.h"

namespace kestrel::hal::flightlog {

ReadStatus LogReader::open(const std::string& path) {
  data_.clear();
  pos_ = 0;
  done_ = false;
  stats_ = {};
  error_.clear();
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error_ = "'" + path + "': cannot open the file";
    return ReadStatus::kIoError;
  }
  f.seekg(0, std::ios::end);
  const std::streamoff n = f.tellg();
  f.seekg(0, std::ios::beg);
  if (n < 0) {
    error_ = "'" + path + "': cannot read the file";
    return ReadStatus::kIoError;
  }
  data_.resize(static_cast<std::size_t>(n));
  if (n > 0 && !f.read(reinterpret_cast<char*>(data_.data()), n)) {
    error_ = "'" + path + "': read error";
    return ReadStatus::kIoError;
  }
  const ReadStatus s = parse_file_header();
  if (s != ReadStatus::kOk) error_ = "'" + path + "': " + to_string(s);
  return s;
}

ReadStatus LogReader::open_memory(const std::uint8_t* d, std::size_t n) {
  data_.assign(d, d + n);
  pos_ = 0;
  done_ = false;
  stats_ = {};
  error_.clear();
  return parse_file_header();
}

ReadStatus LogReader::parse_file_header() {
  const std::size_t n = data_.size();
  if (n < kFileHeaderBytes) {
    // A file cut short while its header was being written is a torn (empty) log; anything
    // else is not ours.
    // (n == 0: an empty file; memcmp must not see the null data() of an empty vector.)
    if (n > 0 && std::memcmp(data_.data(), kFileMagic, std::min<std::size_t>(n, 8)) != 0) return ReadStatus::kBadFileHeader;
    pos_ = 0;
    return ReadStatus::kOk;
  }
  if (std::memcmp(data_.data(), kFileMagic, 8) != 0) return ReadStatus::kBadFileHeader;
  const std::uint8_t* p = data_.data() + 8;
  header_.version = get<std::uint16_t>(p);
  const std::uint16_t hbytes = get<std::uint16_t>(p);
  header_.file_seq = get<std::uint32_t>(p);
  header_.session_id = get<std::uint64_t>(p);
  (void)get<std::uint32_t>(p);
  const std::uint32_t crc = get<std::uint32_t>(p);
  if (crc != crc32(data_.data(), kFileHeaderBytes - 4)) return ReadStatus::kBadFileHeader;
  if (header_.version != kFormatVersion || hbytes != kFileHeaderBytes) return ReadStatus::kUnsupportedVersion;
  pos_ = kFileHeaderBytes;
  return ReadStatus::kOk;
}

bool LogReader::header_ok(std::size_t pos, std::uint32_t& len) const {
  if (data_.size() - pos < kRecordHeaderBytes) return false;
  const std::uint8_t* p = data_.data() + pos;
  if (get<std::uint32_t>(p) != kRecordMagic) return false;
  std::uint32_t hcrc;
  std::memcpy(&hcrc, data_.data() + pos + kRecordHeaderBytes - 4, 4);
  if (hcrc != crc32(data_.data() + pos, kRecordHeaderBytes - 4)) return false;
  std::memcpy(&len, data_.data() + pos + 8, 4);
  return len <= kMaxPayloadBytes;
}

ReadStatus LogReader::next(RecordView& out) {
  out = RecordView{};
  const std::size_t n = data_.size();
  if (done_ || pos_ >= n) {
    done_ = true;
    return ReadStatus::kEnd;
  }
  out.offset = pos_;
  if (n < kFileHeaderBytes) {  // torn file header
    out.skipped_bytes = n;
    ++stats_.torn;
    stats_.skipped_bytes += n;
    pos_ = n;
    return ReadStatus::kTornTail;
  }
  std::uint32_t len = 0;
  if (header_ok(pos_, len)) {
    const std::uint64_t end = pos_ + kRecordHeaderBytes + static_cast<std::uint64_t>(len);
    if (end > n) {  // header intact, payload cut: the record being written at power loss
      out.skipped_bytes = n - pos_;
      ++stats_.torn;
      stats_.skipped_bytes += out.skipped_bytes;
      pos_ = n;
      return ReadStatus::kTornTail;
    }
    const std::uint8_t* h = data_.data() + pos_;
    const std::uint8_t* p = h + 4;
    out.type = get<std::uint16_t>(p);
    out.flags = get<std::uint16_t>(p);
    out.len = get<std::uint32_t>(p);
    out.t_ns = get<std::int64_t>(p);
    const std::uint32_t pcrc = get<std::uint32_t>(p);
    out.payload = h + kRecordHeaderBytes;
    if (pcrc != crc32(out.payload, out.len)) {
      out.skipped_bytes = end - pos_;
      out.payload = nullptr;
      out.len = 0;
      ++stats_.corrupt;
      stats_.skipped_bytes += out.skipped_bytes;
      pos_ = static_cast<std::size_t>(end);
      return ReadStatus::kCorrupt;
    }
    pos_ = static_cast<std::size_t>(end);
    ++stats_.ok;
    return ReadStatus::kOk;
  }
  // Damaged or cut header: resynchronise on the next valid record header.
  std::size_t q = pos_ + 1;
  const std::uint8_t m0 = static_cast<std::uint8_t>(kRecordMagic & 0xFFu);
  std::uint32_t dummy;
  while (q + kRecordHeaderBytes <= n) {
    const void* hit = std::memchr(data_.data() + q, m0, n - q);
    if (hit == nullptr) break;
    q = static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - data_.data());
    if (q + kRecordHeaderBytes > n) break;
    if (header_ok(q, dummy)) {
      out.skipped_bytes = q - pos_;
      ++stats_.corrupt;
      stats_.skipped_bytes += out.skipped_bytes;
      pos_ = q;
      return ReadStatus::kCorrupt;
    }
    ++q;
  }
  out.skipped_bytes = n - pos_;
  ++stats_.torn;
  stats_.skipped_bytes += out.skipped_bytes;
  pos_ = n;
  return ReadStatus::kTornTail;
}

bool list_log_files(const std::string& path, std::vector<std::string>& files, std::string& err) {
  files.clear();
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) {
    err = "'" + path + "': no such file or directory";
    return false;
  }
  if (!S_ISDIR(st.st_mode)) {
    files.push_back(path);
    return true;
  }
  DIR* d = ::opendir(path.c_str());
  if (d == nullptr) {
    err = "'" + path + "': cannot list the directory";
    return false;
  }
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() > 5 && name.compare(name.size() - 5, 5, ".klog") == 0) files.push_back(path + "/" + name);
  }
  ::closedir(d);
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    err = "'" + path + "': no .klog files in the directory";
    return false;
  }
  return true;
}

}  // namespace kestrel::hal::flightlog
