#include "hal/mavlink/message_table.h"

#include <array>

#include "hal/mavlink/messages.h"
#include "hal/mavlink/messages_gcs.h"
#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {
namespace {

// One row: id and payload lengths come from the message struct's field list, CRC_EXTRA and
// name from MAVLink common.xml (minimal.xml for HEARTBEAT).
template <typename M>
constexpr MessageInfo row(std::uint8_t crc_extra, const char* name) {
  constexpr wire::Sizer s = wire::layout<M>();
  static_assert(s.size_ordered, "base fields must be in wire order (largest type first)");
  static_assert(s.max_len <= 255 && s.min_len >= 1);
  return {M::kId, static_cast<std::uint8_t>(s.min_len), static_cast<std::uint8_t>(s.max_len),
          crc_extra, name};
}

constexpr std::array<MessageInfo, 23> kTable{{
    row<Heartbeat>(50, "HEARTBEAT"),
    row<SysStatus>(124, "SYS_STATUS"),
    row<SetMode>(89, "SET_MODE"),
    row<ParamRequestRead>(214, "PARAM_REQUEST_READ"),
    row<ParamRequestList>(159, "PARAM_REQUEST_LIST"),
    row<ParamValue>(220, "PARAM_VALUE"),
    row<ParamSet>(168, "PARAM_SET"),
    row<AttitudeMsg>(39, "ATTITUDE"),
    row<AttitudeQuaternion>(246, "ATTITUDE_QUATERNION"),
    row<LocalPositionNed>(185, "LOCAL_POSITION_NED"),
    row<GlobalPositionInt>(104, "GLOBAL_POSITION_INT"),
    row<CommandInt>(158, "COMMAND_INT"),
    row<CommandLong>(152, "COMMAND_LONG"),
    row<CommandAck>(143, "COMMAND_ACK"),
    row<SetPositionTargetLocalNed>(143, "SET_POSITION_TARGET_LOCAL_NED"),
    row<PositionTargetLocalNed>(140, "POSITION_TARGET_LOCAL_NED"),
    row<HighresImu>(93, "HIGHRES_IMU"),
    row<DistanceSensor>(85, "DISTANCE_SENSOR"),
    row<ExtendedSysState>(130, "EXTENDED_SYS_STATE"),
    row<DebugVect>(49, "DEBUG_VECT"),
    row<StatusText>(83, "STATUSTEXT"),
    row<CameraInformation>(92, "CAMERA_INFORMATION"),
    row<CameraTrackingImageStatus>(126, "CAMERA_TRACKING_IMAGE_STATUS"),
}};

constexpr bool sorted() {
  for (std::size_t i = 1; i < kTable.size(); ++i) {
    if (kTable[i - 1].msgid >= kTable[i].msgid) return false;
  }
  return true;
}
static_assert(sorted(), "message table must be sorted by msgid");

}  // namespace

const MessageInfo* find_message(std::uint32_t msgid) {
  std::size_t lo = 0, hi = kTable.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (kTable[mid].msgid == msgid) return &kTable[mid];
    if (kTable[mid].msgid < msgid) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return nullptr;
}

std::size_t message_count() { return kTable.size(); }
const MessageInfo& message_at(std::size_t i) { return kTable[i < kTable.size() ? i : 0]; }

}  // namespace kestrel::hal::mavlink
