// A ground station doing what QGroundControl does with a tracking camera, over UDP on loopback,
// against `kestrel-sim --realtime --gcs-udp 127.0.0.1:PORT` (run by run_interop.sh --script):
//   1. listens on PORT, sends its GCS HEARTBEAT, sees the autopilot (HEARTBEAT, ATTITUDE,
//      GLOBAL_POSITION_INT, LOCAL_POSITION_NED, SYS_STATUS) and Kestrel's camera (HEARTBEAT
//      MAV_TYPE_CAMERA, component 100);
//   2. MAV_CMD_REQUEST_MESSAGE(CAMERA_INFORMATION) -> ACK accepted, CAMERA_INFORMATION with the
//      tracking flags;
//   3. once Kestrel has tracks, MAV_CMD_CAMERA_TRACK_RECTANGLE around the car's true image box
//      (the sim prints it), MAV_CMD_SET_MESSAGE_INTERVAL(275, 100 ms) -> both accepted;
//   4. CAMERA_TRACKING_IMAGE_STATUS arrives ACTIVE at about 10 Hz with the point on the car, and
//      the vehicle flies after the car;
//   5. MAV_CMD_CAMERA_STOP_TRACKING -> accepted, one IDLE status and no ACTIVE after it, the
//      vehicle comes to a hold and the autopilot stays in OFFBOARD (the hold keeps streaming);
//   6. the parameter protocol: PARAM_REQUEST_LIST returns every parameter once with its index
//      and the count; PARAM_SET echoes PARAM_VALUE; an out-of-range PARAM_SET is refused.
// Exit 0 when every check passed, 1 otherwise (each failure printed).
'use strict';
const dgram = require('dgram');
const { spawn } = require('child_process');
const readline = require('readline');
const { PassThrough } = require('stream');
const { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2 } = require('node-mavlink');
const mappings = require('mavlink-mappings');

const REGISTRY = { ...mappings.minimal.REGISTRY, ...mappings.common.REGISTRY };
const C = mappings.common;
const SIM = process.argv[process.argv.length - 1];
const GCS_SYS = 255, GCS_COMP = 190, CAM = 100, CAMERA_INFORMATION = 259, TRACKING_STATUS = 275;
const MAV_CMD = { REQUEST_MESSAGE: 512, SET_MESSAGE_INTERVAL: 511, TRACK_RECTANGLE: 2005, STOP_TRACKING: 2010 };
const HAS_TRACKING_POINT = 512, HAS_TRACKING_RECTANGLE = 1024;

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Field access by common.xml name (node-mavlink's JS names differ).
function make(clazz, values) {
  const m = new clazz();
  for (const fd of clazz.FIELDS) if (fd.source in values) m[fd.name] = values[fd.source];
  return m;
}
function fields(clazz, data) {
  const out = {};
  for (const fd of clazz.FIELDS) out[fd.source] = data[fd.name];
  return out;
}

async function main() {
  const sock = dgram.createSocket('udp4');
  await new Promise((r) => sock.bind(0, '127.0.0.1', r));
  const port = sock.address().port;
  const sim = spawn(SIM, ['--scenario', 'square', '--realtime', '--gcs-udp', `127.0.0.1:${port}`, '--duration', '45',
                          '--no-video', '--out', process.env.KESTREL_GCS_OUT || 'out/gcs_udp'],
                    { stdio: ['ignore', 'pipe', 'inherit'] });
  let simExited = false;
  sim.on('exit', () => { simExited = true; });
  const t0 = Date.now();
  const truth = [];  // {w (wall s), t (sim s), inImage, box: [x0, y0, x1, y1], vehicle: [n, e, d]}
  readline.createInterface({ input: sim.stdout }).on('line', (l) => {
    const m = /^truth t=([\d.]+) in_image=(\d) box ([-\d.]+) ([-\d.]+) ([-\d.]+) ([-\d.]+) vehicle ([-\d.]+) ([-\d.]+) ([-\d.]+)/.exec(l);
    if (m) truth.push({ w: (Date.now() - t0) / 1000, t: +m[1], inImage: m[2] === '1', box: [+m[3], +m[4], +m[5], +m[6]], vehicle: [+m[7], +m[8], +m[9]] });
  });

  // Receive side: datagrams -> splitter (CRC checked) -> parser.
  let peer = null;
  const input = new PassThrough();
  const splitter = new MavLinkPacketSplitter();
  const parser = new MavLinkPacketParser();
  input.pipe(splitter).pipe(parser);
  sock.on('message', (buf, rinfo) => { peer = rinfo; input.write(buf); });
  const seen = {};          // "sysid/compid/MSG_NAME" -> count
  const log = [];           // {t (wall s), name, sysid, compid, f}
  parser.on('data', (p) => {
    const clazz = REGISTRY[p.header.msgid];
    if (!clazz) return;
    const key = `${p.header.sysid}/${p.header.compid}/${clazz.MSG_NAME}`;
    seen[key] = (seen[key] || 0) + 1;
    log.push({ t: (Date.now() - t0) / 1000, name: clazz.MSG_NAME, sysid: p.header.sysid, compid: p.header.compid,
               f: fields(clazz, p.protocol.data(p.payload, clazz)) });
  });
  const proto = new MavLinkProtocolV2(GCS_SYS, GCS_COMP);
  let seq = 0;
  function send(msg) {
    if (!peer) return;
    sock.send(proto.serialize(msg, seq++ & 0xff), peer.port, peer.address);
  }
  const hb = setInterval(() => send(make(mappings.minimal.Heartbeat, { type: 6, autopilot: 8, base_mode: 0, custom_mode: 0,
                                                                      system_status: 4, mavlink_version: 3 })), 1000);
  const waitFor = async (pred, ms) => {
    const end = Date.now() + ms;
    while (Date.now() < end && !simExited) {
      const hit = pred();
      if (hit) return hit;
      await sleep(50);
    }
    return pred();
  };
  const command = (command, params, confirmation = 0) => {
    const v = { command, target_system: 1, target_component: CAM, confirmation };
    params.forEach((p, i) => { v[`param${i + 1}`] = p; });
    for (let i = params.length; i < 7; i++) v[`param${i + 1}`] = 0;
    const from = log.length;
    send(make(C.CommandLong, v));
    return from;
  };
  const ackAfter = (from, cmd) => () => log.slice(from).find((e) => e.name === 'COMMAND_ACK' && e.f.command === cmd &&
                                                              e.compid === CAM);

  try {
    // 1. Discovery.
    const cam = await waitFor(() => log.find((e) => e.name === 'HEARTBEAT' && e.compid === CAM), 15000);
    check(!!cam && cam.f.type === 30, 'Kestrel camera component 100 sends HEARTBEAT with MAV_TYPE_CAMERA');
    await waitFor(() => seen['1/1/SYS_STATUS'] && seen['1/1/GLOBAL_POSITION_INT'], 5000);
    for (const n of ['HEARTBEAT', 'ATTITUDE', 'GLOBAL_POSITION_INT', 'LOCAL_POSITION_NED', 'SYS_STATUS'])
      check((seen[`1/1/${n}`] || 0) > 0, `autopilot stream ${n} reaches the GCS (${seen[`1/1/${n}`] || 0})`);
    const apHb = log.find((e) => e.name === 'HEARTBEAT' && e.compid === 1);
    check(!!apHb && apHb.f.autopilot === 12, 'the autopilot HEARTBEAT says PX4');

    // 2. CAMERA_INFORMATION.
    let from = command(MAV_CMD.REQUEST_MESSAGE, [CAMERA_INFORMATION]);
    const a1 = await waitFor(ackAfter(from, MAV_CMD.REQUEST_MESSAGE), 3000);
    check(!!a1 && a1.f.result === 0, 'REQUEST_MESSAGE(CAMERA_INFORMATION) accepted');
    const info = await waitFor(() => log.slice(from).find((e) => e.name === 'CAMERA_INFORMATION' && e.compid === CAM), 3000);
    check(!!info && (info.f.flags & HAS_TRACKING_POINT) && (info.f.flags & HAS_TRACKING_RECTANGLE),
          `CAMERA_INFORMATION has the tracking flags (flags ${info && info.f.flags})`);
    check(!!info && info.f.resolution_h > 0 && info.f.resolution_v > 0, 'CAMERA_INFORMATION gives the resolution');
    check(!log.some((e) => e.name === 'CAMERA_TRACKING_IMAGE_STATUS'), 'no tracking status before tracking is asked for');

    // 3. Designate the car once Kestrel tracks something (the car starts moving at 8 s).
    await waitFor(() => log.some((e) => e.name === 'DEBUG_VECT' && e.compid === 191), 20000);
    const tr = await waitFor(() => { const l = truth[truth.length - 1]; return l && l.inImage && l.t >= 9.5 ? l : null; }, 10000);
    check(!!tr, `the sim reports the car's image box (t=${tr && tr.t})`);
    if (!tr) throw new Error('no truth box');
    const [x0, y0, x1, y1] = tr.box;
    const mx = 0.5 * (x1 - x0) + 0.02, my = 0.5 * (y1 - y0) + 0.02;  // QGC's drag is loose
    const rect = [Math.max(0, x0 - mx), Math.max(0, y0 - my), Math.min(1, x1 + mx), Math.min(1, y1 + my)];
    from = command(MAV_CMD.TRACK_RECTANGLE, rect);
    const a2 = await waitFor(ackAfter(from, MAV_CMD.TRACK_RECTANGLE), 3000);
    check(!!a2 && a2.f.result === 0, `TRACK_RECTANGLE [${rect.map((v) => v.toFixed(3)).join(', ')}] accepted`);
    from = command(MAV_CMD.SET_MESSAGE_INTERVAL, [TRACKING_STATUS, 100000]);
    const a3 = await waitFor(ackAfter(from, MAV_CMD.SET_MESSAGE_INTERVAL), 3000);
    check(!!a3 && a3.f.result === 0, 'SET_MESSAGE_INTERVAL(CAMERA_TRACKING_IMAGE_STATUS, 100 ms) accepted');
    const tFollow = (Date.now() - t0) / 1000;

    // 4. Follow for 10 s: status ACTIVE at ~10 Hz on the car; the vehicle moves with it.
    const v0 = truth[truth.length - 1].vehicle;
    await sleep(10000);
    const st = log.filter((e) => e.name === 'CAMERA_TRACKING_IMAGE_STATUS' && e.compid === CAM && e.t > tFollow + 1);
    const active = st.filter((e) => e.f.tracking_status === 1);
    const span = st.length ? st[st.length - 1].t - st[0].t : 0;
    const rate = span > 0 ? (st.length - 1) / span : 0;
    check(active.length >= 0.9 * st.length && st.length > 0, `tracking status ACTIVE (${active.length}/${st.length})`);
    check(rate > 7 && rate < 13, `tracking status at the asked 10 Hz (${rate.toFixed(1)} Hz)`);
    // The status point against the true box at the nearest time (both from the same run).
    let onCar = 0;
    for (const e of active) {
      let best = truth[0];
      for (const l of truth) if (Math.abs(l.w - e.t) < Math.abs(best.w - e.t)) best = l;
      const [bx0, by0, bx1, by1] = best.box;
      const tol = 0.05;
      if (e.f.point_x >= bx0 - tol && e.f.point_x <= bx1 + tol && e.f.point_y >= by0 - tol && e.f.point_y <= by1 + tol) onCar++;
    }
    check(active.length > 0 && onCar >= 0.8 * active.length, `the status point lies on the car (${onCar}/${active.length})`);
    const v1 = truth[truth.length - 1].vehicle;
    const moved = Math.hypot(v1[0] - v0[0], v1[1] - v0[1]);
    check(moved > 15, `the vehicle follows the car (moved ${moved.toFixed(1)} m in 10 s; the car drives 3 m/s)`);

    // 5. Stop: one IDLE, no ACTIVE afterwards, the vehicle holds in OFFBOARD.
    from = command(MAV_CMD.STOP_TRACKING, []);
    const a4 = await waitFor(ackAfter(from, MAV_CMD.STOP_TRACKING), 3000);
    check(!!a4 && a4.f.result === 0, 'STOP_TRACKING accepted');
    // A retransmission of it (confirmation 1) is acknowledged again.
    const fromRe = command(MAV_CMD.STOP_TRACKING, [], 1);
    const a5 = await waitFor(ackAfter(fromRe, MAV_CMD.STOP_TRACKING), 3000);
    check(!!a5 && a5.f.result === 0, 'its retransmission (confirmation 1) is acknowledged');
    await sleep(4000);
    const after = log.slice(from).filter((e) => e.name === 'CAMERA_TRACKING_IMAGE_STATUS');
    const idle = after.filter((e) => e.f.tracking_status === 0).length;
    const lateActive = after.filter((e) => e.f.tracking_status === 1 && e.t > log[from].t + 0.5).length;
    check(idle >= 1 && lateActive === 0, `after STOP_TRACKING: ${idle} IDLE status, ${lateActive} ACTIVE`);
    const lp = log.filter((e) => e.name === 'LOCAL_POSITION_NED' && e.compid === 1).slice(-10);
    const speed = Math.max(...lp.map((e) => Math.hypot(e.f.vx, e.f.vy)));
    check(lp.length > 0 && speed < 0.5, `the vehicle holds after the stop (speed <= ${speed.toFixed(2)} m/s)`);
    const hbs = log.filter((e) => e.name === 'HEARTBEAT' && e.compid === 1).slice(-2);
    check(hbs.length > 0 && hbs.every((e) => ((e.f.custom_mode >>> 16) & 0xff) === 6),
          'the autopilot stays in OFFBOARD: the hold keeps streaming (no offboard-loss failsafe)');

    // 6. Parameters, as QGroundControl loads them: every parameter once, with index and count.
    from = log.length;
    send(make(C.ParamRequestList, { target_system: 1, target_component: 0 }));
    await waitFor(() => { const v = log.slice(from).filter((e) => e.name === 'PARAM_VALUE' && e.compid === CAM);
                          return v.length && v.length >= v[0].f.param_count; }, 3000);
    const pv = log.slice(from).filter((e) => e.name === 'PARAM_VALUE' && e.compid === CAM);
    const count = pv.length ? pv[0].f.param_count : 0;
    const idx = new Set(pv.map((e) => e.f.param_index));
    check(count > 0 && pv.length === count && idx.size === count && pv.every((e) => e.f.param_count === count),
          `PARAM_REQUEST_LIST: ${pv.length} PARAM_VALUEs, indices ${[...idx].sort().join(',')} of ${count}`);
    from = log.length;
    send(make(C.ParamSet, { target_system: 1, target_component: CAM, param_id: 'KST_VEL_MAX', param_value: 6.5,
                            param_type: 9 }));
    const echo = await waitFor(() => log.slice(from).find((e) => e.name === 'PARAM_VALUE' && e.f.param_id === 'KST_VEL_MAX'), 3000);
    check(!!echo && echo.f.param_value === 6.5, `PARAM_SET KST_VEL_MAX 6.5 echoed (${echo && echo.f.param_value})`);
    from = log.length;
    send(make(C.ParamSet, { target_system: 1, target_component: CAM, param_id: 'KST_VEL_MAX', param_value: 1000,
                            param_type: 9 }));
    const refused = await waitFor(() => log.slice(from).find((e) => e.name === 'PARAM_VALUE' && e.f.param_id === 'KST_VEL_MAX'), 3000);
    check(!!refused && refused.f.param_value === 6.5, `an out-of-range PARAM_SET is refused (value stays ${refused && refused.f.param_value})`);
  } catch (e) {
    check(false, `exception: ${e.message}`);
  } finally {
    clearInterval(hb);
    if (!simExited) sim.kill('SIGTERM');
    sock.close();
  }
  console.log(failures ? `gcs emulator: ${failures} checks failed` : 'gcs emulator: OK');
  process.exit(failures ? 1 : 0);
}

main();
