// The MAVLink parameter protocol (PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET ->
// PARAM_VALUE) over any parameter table behind the small ParamStore interface: count, name and
// value by index, find by name, set with a range check. All values travel as MAV_PARAM_TYPE_REAL32.
// PARAM_SET answers with PARAM_VALUE carrying the value in force afterwards (the old one if the
// set was refused, which is how a GCS learns of the refusal); a list request streams every
// parameter with its index and the count, paced by the caller (next_list_value()). The store
// decides when a value takes effect (e.g. at a safe point of the control cycle). No heap.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hal/mavlink/messages_gcs.h"

namespace kestrel::hal::mavlink {

enum class ParamSetStatus : std::uint8_t { kOk = 0, kUnknown, kOutOfRange, kReadOnly };
const char* to_string(ParamSetStatus s);

class ParamStore {
 public:
  virtual ~ParamStore() = default;
  virtual std::size_t count() const = 0;
  // Name (<= 16 characters, NUL-terminated) and current value of parameter i < count().
  virtual const char* name(std::size_t i) const = 0;
  virtual float value(std::size_t i) const = 0;
  // Index of the parameter called `name` (exact, case-sensitive), or -1.
  virtual int find(const char* name) const = 0;
  // Range-checked; kOk: value() returns it from now on.
  virtual ParamSetStatus set(std::size_t i, float v) = 0;
};

class ParamServer {
 public:
  explicit ParamServer(ParamStore& store) : store_(store) {}

  void request_list() { list_next_ = 0; }
  bool list_pending() const { return list_next_ < store_.count(); }
  // The next PARAM_VALUE of a list request in progress; false when done.
  bool next_list_value(ParamValue& out);
  // PARAM_REQUEST_READ: by index (>= 0) or by id; false: no such parameter (no answer).
  bool read(const ParamRequestRead& r, ParamValue& out) const;
  // PARAM_SET: applied through the store; `out` echoes the value in force. false: unknown id.
  bool set(const ParamSet& s, ParamValue& out, ParamSetStatus& status);
  const ParamStore& store() const { return store_; }

 private:
  bool value_at(std::size_t i, ParamValue& out) const;
  ParamStore& store_;
  std::size_t list_next_ = static_cast<std::size_t>(-1);
};

}  // namespace kestrel::hal::mavlink
