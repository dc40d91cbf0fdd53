// wire_layout: where each field sits in a rig frame's bytes (PROTOCOL.md §3), as named
// constants for the codec's encode and decode sides (messages.cpp). 16-bit fields are
// little-endian. Changing any of these changes the wire format: PROTOCOL.md and
// link/tests/protocol_examples_test.cpp hold the examples byte for byte.
#pragma once

#include <cstdint>

namespace rig::link::wire {

// A byte of a 16-bit field.
constexpr unsigned kByteBits = 8;
constexpr unsigned kByteMask = 0xFF;

// Byte 0 of every sequenced frame: session tag (2 bits) above the sequence number (6 bits).
constexpr unsigned kTagShift = 6;
constexpr unsigned kTagMask = 0x3;
constexpr unsigned kSeqMask = 0x3F;

// The id word (bytes 1-2) of ActionAssign and ExecReport: action id (11 bits), then the
// action or the fail reason (3 bits), then the heading (2 bits, the word's top).
constexpr unsigned kActionIdMask = 0x7FF;
constexpr unsigned kActionKindShift = 11;
constexpr unsigned kActionKindMask = 0x7;
constexpr unsigned kHeadingShift = 14;

// ExecReport's bytes 5-6: displacement from the decision point [cm], two's complement in
// 15 bits, below the untrusted-position flag (the word's top bit).
constexpr unsigned kReportDisplacementBits = 15;
constexpr unsigned kReportUntrustedBit = 0x8000;
// ResyncState's bytes 5-6: displacement [cm], two's complement in 13 bits, then the
// untrusted-position flag, then the heading (kHeadingShift).
constexpr unsigned kResyncDisplacementBits = 13;
constexpr unsigned kResyncUntrustedBit = 0x2000;

// Segment (start) byte 1: start and end flags, transfer id (2 bits), index (4 bits, 0).
constexpr unsigned kSegmentStartBit = 0x80;
constexpr unsigned kSegmentEndBit = 0x40;
constexpr unsigned kTransferIdShift = 4;
constexpr unsigned kTransferIdMask = 0x3;
constexpr unsigned kSegmentIndexMask = 0x0F;

// SegmentData byte 0: block number mod 4 (2 bits), ack request (1 bit), frame index (5 bits).
constexpr unsigned kDataBlockShift = 6;
constexpr unsigned kDataBlockMask = 0x3;
constexpr unsigned kDataRequestBit = 0x20;
constexpr unsigned kDataIndexMask = 0x1F;

// BlockAck byte 0: session tag (kTagShift), transfer id (kTransferIdShift), restart flag (bit
// 0); bits 1-3 are 0.
constexpr unsigned kBlockAckRestartBit = 0x01;
constexpr unsigned kBlockAckReservedMask = 0x0E;

// The 11-bit CAN id (can_id.hpp): message code (5 bits) | direction (1 bit) | node (4 bits).
// The CRC covers the id as two bytes: its top 3 bits, then its low byte.
constexpr unsigned kIdCodeShift = 5;
constexpr unsigned kIdDirectionShift = 4;
constexpr unsigned kIdDirectionMask = 0x1;
constexpr unsigned kIdNodeMask = 0x0F;
constexpr unsigned kIdHighBitsMask = 0x07;

}  // namespace rig::link::wire
