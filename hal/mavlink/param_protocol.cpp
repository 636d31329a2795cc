#include "hal/mavlink/param_protocol.h"

#include <cstring>

namespace kestrel::hal::mavlink {

const char* to_string(ParamSetStatus s) {
  switch (s) {
    case ParamSetStatus::kOk: return "ok";
    case ParamSetStatus::kUnknown: return "unknown parameter";
    case ParamSetStatus::kOutOfRange: return "out of range";
    case ParamSetStatus::kReadOnly: return "read only";
  }
  return "?";
}

bool ParamServer::value_at(std::size_t i, ParamValue& out) const {
  if (i >= store_.count()) return false;
  out = ParamValue{};
  out.param_value = store_.value(i);
  out.param_count = static_cast<std::uint16_t>(store_.count());
  out.param_index = static_cast<std::uint16_t>(i);
  std::strncpy(out.param_id, store_.name(i), 16);
  out.param_id[16] = '\0';
  out.param_type = kMavParamTypeReal32;
  return true;
}

bool ParamServer::next_list_value(ParamValue& out) {
  if (!list_pending()) return false;
  return value_at(list_next_++, out);
}

bool ParamServer::read(const ParamRequestRead& r, ParamValue& out) const {
  if (r.param_index >= 0) return value_at(static_cast<std::size_t>(r.param_index), out);
  const int i = store_.find(r.param_id);
  return i >= 0 && value_at(static_cast<std::size_t>(i), out);
}

bool ParamServer::set(const ParamSet& s, ParamValue& out, ParamSetStatus& status) {
  const int i = store_.find(s.param_id);
  if (i < 0) {
    status = ParamSetStatus::kUnknown;
    return false;
  }
  status = store_.set(static_cast<std::size_t>(i), s.param_value);
  return value_at(static_cast<std::size_t>(i), out);
}

}  // namespace kestrel::hal::mavlink
