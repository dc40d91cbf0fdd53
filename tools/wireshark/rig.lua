-- rig.lua: a Wireshark / tshark dissector for the rig's link protocol (link/PROTOCOL.md),
-- on top of Wireshark's SocketCAN dissector: every standard-id frame of the rig's range
-- (0x000-0x3FF) is decoded into type, direction, node, session tag, sequence number, the
-- fields of its message (§3), the CRC-8 check (§1), repeats and, on an authenticated link,
-- the Auth frame (§11.3), its MAC checked when the preference rig.key_file names the key.
-- CAN FD frames (candump's `id##F data`, a --fd run, §15) are decoded too: SegmentData of
-- up to 64 bytes, every other frame at its classic length.
--
--   tshark -X lua_script:tools/wireshark/rig.lua -r out/demo/candump.log
--   wireshark -X lua_script:tools/wireshark/rig.lua out/demo/candump.log
--   tshark -X lua_script:tools/wireshark/rig.lua -o rig.key_file:out/demo/link.key -r ...
--
-- The checks run in the order of decode_frame() (link/messages.cpp), so a malformed frame
-- names the same error (rig.error) as tools/candecode, and the Info column is the line
-- describe_frame() writes (PROTOCOL.md §7). tools/wireshark/tests/ hold this dissector
-- to candecode --json field by field.

local rig = Proto("rig", "Rig link protocol")

-- §2.1: code -> name, length (0: variable, segment-data), sequenced, allowed directions,
-- and whether the frame ends with a crc8 (every frame but SegmentData, §12.1).
local TYPES = {
  [0x00] = { name = "ack",            len = 4, seq = false, dirs = "both" },
  [0x01] = { name = "cancel",         len = 5, seq = true,  dirs = "down" },
  [0x02] = { name = "cancel-confirm", len = 6, seq = true,  dirs = "up" },
  [0x03] = { name = "block-ack",      len = 8, seq = false, dirs = "both" },
  [0x04] = { name = "auth",           len = 8, seq = false, dirs = "both" },
  [0x08] = { name = "action-assign",  len = 8, seq = true,  dirs = "down" },
  [0x09] = { name = "action-request", len = 4, seq = true,  dirs = "up" },
  [0x0A] = { name = "exec-report",    len = 8, seq = true,  dirs = "up" },
  [0x0B] = { name = "resync-state",   len = 8, seq = true,  dirs = "up" },
  [0x10] = { name = "heartbeat",      len = 6, seq = false, dirs = "both" },
  [0x18] = { name = "segment",        len = 8, seq = true,  dirs = "both" },
  [0x1F] = { name = "segment-data",   len = 0, seq = false, dirs = "both", no_crc = true },
}
local ACTIONS = { [0] = "go-ahead", "turn-left", "turn-right", "turn-around", "stop" }
local REASONS = { [0] = "none", "line-ended", "obstacle", "timeout", "line-lost", "cancelled",
                  "interrupted", "target-not-ahead" }
local STATUS = { [0] = "starting", "ready", "executing", "fault" }
local KINDS = { [1] = "map-update", [2] = "plan-update", [3] = "operator-text", [4] = "learn-assign", [5] = "learn-report" }
local HEADINGS = { [0] = "N", "E", "S", "W" }
local MAX_LARGE_MESSAGE = 4096   -- bytes (§3.4)
local SEGMENT_PAYLOAD = 5        -- bytes in a continue frame (§3.4)
local ACTION_ID_MODULUS = 2048   -- 11-bit action ids
local BLOCK_FRAMES = 24          -- SegmentData frames per block (§12.1)
local MAX_BLOCKS = 25            -- blocks of a 4096-byte message (§12.2)
local FAR = -128                 -- dp_dx = dp_dy = -128: the decision point is far (§3.3)

local code_names = {}
for code, t in pairs(TYPES) do code_names[code] = t.name end

local F = {
  code = ProtoField.uint8("rig.code", "Message code", base.HEX, code_names),
  type = ProtoField.string("rig.type", "Type"),
  prio = ProtoField.uint8("rig.prio", "Priority class"),
  dir = ProtoField.string("rig.dir", "Direction"),
  node = ProtoField.uint8("rig.node", "Control host node"),
  error = ProtoField.string("rig.error", "Malformed"),
  crc = ProtoField.uint8("rig.crc", "CRC-8", base.HEX),
  crc_calc = ProtoField.uint8("rig.crc_calc", "CRC-8 computed", base.HEX),
  tag = ProtoField.uint8("rig.tag", "Session tag"),
  seq = ProtoField.uint8("rig.seq", "Sequence number"),
  ack_next = ProtoField.uint8("rig.ack.next", "Next expected"),
  ack_sack = ProtoField.uint16("rig.ack.sack", "Selective acknowledgements", base.HEX),
  hb_epoch = ProtoField.uint16("rig.hb.epoch", "Epoch"),
  hb_peer = ProtoField.uint16("rig.hb.peer", "Peer epoch"),
  hb_status = ProtoField.string("rig.hb.status", "Status"),
  want = ProtoField.uint8("rig.req.want", "Actions wanted"),
  free = ProtoField.uint8("rig.req.free", "Free slots"),
  aid = ProtoField.uint16("rig.aid", "Action id"),
  action = ProtoField.string("rig.action", "Action"),
  reason = ProtoField.string("rig.reason", "Fail reason"),
  x = ProtoField.uint16("rig.x", "x [cell]"),
  y = ProtoField.uint16("rig.y", "y [cell]"),
  heading = ProtoField.string("rig.heading", "Heading"),
  dp_dx = ProtoField.int8("rig.dp_dx", "Decision point dx [cell]"),
  dp_dy = ProtoField.int8("rig.dp_dy", "Decision point dy [cell]"),
  far = ProtoField.bool("rig.far", "Decision point far (ResyncState follows)"),
  disp = ProtoField.int16("rig.disp_cm", "Displacement [cm]"),
  untrusted = ProtoField.bool("rig.untrusted", "Position untrusted"),
  first = ProtoField.uint16("rig.first", "First action id"),
  count = ProtoField.uint8("rig.count", "Count"),
  cancelled = ProtoField.uint8("rig.cancelled", "Cancelled"),
  seg_end = ProtoField.bool("rig.seg.end", "End (the message is empty)"),
  seg_xfer = ProtoField.uint8("rig.seg.xfer", "Transfer id"),
  seg_index = ProtoField.uint8("rig.seg.index", "Frame index in its block"),
  seg_blk = ProtoField.uint8("rig.seg.blk", "Block number mod 4"),
  seg_req = ProtoField.bool("rig.seg.req", "BlockAck requested"),
  seg_kind = ProtoField.string("rig.seg.kind", "Kind"),
  seg_len = ProtoField.uint16("rig.seg.len", "Message length [bytes]"),
  seg_crc16 = ProtoField.uint16("rig.seg.crc16", "Message CRC-16", base.HEX),
  seg_bytes = ProtoField.uint8("rig.seg.bytes", "Payload bytes"),
  seg_payload = ProtoField.bytes("rig.seg.payload", "Payload"),
  ba_restart = ProtoField.bool("rig.ba.restart", "Restart (message CRC failed)"),
  ba_block = ProtoField.uint8("rig.ba.block", "Block"),
  ba_have = ProtoField.uint24("rig.ba.have", "Frames held", base.HEX),
  ba_bcrc = ProtoField.uint16("rig.ba.bcrc", "Block CRC-16", base.HEX),
  auth_for = ProtoField.string("rig.auth.for", "Authenticates"),
  auth_for_code = ProtoField.uint8("rig.auth.for_code", "Authenticated code", base.HEX),
  auth_low3 = ProtoField.uint8("rig.auth.low3", "Low 3 bits of its byte 0"),
  auth_mac = ProtoField.bytes("rig.auth.mac", "MAC (48 bits)"),
  auth_mac_check = ProtoField.string("rig.auth.mac_check", "MAC check"),
}
F.repeat_ = ProtoField.bool("rig.repeat", "Repeat (a retransmission or a duplicate)")
local field_list = {}
for _, f in pairs(F) do field_list[#field_list + 1] = f end
rig.fields = field_list

local E = {
  malformed = ProtoExpert.new("rig.expert.malformed", "Malformed rig frame", expert.group.MALFORMED, expert.severity.ERROR),
  bad_crc = ProtoExpert.new("rig.expert.bad_crc", "CRC-8 mismatch", expert.group.CHECKSUM, expert.severity.ERROR),
}
rig.experts = { E.malformed, E.bad_crc }

local can_rtr = Field.new("can.flags.rtr")
local can_err = Field.new("can.flags.err")
local can_xtd = Field.new("can.flags.xtd")
local can_id = Field.new("can.id")
-- Present only in a CAN FD frame (Wireshark's canfd dissector, candump's `id##F data`).
local canfd_brs = Field.new("canfd.flags.brs")

-- The data lengths a CAN FD frame can have (ISO 11898-1: 0..8, 12, 16, 20, 24, 32, 48, 64).
local FD_LENGTHS = { [12] = true, [16] = true, [20] = true, [24] = true, [32] = true, [48] = true, [64] = true }
local function fd_len_ok(len) return len <= 8 or FD_LENGTHS[len] == true end

-- A flag of the CAN dissector's; absent (a CAN FD frame has no RTR flag) is false.
local function flag(field)
  local f = field()
  return f ~= nil and f() == true
end

-- CRC-8/AUTOSAR (poly 0x2F, init 0xFF, xorout 0xFF), over the id's two bytes (its top
-- 3 bits, its low byte) and data[0 .. len-2] (§1).
local CRC8 = {}
for i = 0, 255 do
  local c = i
  for _ = 1, 8 do
    if bit32.band(c, 0x80) ~= 0 then c = bit32.band(bit32.bxor(bit32.lshift(c, 1), 0x2F), 0xFF)
    else c = bit32.band(bit32.lshift(c, 1), 0xFF) end
  end
  CRC8[i] = c
end
local function frame_crc8(id, tvb, len)
  local s = 0xFF
  local function feed(b) s = CRC8[bit32.bxor(s, b)] end
  feed(bit32.band(bit32.rshift(id, 8), 0x07))
  feed(bit32.band(id, 0xFF))
  for i = 0, len - 2 do feed(tvb(i, 1):uint()) end
  return bit32.bxor(s, 0xFF)
end

local function signed(v, bits)
  if v >= bit32.lshift(1, bits - 1) then return v - bit32.lshift(1, bits) end
  return v
end
local function plus(v) return (v >= 0 and "+" or "") .. v end
local function displacement_text(cm, untrusted)
  return " disp=" .. plus(cm) .. "cm" .. (untrusted and " untrusted" or "")
end
local function u16(tvb, at) return tvb(at, 2):le_uint() end

-- Per type: checks the fields (returns an error name, or nil and an adder that fills the
-- tree and returns the text after "tag=T seq=S"). Mirrors decode_app / decode_segment.
local BODY = {}
BODY["ack"] = function(tvb)
  return nil, function(t)
    local b0 = tvb(0, 1):uint()
    local tag, nxt, sack = bit32.rshift(b0, 6), bit32.band(b0, 0x3F), u16(tvb, 1)
    t:add(F.tag, tvb(0, 1), tag)
    t:add(F.ack_next, tvb(0, 1), nxt)
    t:add_le(F.ack_sack, tvb(1, 2), sack)
    return string.format("tag=%d next=%d sack=%04X", tag, nxt, sack)
  end
end
BODY["heartbeat"] = function(tvb)
  local epoch, peer, status = u16(tvb, 0), u16(tvb, 2), tvb(4, 1):uint()
  if epoch == 0 or STATUS[status] == nil then return "bad-field" end
  return nil, function(t)
    t:add_le(F.hb_epoch, tvb(0, 2), epoch)
    t:add_le(F.hb_peer, tvb(2, 2), peer)
    t:add(F.hb_status, tvb(4, 1), STATUS[status])
    return "epoch=" .. epoch .. " peer=" .. peer .. " status=" .. STATUS[status]
  end
end
BODY["auth"] = function(tvb)
  local b0 = tvb(0, 1):uint()
  local for_code, low3 = bit32.band(b0, 0x1F), bit32.rshift(b0, 5)
  if TYPES[for_code] == nil or for_code == 0x04 then return "bad-field" end
  return nil, function(t)
    t:add(F.auth_for, tvb(0, 1), TYPES[for_code].name)
    t:add(F.auth_for_code, tvb(0, 1), for_code)
    t:add(F.auth_low3, tvb(0, 1), low3)
    t:add(F.auth_mac, tvb(1, 6))
    return "for=" .. TYPES[for_code].name .. " low3=" .. low3 .. " mac=" .. string.upper(tostring(tvb(1, 6):bytes()))
  end
end
BODY["action-request"] = function(tvb)
  return nil, function(t)
    local want, free = tvb(1, 1):uint(), tvb(2, 1):uint()
    t:add(F.want, tvb(1, 1), want)
    t:add(F.free, tvb(2, 1), free)
    return "want=" .. want .. " free=" .. free
  end
end
-- The id word of ActionAssign and ExecReport: action id (11 bits) | kind (3) | heading (2).
local function id_word(tvb)
  local w = u16(tvb, 1)
  return bit32.band(w, 0x7FF), bit32.band(bit32.rshift(w, 11), 0x7), bit32.rshift(w, 14)
end
BODY["action-assign"] = function(tvb)
  local aid, action, heading = id_word(tvb)
  if ACTIONS[action] == nil then return "bad-field" end
  return nil, function(t)
    local x, y = u16(tvb, 3), u16(tvb, 5)
    t:add_le(F.aid, tvb(1, 2), aid)
    t:add_le(F.action, tvb(1, 2), ACTIONS[action])
    t:add_le(F.heading, tvb(1, 2), HEADINGS[heading])
    t:add_le(F.x, tvb(3, 2), x)
    t:add_le(F.y, tvb(5, 2), y)
    return "aid=" .. aid .. " " .. ACTIONS[action] .. " S(" .. x .. "," .. y .. "," .. HEADINGS[heading] .. ")"
  end
end
BODY["exec-report"] = function(tvb)
  local aid, reason, heading = id_word(tvb)
  local dx, dy = tvb(3, 1):int(), tvb(4, 1):int()
  if (dx == FAR) ~= (dy == FAR) then return "bad-field" end
  return nil, function(t)
    local p = u16(tvb, 5)
    local cm, untrusted = signed(bit32.band(p, 0x7FFF), 15), bit32.band(p, 0x8000) ~= 0
    local far = dx == FAR and dy == FAR
    t:add_le(F.aid, tvb(1, 2), aid)
    t:add_le(F.reason, tvb(1, 2), REASONS[reason])
    t:add_le(F.heading, tvb(1, 2), HEADINGS[heading])
    t:add(F.dp_dx, tvb(3, 1), dx)
    t:add(F.dp_dy, tvb(4, 1), dy)
    t:add(F.far, tvb(3, 2), far)
    t:add_le(F.disp, tvb(5, 2), cm)
    t:add_le(F.untrusted, tvb(5, 2), untrusted)
    local dp = far and " dp=far" or (" dp=" .. plus(dx) .. "," .. plus(dy))
    return "aid=" .. aid .. (reason == 0 and " ok" or (" fail " .. REASONS[reason])) .. dp ..
           " heading=" .. HEADINGS[heading] .. displacement_text(cm, untrusted)
  end
end
BODY["cancel"] = function(tvb)
  local first, count = u16(tvb, 1), tvb(3, 1):uint()
  if first >= ACTION_ID_MODULUS or count == 0 then return "bad-field" end
  return nil, function(t)
    t:add_le(F.first, tvb(1, 2), first)
    t:add(F.count, tvb(3, 1), count)
    return "first=" .. first .. " count=" .. count
  end
end
BODY["cancel-confirm"] = function(tvb)
  local first, count, cancelled = u16(tvb, 1), tvb(3, 1):uint(), tvb(4, 1):uint()
  if first >= ACTION_ID_MODULUS or count == 0 or cancelled > count then return "bad-field" end
  return nil, function(t)
    t:add_le(F.first, tvb(1, 2), first)
    t:add(F.count, tvb(3, 1), count)
    t:add(F.cancelled, tvb(4, 1), cancelled)
    return "first=" .. first .. " count=" .. count .. " cancelled=" .. cancelled
  end
end
BODY["resync-state"] = function(tvb)
  return nil, function(t)
    local x, y, w = u16(tvb, 1), u16(tvb, 3), u16(tvb, 5)
    local cm, untrusted = signed(bit32.band(w, 0x1FFF), 13), bit32.band(w, 0x2000) ~= 0
    local heading = HEADINGS[bit32.rshift(w, 14)]
    t:add_le(F.x, tvb(1, 2), x)
    t:add_le(F.y, tvb(3, 2), y)
    t:add_le(F.heading, tvb(5, 2), heading)
    t:add_le(F.disp, tvb(5, 2), cm)
    t:add_le(F.untrusted, tvb(5, 2), untrusted)
    return "dp=(" .. x .. "," .. y .. ") heading=" .. heading .. displacement_text(cm, untrusted)
  end
end
-- The start frame of a large message (the only Segment frame since §12).
BODY["segment"] = function(tvb)
  local b = tvb(1, 1):uint()
  local fin, xfer = bit32.band(b, 0x40) ~= 0, bit32.band(bit32.rshift(b, 4), 0x3)
  local kind, total = tvb(2, 1):uint(), u16(tvb, 3)
  if bit32.band(b, 0x80) == 0 or bit32.band(b, 0x0F) ~= 0 or KINDS[kind] == nil or
     total > MAX_LARGE_MESSAGE or fin ~= (total == 0) then
    return "bad-field"
  end
  return nil, function(t)
    local crc16 = u16(tvb, 5)
    t:add(F.seg_end, tvb(1, 1), fin)
    t:add(F.seg_xfer, tvb(1, 1), xfer)
    t:add(F.seg_kind, tvb(2, 1), KINDS[kind])
    t:add_le(F.seg_len, tvb(3, 2), total)
    t:add_le(F.seg_crc16, tvb(5, 2), crc16)
    return "xfer=" .. xfer .. " idx=0 start " .. KINDS[kind] .. " len=" .. total ..
           string.format(" crc16=%04X", crc16) .. (fin and " end" or "")
  end
end
-- SegmentData (§12.1): [blk:2|req:1|idx:5] [1..7 payload bytes], no crc8; on CAN FD up
-- to 63 payload bytes (§15; the padding of the last frame is payload here, as in
-- decode_frame: only the reassembler knows where the message ends).
BODY["segment-data"] = function(tvb, len)
  if len < 2 then return "wrong-length" end
  local b = tvb(0, 1):uint()
  local blk, req, index = bit32.rshift(b, 6), bit32.band(b, 0x20) ~= 0, bit32.band(b, 0x1F)
  if index >= BLOCK_FRAMES then return "bad-field" end
  return nil, function(t)
    t:add(F.seg_blk, tvb(0, 1), blk)
    t:add(F.seg_req, tvb(0, 1), req)
    t:add(F.seg_index, tvb(0, 1), index)
    t:add(F.seg_bytes, len - 1)
    t:add(F.seg_payload, tvb(1, len - 1))
    return "blk=" .. blk .. " idx=" .. index .. (req and " req" or "") .. " bytes=" .. (len - 1)
  end
end
-- BlockAck (§12.2): [tag:2|tid:2|000|restart:1] [block] [have 24 bits] [bcrc] [crc8].
BODY["block-ack"] = function(tvb)
  local b = tvb(0, 1):uint()
  local restart, block = bit32.band(b, 0x01) ~= 0, tvb(1, 1):uint()
  local have, bcrc = tvb(2, 3):le_uint(), u16(tvb, 5)
  if bit32.band(b, 0x0E) ~= 0 or block >= MAX_BLOCKS then return "bad-field" end
  if restart and (block ~= 0 or have ~= 0 or bcrc ~= 0) then return "bad-field" end
  return nil, function(t)
    local tag, xfer = bit32.rshift(b, 6), bit32.band(bit32.rshift(b, 4), 0x3)
    t:add(F.tag, tvb(0, 1), tag)
    t:add(F.seg_xfer, tvb(0, 1), xfer)
    t:add(F.ba_restart, tvb(0, 1), restart)
    t:add(F.ba_block, tvb(1, 1), block)
    t:add_le(F.ba_have, tvb(2, 3), have)
    t:add_le(F.ba_bcrc, tvb(5, 2), bcrc)
    return string.format("tag=%d xfer=%d block=%d have=%06X bcrc=%04X", tag, xfer, block, have, bcrc) ..
           (restart and " restart" or "")
  end
end

-- Direction, node and type from the id; then length, CRC and fields, in decode_frame's order.
-- fd: a CAN FD frame, in which SegmentData may be longer than 8 bytes (§15); every other
-- frame keeps its classic length, FD or not.
local function classify(id, tvb, len, fd)
  local code = bit32.rshift(id, 5)
  local t = TYPES[code]
  if t == nil then return "unknown-type", code end
  local dir = bit32.band(bit32.rshift(id, 4), 1) == 0 and "down" or "up"
  if bit32.band(id, 0x0F) == 0 then return "reserved-node", code, t, dir end
  if t.dirs ~= "both" and t.dirs ~= dir then return "wrong-direction", code, t, dir end
  if len > 8 and not (fd and fd_len_ok(len) and len <= 64 and t.name == "segment-data") then
    return "wrong-length", code, t, dir
  end
  if t.no_crc then
    local err, body = BODY[t.name](tvb, len)
    return err, code, t, dir, body
  end
  if len ~= t.len then return "wrong-length", code, t, dir end
  if tvb(len - 1, 1):uint() ~= frame_crc8(id, tvb, len) then return "bad-crc", code, t, dir end
  local err, body = BODY[t.name](tvb, len)
  return err, code, t, dir, body
end

-- Repeats, as candecode marks them: a well-formed frame (not a heartbeat, ack or Auth frame)
-- identical (id and bytes) to one of the last REPEAT_HISTORY earlier ones. Decided on the
-- first, in-order pass and kept per frame number, since Wireshark dissects again in any
-- order when a frame is clicked. (One
-- history for the whole capture: tshark does not see candump's interface names, and
-- candecode keeps one per interface; a demo log has one interface.)
local REPEAT_HISTORY = 128  -- > 2 windows of 6-bit sequence numbers (as candecode)
-- The same bytes again are normal for these (SegmentData: frames of blocks 4 apart share
-- their header byte, so equal payloads look alike; candecode does not mark them either).
local NO_REPEATS = { heartbeat = true, ack = true, auth = true, ["block-ack"] = true,
                     ["segment-data"] = true }
local recent, repeat_of_frame = {}, {}
local function is_repeat(pinfo, id, tvb)
  if pinfo.visited then return repeat_of_frame[pinfo.number] == true end
  local key = id .. "#" .. tostring(tvb:bytes())
  for _, k in ipairs(recent) do
    if k == key then
      repeat_of_frame[pinfo.number] = true
      return true
    end
  end
  recent[#recent + 1] = key
  if #recent > REPEAT_HISTORY then table.remove(recent, 1) end
  return false
end

-- ---- MAC check (§11.2), with the key file in the preference rig.key_file -------------
rig.prefs.key_file = Pref.string("Link key file", "",
  "The link's 16-byte key file (as the hosts take it): Auth frames are checked against it")

local function u64(lo, hi) return UInt64.new(lo, hi) end
local function rotl(x, b) return x:lshift(b):bor(x:rshift(64 - b)) end
local function le64(bytes, at, n)  -- n <= 8 bytes from bytes[at ..] (1-based), little-endian
  local lo, hi = 0, 0
  for i = n - 1, 0, -1 do
    if i >= 4 then hi = hi * 256 + bytes[at + i] else lo = lo * 256 + bytes[at + i] end
  end
  return u64(lo, hi)
end
-- SipHash-2-4 of the byte list msg under the 16-byte key (libsodium's crypto_shorthash).
local function siphash24(key, msg)
  local k0, k1 = le64(key, 1, 8), le64(key, 9, 8)
  local v0, v1 = k0:bxor(u64(0x70736575, 0x736f6d65)), k1:bxor(u64(0x6e646f6d, 0x646f7261))
  local v2, v3 = k0:bxor(u64(0x6e657261, 0x6c796765)), k1:bxor(u64(0x79746573, 0x74656462))
  local function round()
    v0 = v0 + v1; v1 = rotl(v1, 13):bxor(v0); v0 = rotl(v0, 32)
    v2 = v2 + v3; v3 = rotl(v3, 16):bxor(v2)
    v0 = v0 + v3; v3 = rotl(v3, 21):bxor(v0)
    v2 = v2 + v1; v1 = rotl(v1, 17):bxor(v2); v2 = rotl(v2, 32)
  end
  local function absorb(m) v3 = v3:bxor(m); round(); round(); v0 = v0:bxor(m) end
  local n = #msg
  local full = n - n % 8
  for at = 1, full, 8 do absorb(le64(msg, at, 8)) end
  absorb(le64(msg, full + 1, n % 8):bor(u64(0, (n % 256) * 0x1000000)))
  v2 = v2:bxor(u64(0xff, 0))
  round(); round(); round(); round()
  return v0:bxor(v1):bxor(v2):bxor(v3)
end
-- The 48-bit MAC of a frame (id, its bytes as a list) as 12 hex digits, lower case. The
-- counter is counter + top * 2^56 (top: 0x80 or 0x40 for the 2^63 and 2^62 counters of
-- SegmentData and BlockAck, §12.3), so that a Lua number holds it exactly.
local function frame_mac(key, id, data, planner_epoch, host_epoch, counter, top)
  local msg = { bit32.band(id, 0xFF), bit32.rshift(id, 8), #data }
  -- every byte but the crc8; SegmentData (code 0x1F) has none and is covered whole (§11.2)
  local covered = bit32.band(bit32.rshift(id, 5), 0x1F) == 0x1F and #data or #data - 1
  for i = 1, covered do msg[#msg + 1] = data[i] end
  for _, e in ipairs({ planner_epoch, host_epoch }) do
    msg[#msg + 1] = bit32.band(e, 0xFF); msg[#msg + 1] = bit32.rshift(e, 8)
  end
  for i = 0, 6 do msg[#msg + 1] = math.floor(counter / 2 ^ (8 * i)) % 256 end
  msg[#msg + 1] = top
  local h, hex = siphash24(key, msg), {}
  for i = 0, 5 do hex[#hex + 1] = string.format("%02x", h:rshift(8 * i):band(u64(0xff, 0)):tonumber()) end
  return table.concat(hex)
end

local function load_key()
  local path = rig.prefs.key_file
  if path == nil or path == "" then return nil end
  local f = io.open(path, "rb")
  local bytes = f and f:read("*a")
  if f then f:close() end
  if bytes == nil or #bytes ~= 16 then error("rig.key_file " .. path .. ": not a 16-byte key file") end
  return { bytes:byte(1, 16) }
end

-- As candecode's MacChecker: per node, the epochs of the latest heartbeats; per direction,
-- the frame before the next Auth frame and its counter (6-bit numbers unwrapped to the value
-- nearest the last one of its stream; all reset when an epoch changes).
local sessions, mac_of_frame, key = {}, {}, nil
local function session(node)
  sessions[node] = sessions[node] or
    { pe = 0, he = 0, dir = { down = { start = 0, block = 0 }, up = { start = 0, block = 0 } } }
  return sessions[node]
end
local function unwrap(st, which, six)
  local base = st[which] or 0
  local v = base + (six - base % 64 + 96) % 64 - 32
  if v < 0 then v = v + 64 end
  st[which] = v
  return v
end
local function observe_heartbeat(s, dir, epoch, peer)
  local pe, he
  if dir == "down" then pe, he = epoch, (peer ~= 0 and peer or s.he)
  else pe, he = (peer ~= 0 and peer or s.pe), epoch end
  if pe == s.pe and he == s.he then return end
  s.pe, s.he = pe, he
  for _, st in pairs(s.dir) do st.last_seq, st.last_ack = nil, nil end
end
local function bytes_of(tvb)
  local b = {}
  for i = 0, tvb:len() - 1 do b[#b + 1] = tvb(i, 1):uint() end
  return b
end
-- Called for every well-formed frame in the first pass; the check of an Auth frame.
local function mac_note(pinfo, id, tvb, t, dir)
  if pinfo.visited then return mac_of_frame[pinfo.number] end
  local s = session(bit32.band(id, 0x0F))
  local st = s.dir[dir]
  if t.name ~= "auth" then
    local b0 = tvb(0, 1):uint()
    local w = { id = id, data = bytes_of(tvb), pe = s.pe, he = s.he, counter = 0, top = 0 }
    if t.name == "heartbeat" then
      observe_heartbeat(s, dir, u16(tvb, 0), u16(tvb, 2))
      w.pe = dir == "down" and u16(tvb, 0) or u16(tvb, 2)
      w.he = dir == "down" and u16(tvb, 2) or u16(tvb, 0)
    elseif t.name == "segment-data" then  -- 2^63 + 2^16 S + k, S: its start frame's counter
      if bit32.rshift(b0, 6) == (st.block + 1) % 4 then st.block = st.block + 1 end
      w.counter, w.top = st.start * 65536 + st.block * BLOCK_FRAMES + bit32.band(b0, 0x1F), 0x80
    elseif t.name == "block-ack" then      -- 2^62 + 2^16 S + b, of the other direction's message
      local data = s.dir[dir == "down" and "up" or "down"]
      w.counter, w.top = data.start * 65536 + tvb(1, 1):uint(), 0x40
    else
      w.counter = unwrap(st, t.name == "ack" and "last_ack" or "last_seq", bit32.band(b0, 0x3F))
      if t.name == "segment" then st.start, st.block = w.counter, 0 end
    end
    st.waiting = w
    return nil
  end
  local note
  if key == nil then note = "unchecked"
  elseif st.waiting == nil then note = "? no frame before it"
  else
    local w = st.waiting
    st.waiting = nil
    local pe, he = s.pe, s.he
    if TYPES[bit32.rshift(w.id, 5)].name == "heartbeat" then pe, he = w.pe, w.he end
    note = frame_mac(key, w.id, w.data, pe, he, w.counter, w.top) == tostring(tvb(1, 6):bytes()):lower() and "ok" or "BAD"
  end
  mac_of_frame[pinfo.number] = note
  return note
end

-- A new capture: no history.
function rig.init()
  recent, repeat_of_frame = {}, {}
  sessions, mac_of_frame, key = {}, {}, load_key()
end

local function hex_bytes(tvb, len)
  local parts = {}
  for i = 0, len - 1 do parts[#parts + 1] = string.format("%02X", tvb(i, 1):uint()) end
  return table.concat(parts, " ")
end

function rig.dissector(tvb, pinfo, tree)
  if flag(can_rtr) or flag(can_err) or flag(can_xtd) then return 0 end
  local id = can_id() and can_id()()
  if id == nil or id > 0x3FF then return 0 end
  local len = tvb:len()
  local err, code, t, dir, body = classify(id, tvb, len, canfd_brs() ~= nil)
  local node = bit32.band(id, 0x0F)
  local st = tree:add(rig, tvb())
  st:add(F.code, code)
  st:add(F.prio, bit32.rshift(code, 3))
  if t then st:add(F.type, t.name) end
  local head = string.format("%03X", id)
  if t then
    st:add(F.dir, dir)
    st:add(F.node, node)
    head = head .. (dir == "down" and " down n" or " up   n") .. node .. " " .. t.name
  end
  if len >= 1 and not (t and t.no_crc) then
    local stored, computed = tvb(len - 1, 1):uint(), frame_crc8(id, tvb, len)
    st:add(F.crc, tvb(len - 1, 1), stored)
    local ci = st:add(F.crc_calc, computed)
    ci:set_generated()
    if stored ~= computed then ci:add_proto_expert_info(E.bad_crc) end
  end
  pinfo.cols.protocol = "RIG"
  if err ~= nil then
    st:add(F.error, err)
    st:add_proto_expert_info(E.malformed, "malformed: " .. err)
    local detail = ""
    if err == "bad-crc" then
      detail = string.format(" (crc %02X, expected %02X)", tvb(len - 1, 1):uint(), frame_crc8(id, tvb, len))
    end
    local what = t and head or string.format("%03X", id)
    pinfo.cols.info = what .. " MALFORMED " .. err .. detail .. " " .. len .. " bytes " .. hex_bytes(tvb, len)
    st:append_text(": MALFORMED " .. err)
    return math.max(len, 1)  -- 0 would mean "not mine"; a rig id without data is a rig frame
  end
  local seq_text = ""
  if t.seq then
    local b0 = tvb(0, 1):uint()
    st:add(F.tag, tvb(0, 1), bit32.rshift(b0, 6))
    st:add(F.seq, tvb(0, 1), bit32.band(b0, 0x3F))
    seq_text = " tag=" .. bit32.rshift(b0, 6) .. " seq=" .. bit32.band(b0, 0x3F)
  end
  local line = head .. seq_text .. " " .. body(st)
  if not NO_REPEATS[t.name] and is_repeat(pinfo, id, tvb) then
    st:add(F.repeat_, true):set_generated()
    line = line .. " (repeat)"
  end
  local mac = mac_note(pinfo, id, tvb, t, dir)
  if mac then
    st:add(F.auth_mac_check, mac):set_generated()
    line = line .. " [mac " .. mac .. "]"
  end
  pinfo.cols.info = line
  st:append_text(", " .. line)
  return len
end

local by_id = DissectorTable.get("can.id")
for id = 0x000, 0x3FF do by_id:add(id, rig) end
