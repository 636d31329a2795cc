#include "hal/mavlink/message_table.h"

#include <array>

namespace kestrel::hal::mavlink {
namespace {

// Lengths and CRC_EXTRA from MAVLink common.xml (minimal.xml for HEARTBEAT).
constexpr std::array<MessageInfo, 23> kTable{{
    {0, 9, 9, 50, "HEARTBEAT"},
    {1, 31, 43, 124, "SYS_STATUS"},
    {11, 6, 6, 89, "SET_MODE"},
    {20, 20, 20, 214, "PARAM_REQUEST_READ"},
    {21, 2, 2, 159, "PARAM_REQUEST_LIST"},
    {22, 25, 25, 220, "PARAM_VALUE"},
    {23, 23, 23, 168, "PARAM_SET"},
    {30, 28, 28, 39, "ATTITUDE"},
    {31, 32, 48, 246, "ATTITUDE_QUATERNION"},
    {32, 28, 28, 185, "LOCAL_POSITION_NED"},
    {33, 28, 28, 104, "GLOBAL_POSITION_INT"},
    {75, 35, 35, 158, "COMMAND_INT"},
    {76, 33, 33, 152, "COMMAND_LONG"},
    {77, 3, 10, 143, "COMMAND_ACK"},
    {84, 53, 53, 143, "SET_POSITION_TARGET_LOCAL_NED"},
    {85, 51, 51, 140, "POSITION_TARGET_LOCAL_NED"},
    {105, 62, 63, 93, "HIGHRES_IMU"},
    {132, 14, 39, 85, "DISTANCE_SENSOR"},
    {245, 2, 2, 130, "EXTENDED_SYS_STATE"},
    {250, 30, 30, 49, "DEBUG_VECT"},
    {253, 51, 54, 83, "STATUSTEXT"},
    {259, 235, 237, 92, "CAMERA_INFORMATION"},
    {275, 31, 32, 126, "CAMERA_TRACKING_IMAGE_STATUS"},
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
