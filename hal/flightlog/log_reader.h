// Flight-log reader: iterates the records of one log file (format: log_format.h) and reports a
// status for each step instead of failing: kOk (a record whose CRCs check), kCorrupt (bytes
// skipped: a record with a bad payload CRC, skipped whole, or damaged bytes skipped up to the
// next valid record header), kTornTail (the rest of the file is not a whole record: power loss
// while writing; reading ends there), kEnd. Only a file that is not a Kestrel log at all
// (kBadFileHeader) or of a newer version (kUnsupportedVersion) is refused at open().
// Host/init-time code: open() reads the whole file into memory (files are bounded by the
// recorder's max_file_bytes); next() does not allocate. list_log_files() finds a log's files.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/flightlog/log_format.h"

namespace kestrel::hal::flightlog {

enum class ReadStatus : std::uint8_t {
  kOk = 0,
  kEnd,
  kTornTail,
  kCorrupt,
  kBadFileHeader,
  kUnsupportedVersion,
  kIoError,
};

constexpr const char* to_string(ReadStatus s) {
  switch (s) {
    case ReadStatus::kOk: return "ok";
    case ReadStatus::kEnd: return "end";
    case ReadStatus::kTornTail: return "torn tail (incomplete last record skipped)";
    case ReadStatus::kCorrupt: return "corrupt bytes skipped";
    case ReadStatus::kBadFileHeader: return "not a Kestrel flight log (bad file header)";
    case ReadStatus::kUnsupportedVersion: return "unsupported flight-log version";
    case ReadStatus::kIoError: return "i/o error";
  }
  return "?";
}

struct FileHeader {
  std::uint16_t version = 0;
  std::uint32_t file_seq = 0;
  std::uint64_t session_id = 0;
};

struct RecordView {
  std::uint16_t type = 0;
  std::uint16_t flags = 0;  // kRecordFlag*
  std::int64_t t_ns = 0;
  const std::uint8_t* payload = nullptr;  // valid until the reader is reopened or destroyed
  std::uint32_t len = 0;
  std::uint64_t offset = 0;          // file offset of the record (or of the skipped bytes)
  std::uint64_t skipped_bytes = 0;   // kCorrupt / kTornTail: bytes skipped
};

struct ReaderStats {
  std::uint64_t ok = 0, corrupt = 0, torn = 0, skipped_bytes = 0;
};

class LogReader {
 public:
  ReadStatus open(const std::string& path);
  ReadStatus open_memory(const std::uint8_t* data, std::size_t n);  // copies
  ReadStatus next(RecordView& out);
  const FileHeader& header() const { return header_; }
  const ReaderStats& stats() const { return stats_; }
  const std::string& error() const { return error_; }

 private:
  ReadStatus parse_file_header();
  bool header_ok(std::size_t pos, std::uint32_t& len) const;
  std::vector<std::uint8_t> data_;
  std::size_t pos_ = 0;
  bool done_ = false;
  FileHeader header_{};
  ReaderStats stats_{};
  std::string error_;
};

// The files of a log: `path` a file -> just it; a directory -> its *.klog files in name
// (= sequence) order. False + message if there is none.
bool list_log_files(const std::string& path, std::vector<std::string>& files, std::string& err);

}  // namespace kestrel::hal::flightlog
