// The ground-station side of Kestrel, besides the FCU protocol (fcu_protocol.h):
//  - Kestrel's camera component (id camera_component_id, default 100 = MAV_COMP_ID_CAMERA),
//    as QGroundControl expects a tracking camera: HEARTBEAT (MAV_TYPE_CAMERA) at 1 Hz;
//    MAV_CMD_REQUEST_MESSAGE(CAMERA_INFORMATION 259) and MAV_CMD_REQUEST_CAMERA_INFORMATION
//    (521) answered with CAMERA_INFORMATION (CAMERA_CAP_FLAGS_HAS_TRACKING_POINT | _RECTANGLE);
//    MAV_CMD_CAMERA_TRACK_POINT (2004) / TRACK_RECTANGLE (2005) (normalized 0..1) queued as
//    "select the target there and follow it", MAV_CMD_CAMERA_STOP_TRACKING (2010) as "stop";
//    MAV_CMD_SET_MESSAGE_INTERVAL(275) sets the CAMERA_TRACKING_IMAGE_STATUS interval (-1 off,
//    0 default 100 ms); that message is sent only while a target is tracked (one IDLE status
//    when tracking ends). COMMAND_LONG and COMMAND_INT alike; a retransmission (COMMAND_LONG
//    confirmation > 0) is acknowledged again, not executed again. Other commands to the
//    camera: MAV_RESULT_UNSUPPORTED. Answers go back on the link the request came from.
//  - The parameter protocol (param_protocol.h) at the camera component, when a store is set.
//  - An optional UDP link to a ground station (gcs.udp): everything Kestrel receives from the
//    FCU and its own frames (not setpoints, not its commands to the FCU) are forwarded to it;
//    what the GCS sends is handled here (camera, parameters), COMMAND_LONGs to Kestrel's
//    onboard component (191) go through FcuProtocol's checks, the rest is forwarded to the FCU.
// Bounded work per call, no heap. sysid: the FCU protocol's (adopted from the autopilot).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hal/interfaces/fcu_link.h"
#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/messages_gcs.h"
#include "hal/mavlink/param_protocol.h"

namespace kestrel::hal::mavlink {

struct GcsConfig {
  std::uint8_t camera_component_id = kMavCompIdCamera;
  std::uint16_t image_width = 640, image_height = 480;
  std::int64_t heartbeat_period_ns = 1 * rt::kNsPerS;
  std::int64_t default_status_interval_ns = 100 * rt::kNsPerMs;  // SET_MESSAGE_INTERVAL param2 = 0
  int params_per_step = 8;  // PARAM_VALUEs of a list request sent per step_tx()
};

struct GcsStats {
  std::uint32_t udp_rx_frames = 0, udp_tx_frames = 0, udp_tx_dropped = 0, udp_datagrams = 0;
  std::uint32_t forwarded_to_fcu = 0, forwarded_to_udp = 0;
  std::uint32_t camera_info_sent = 0, tracking_status_sent = 0;
  std::uint32_t commands_accepted = 0, commands_rejected = 0, retransmissions = 0;
  std::uint32_t param_values_sent = 0, params_set = 0, params_refused = 0;
};

class GcsProtocol final : public FcuObserver {
 public:
  static constexpr std::size_t kMaxUdpRxPerPoll = 16 * 1024;
  static constexpr std::size_t kUdpQueue = 16 * 1024;  // frames waiting for flush_udp()
  static constexpr std::size_t kDatagram = 1400;       // whole frames per datagram, at most

  // udp: the ground station's link (nullptr: none); the FCU protocol's observer is set to this.
  GcsProtocol(FcuProtocol& fcu, const rt::Clock& clock, const GcsConfig& cfg, FcuLink* udp = nullptr);
  ~GcsProtocol() override;
  GcsProtocol(const GcsProtocol&) = delete;
  GcsProtocol& operator=(const GcsProtocol&) = delete;

  void set_param_server(ParamServer* p) { params_ = p; }
  // The camera heartbeat is due from t_ns on (default: construction; see FcuProtocol's).
  void start_schedule(std::int64_t t_ns) { next_hb_ns_ = t_ns; }
  void poll_rx();  // the UDP link: read, parse, handle (bounded)
  void step_tx();  // camera HEARTBEAT, tracking status and parameter list when due
  // Sends the frames queued for the UDP link as datagrams of whole frames (<= kDatagram bytes).
  // Sockets cost CPU per call (a loopback send does the receiver's work too): call it from a
  // low-priority task (the Application's recorder task, 10 Hz), not from fcu_rx / fcu_tx.
  void flush_udp();
  // The followed target now (image coordinates 0..1); sent per the requested interval.
  void update_target(const TargetImageStatus& t) { target_ = t; }

  std::uint8_t camera_component_id() const { return cfg_.camera_component_id; }
  std::int64_t status_interval_ns() const { return status_interval_ns_; }
  const GcsStats& stats() const { return stats_; }
  const ParserStats& udp_rx_stats() const { return parser_.stats(); }

  void on_rx_frame(const Frame& f) override;
  void on_tx_frame(std::uint32_t msgid, const std::uint8_t* frame, std::size_t n) override;

 private:
  enum Route : std::uint8_t { kToFcu = 1, kToUdp = 2, kToBoth = 3 };
  // true: the frame was for Kestrel's camera component (not to be forwarded).
  bool handle(const Frame& f, Route reply);
  bool handle_command(const CommandLong& c, const Frame& f, Route reply, bool is_long);
  bool handle_param(const Frame& f, Route reply);
  void ack(const CommandLong& c, const Frame& f, Route reply, std::uint8_t result, bool is_long);
  void send_camera_information(Route r);
  void send_status(bool active, Route r);
  template <typename M>
  void send(const M& m, Route r);
  void write(const std::uint8_t* frame, std::size_t n, Route r);

  FcuProtocol& fcu_;
  const rt::Clock& clock_;
  GcsConfig cfg_;
  FcuLink* udp_;
  Parser parser_;
  LinkEncoder enc_;
  ParamServer* params_ = nullptr;
  Route list_route_ = kToBoth;
  CommandDedup dedup_;
  TargetImageStatus target_{};
  bool status_active_ = false;  // an ACTIVE status went out since the last IDLE one
  std::int64_t status_interval_ns_ = 0;  // 0: not requested (not sent)
  std::int64_t next_status_ns_ = 0;
  Route status_route_ = kToBoth;
  std::int64_t next_hb_ns_ = 0;
  GcsStats stats_{};
  // Frames for the UDP link wait here (whole frames) until flush_udp(); a full queue drops the
  // frame (counted in udp_tx_dropped), never blocks. 16 KiB: 1.6 s of the forwarded streams.
  static_assert(kMaxFrameLen <= kDatagram);
  std::uint8_t udp_buf_[kUdpQueue] = {};
  std::size_t udp_n_ = 0;
};

}  // namespace kestrel::hal::mavlink
