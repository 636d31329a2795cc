// Kestrel <-> node-mavlink interop check (run by run_interop.sh).
//  1. Kestrel encodes frames (interop_tool encode); node-mavlink splits them with CRC checking
//     (MavLinkPacketSplitter + CRC_EXTRA table) and decodes them: every frame must be valid and
//     every field equal to the value Kestrel put in.
//  2. node-mavlink encodes frames (v2, v2 signed, v1) with random values; Kestrel decodes them
//     (interop_tool decode): every frame accepted, every field equal.
//  3. MAVLink 2 signing round trip (key from a 0600 file holding a passphrase, node-mavlink's
//     MavLinkPacketSignature.key()): Kestrel signs (interop_tool sign), node-mavlink checks each
//     signature (matches) and the monotonic timestamps; node-mavlink signs, Kestrel verifies
//     (interop_tool verify) and refuses a tampered signature, a replay and a wrong key.
// Exit code 0 on success, 1 on any mismatch.
'use strict';
const { execFileSync } = require('child_process');
const { PassThrough } = require('stream');
const { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV1, MavLinkProtocolV2,
        MavLinkPacketSignature } = require('node-mavlink');
const mappings = require('mavlink-mappings');

// argv: [emulator args...] <interop_tool>; the last one is the tool, anything before it runs it.
const toolArgs = process.argv.slice(2);
if (toolArgs.length === 0) { console.error('usage: node interop.js [emulator...] <interop_tool>'); process.exit(2); }
toolArgs[toolArgs.length - 1] = require('path').resolve(toolArgs[toolArgs.length - 1]);
const tool = toolArgs[0];
const toolPrefix = toolArgs.slice(1);
const REGISTRY = { ...mappings.minimal.REGISTRY, ...mappings.common.REGISTRY };
const MAGIC = mappings.MSG_ID_MAGIC_NUMBER;
let failures = 0;
function fail(msg) { failures++; if (failures <= 30) console.error('MISMATCH:', msg); }

// Deterministic PRNG (mulberry32) so a run is reproducible.
function rng(seed) {
  return () => {
    seed |= 0; seed = (seed + 0x6D2B79F5) | 0;
    let t = Math.imul(seed ^ (seed >>> 15), 1 | seed);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function equalValue(type, expected, actual) {
  if (type.startsWith('float') || type.startsWith('double')) {
    const norm = (v) => (v === 'NaN' ? NaN : v === 'Infinity' ? Infinity : v === '-Infinity' ? -Infinity : v);
    if (Array.isArray(expected)) {
      return Array.isArray(actual) && expected.length === actual.length &&
             expected.every((e, i) => equalValue(type.replace('[]', ''), e, actual[i]));
    }
    const e = norm(expected);
    if (Number.isNaN(e)) return Number.isNaN(actual);
    return (type.startsWith('float') ? Math.fround(e) : e) === actual;
  }
  if (type.startsWith('uint64') || type.startsWith('int64')) return BigInt(expected) === BigInt(actual);
  if (type === 'char[]') return expected === actual;
  if (Array.isArray(expected)) return expected.every((e, i) => e === actual[i]);
  return expected === actual;
}

async function splitAndParse(buffers) {
  const input = new PassThrough();
  const splitter = new MavLinkPacketSplitter({}, { magicNumbers: MAGIC });
  const parser = new MavLinkPacketParser();
  const packets = [];
  parser.on('data', (p) => packets.push(p));
  const done = new Promise((resolve) => parser.on('end', resolve));
  input.pipe(splitter).pipe(parser);
  for (const b of buffers) input.write(b);
  input.end();
  await done;
  return { packets, valid: splitter.validPackages, invalid: splitter.invalidPackages,
           unknown: splitter.unknownPackagesCount };
}

async function kestrelToNode() {
  const lines = execFileSync(tool, [...toolPrefix, 'encode'], { encoding: 'utf8', maxBuffer: 1 << 26 }).trim().split('\n');
  const frames = lines.map((l) => {
    const [name, hexs, ...rest] = l.split(' ');
    return { name, buf: Buffer.from(hexs, 'hex'), fields: JSON.parse(rest.join(' ')) };
  });
  const r = await splitAndParse(frames.map((f) => f.buf));
  if (r.valid !== frames.length || r.invalid !== 0 || r.unknown !== 0) {
    fail(`node-mavlink accepted ${r.valid}/${frames.length} Kestrel frames (invalid ${r.invalid}, unknown ${r.unknown})`);
  }
  let fieldsChecked = 0;
  const names = new Set();
  r.packets.forEach((p, i) => {
    const f = frames[i];
    const clazz = REGISTRY[p.header.msgid];
    if (!clazz) { fail(`no node class for msgid ${p.header.msgid}`); return; }
    if (clazz.MSG_NAME !== f.name) { fail(`frame ${i}: node sees ${clazz.MSG_NAME}, Kestrel sent ${f.name}`); return; }
    if (p.header.payloadLength === 0) fail(`${f.name}: Kestrel sent a zero-length payload`);
    if (p.header.compid !== 191 || p.header.sysid !== 1) fail(`${f.name}: wrong ids`);
    const data = p.protocol.data(p.payload, clazz);
    for (const fd of clazz.FIELDS) {
      if (!(fd.source in f.fields)) { fail(`${f.name}.${fd.source}: Kestrel does not know this field`); continue; }
      if (!equalValue(fd.type, f.fields[fd.source], data[fd.name])) {
        fail(`${f.name}.${fd.source}: Kestrel ${JSON.stringify(f.fields[fd.source])} node ${String(data[fd.name])}`);
      }
      fieldsChecked++;
    }
    names.add(f.name);
  });
  console.log(`kestrel->node: ${r.valid}/${frames.length} frames valid (CRC checked), ` +
              `${fieldsChecked} fields equal, ${names.size} message types`);
}

function randomValue(rand, type, length) {
  const zero = rand() < 0.25;
  const base = type.replace('[]', '').replace('_mavlink_version', '');
  const one = () => {
    if (zero) return base.includes('64') ? 0n : 0;
    switch (base) {
      case 'float': return Math.fround((rand() - 0.5) * 2000);
      case 'double': return (rand() - 0.5) * 2000;
      case 'uint8_t': return Math.floor(rand() * 256);
      case 'int8_t': return Math.floor(rand() * 256) - 128;
      case 'uint16_t': return Math.floor(rand() * 65536);
      case 'int16_t': return Math.floor(rand() * 65536) - 32768;
      case 'uint32_t': return Math.floor(rand() * 4294967296);
      case 'int32_t': return Math.floor(rand() * 4294967296) - 2147483648;
      case 'uint64_t': return BigInt(Math.floor(rand() * 4294967296)) * 4294967296n + BigInt(Math.floor(rand() * 4294967296));
      case 'int64_t': return BigInt(Math.floor(rand() * 4294967296)) * 4294967296n - 9223372036854775807n;
      default: throw new Error('type ' + type);
    }
  };
  if (type === 'char[]') {
    const n = zero ? 0 : Math.floor(rand() * (length + 1));
    let s = '';
    for (let i = 0; i < n; i++) s += String.fromCharCode(97 + Math.floor(rand() * 26));
    return s;
  }
  if (length > 0) return Array.from({ length }, one);
  return one();
}

function zeroValue(fd) {
  if (fd.type === 'char[]') return '';
  const z = fd.type.includes('64') ? 0n : 0;
  return fd.length > 0 ? new Array(fd.length).fill(z) : z;
}

function kestrelDecode(hexLines) {
  const out = execFileSync(tool, [...toolPrefix, 'decode'], { input: hexLines.join('\n') + '\n', encoding: 'utf8', maxBuffer: 1 << 26 });
  return out.trim().split('\n');
}

function nodeToKestrel() {
  const rand = rng(1213);
  const kestrelIds = Object.values(REGISTRY).filter((c) => [0, 1, 11, 20, 21, 22, 23, 30, 31, 32, 33, 75, 76, 77, 84, 85, 105, 132, 245, 250, 253, 259, 275].includes(c.MSG_ID));
  const cases = [];
  const key = MavLinkPacketSignature.key('kestrel interop');
  let seq = 0;
  for (const clazz of kestrelIds) {
    for (let k = 0; k < 12; k++) {
      const msg = new clazz();
      // k == 0: all-zero message (node-mavlink then sends a zero-length payload)
      for (const fd of clazz.FIELDS) msg[fd.name] = k === 0 ? zeroValue(fd) : randomValue(rand, fd.type, fd.length);
      const variant = k % 4;  // 0,1: v2; 2: v2 signed; 3: v1 (msgid < 256)
      let buf;
      const sysid = 1 + (k % 200), compid = 1;
      if (variant === 3 && clazz.MSG_ID < 256) {
        buf = new MavLinkProtocolV1(sysid, compid).serialize(msg, seq);
      } else if (variant === 2) {
        const proto = new MavLinkProtocolV2(sysid, compid, MavLinkProtocolV2.IFLAG_SIGNED);
        buf = proto.sign(proto.serialize(msg, seq), 1, key, Date.UTC(2026, 0, 1) + k);
      } else {
        buf = new MavLinkProtocolV2(sysid, compid).serialize(msg, seq);
      }
      cases.push({ clazz, msg, buf, seq, sysid, compid, variant });
      seq = (seq + 1) & 0xff;
    }
  }
  const lines = kestrelDecode(cases.map((c) => c.buf.toString('hex')));
  if (lines.length !== cases.length) fail(`Kestrel printed ${lines.length} lines for ${cases.length} frames`);
  let accepted = 0, fieldsChecked = 0, zeroLen = 0, signed = 0, v1 = 0;
  cases.forEach((c, i) => {
    const line = lines[i] || '';
    if (line.startsWith('REJECT')) { fail(`Kestrel rejected node's ${c.clazz.MSG_NAME} (variant ${c.variant}): ${c.buf.toString('hex')}`); return; }
    const [name, seqS, sysS, compS, ...rest] = line.split(' ');
    if (name !== c.clazz.MSG_NAME) { fail(`line ${i}: ${name} != ${c.clazz.MSG_NAME}`); return; }
    if (+seqS !== c.seq || +sysS !== c.sysid || +compS !== c.compid) fail(`${name}: header mismatch`);
    const got = JSON.parse(rest.join(' '));
    for (const fd of c.clazz.FIELDS) {
      let expected = c.msg[fd.name];
      let actual = got[fd.source];
      if (actual === undefined) { fail(`${name}.${fd.source}: missing in Kestrel output`); continue; }
      // Compare in Kestrel's JSON form: floats as numbers/"NaN", 64-bit as strings.
      const norm = (v) => (typeof v === 'bigint' ? v.toString() : v);
      // Kestrel's float32 (printed %.9g) read back as a number, rounded to float32, must equal
      // node's float32 value exactly.
      if (!equalValue(fd.type, actual, Array.isArray(expected) ? expected.map(norm) : norm(expected))) {
        fail(`${name}.${fd.source}: node ${String(expected)} Kestrel ${JSON.stringify(actual)}`);
      }
      fieldsChecked++;
    }
    accepted++;
    if (c.buf[0] === 0xfd && c.buf[1] === 0) zeroLen++;
    if (c.variant === 2) signed++;
    if (c.buf[0] === 0xfe) v1++;
  });
  console.log(`node->kestrel: ${accepted}/${cases.length} frames decoded (${signed} signed, ${v1} MAVLink 1, ` +
              `${zeroLen} with node's zero-length payload), ${fieldsChecked} fields equal`);
}

async function signedRoundTrip() {
  const fs = require('fs');
  const os = require('os');
  const path = require('path');
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'kestrel-interop-'));
  const keyFile = path.join(dir, 'signing.key');
  fs.writeFileSync(keyFile, 'kestrel interop\n', { mode: 0o600 });
  const wrongFile = path.join(dir, 'wrong.key');
  fs.writeFileSync(wrongFile, 'not the key\n', { mode: 0o600 });
  const key = MavLinkPacketSignature.key('kestrel interop');
  const t0 = Date.UTC(2026, 0, 1);
  // Kestrel -> node
  const lines = execFileSync(tool, [...toolPrefix, 'sign', keyFile, String(t0), '2'], { encoding: 'utf8' }).trim().split('\n');
  const bufs = lines.map((l) => Buffer.from(l.split(' ')[1], 'hex'));
  const r = await splitAndParse(bufs);
  if (r.valid !== bufs.length || r.invalid !== 0) fail(`node-mavlink accepted ${r.valid}/${bufs.length} signed Kestrel frames`);
  let last = -1, good = 0;
  const expectTs = (t0 - MavLinkProtocolV2.SIGNATURE_START_TIME) * 100;
  bufs.forEach((b, i) => {
    if ((b[2] & MavLinkProtocolV2.IFLAG_SIGNED) === 0) { fail(`signed frame ${i}: flag not set`); return; }
    const sig = new MavLinkPacketSignature(b);
    if (!sig.matches(key)) fail(`${lines[i].split(' ')[0]}: node-mavlink says the signature does not match`);
    else good++;
    if (sig.matches(MavLinkPacketSignature.key('not the key'))) fail('a wrong key matches');
    if (sig.linkId !== 2) fail(`link id ${sig.linkId}`);
    if (sig.timestamp <= last) fail(`timestamp not monotonic: ${sig.timestamp} after ${last}`);
    if (i === 0 && sig.timestamp !== expectTs) fail(`first timestamp ${sig.timestamp}, want ${expectTs}`);
    last = sig.timestamp;
  });
  // node -> Kestrel
  const rand = rng(77);
  const classes = [mappings.minimal.Heartbeat, mappings.common.CommandLong, mappings.common.CommandAck,
                   mappings.common.SetPositionTargetLocalNed, mappings.common.HighresImu, mappings.common.StatusText];
  const frames = [];
  let seq = 0;
  classes.forEach((clazz, c) => {
    for (let k = 0; k < 4; k++) {
      const msg = new clazz();
      for (const fd of clazz.FIELDS) msg[fd.name] = randomValue(rand, fd.type, fd.length);
      const proto = new MavLinkProtocolV2(1 + (k % 2), 1, MavLinkProtocolV2.IFLAG_SIGNED);
      frames.push(proto.sign(proto.serialize(msg, seq++ & 0xff), 1, key, t0 + 10 * (c * 4 + k)));
    }
  });
  const tampered = Buffer.from(frames[0]);
  tampered[tampered.length - 1] ^= 0x40;
  const input = [...frames.map((b) => b.toString('hex')), frames[3].toString('hex'), tampered.toString('hex')];
  const out = execFileSync(tool, [...toolPrefix, 'verify', keyFile], { input: input.join('\n') + '\n', encoding: 'utf8' }).trim().split('\n');
  let valid = 0;
  frames.forEach((_, i) => { if ((out[i] || '').startsWith('VALID')) valid++; else fail(`Kestrel: node's signed frame ${i}: ${out[i]}`); });
  if (!(out[frames.length] || '').startsWith('INVALID old timestamp')) fail(`replay accepted: ${out[frames.length]}`);
  if (!(out[frames.length + 1] || '').startsWith('INVALID bad signature')) fail(`tampered frame accepted: ${out[frames.length + 1]}`);
  const wrong = execFileSync(tool, [...toolPrefix, 'verify', wrongFile], { input: frames[0].toString('hex') + '\n', encoding: 'utf8' }).trim();
  if (!wrong.startsWith('INVALID bad signature')) fail(`wrong key accepted: ${wrong}`);
  fs.rmSync(dir, { recursive: true, force: true });
  console.log(`signing: node-mavlink verified ${good}/${bufs.length} Kestrel signatures; Kestrel verified ` +
              `${valid}/${frames.length} node-mavlink signatures, refused replay, tampering and a wrong key`);
}

(async () => {
  await kestrelToNode();
  nodeToKestrel();
  await signedRoundTrip();
  if (failures) { console.error(`interop: ${failures} mismatches`); process.exit(1); }
  console.log('interop: OK');
})().catch((e) => { console.error(e); process.exit(1); });
