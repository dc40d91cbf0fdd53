// rto: the retransmission timeout of RFC 6298 (SRTT/RTTVAR from measured round trips), in
// integer microseconds, bounded to [min, max]; or a fixed value (the link before issue 12),
// kept selectable for comparison; and the probe timeout of RFC 8985 from the same SRTT.
// PROTOCOL.md §12.4. O(1), no allocation.
#pragma once

#include <algorithm>
#include <cstdint>

namespace rig::link {

class RtoEstimator {
 public:
  // fixed: rto() is always initial_us. Otherwise initial_us until the first sample.
  RtoEstimator(bool fixed, std::uint32_t initial_us, std::uint32_t min_us, std::uint32_t max_us)
      : fixed_(fixed), initial_us_(initial_us), min_us_(min_us), max_us_(max_us) {}

  // One round-trip measurement R [us] of a frame sent once (Karn's rule is the caller's).
  void sample(std::uint32_t r_us) {
    const std::int64_t r = r_us;
    if (!have_sample_) {  // RFC 6298 (2.2)
      srtt_us_ = r;
      rttvar_us_ = r / 2;
      have_sample_ = true;
      return;
    }
    // (2.3): RTTVAR <- 3/4 RTTVAR + 1/4 |SRTT - R|, then SRTT <- 7/8 SRTT + 1/8 R.
    const std::int64_t err = srtt_us_ > r ? srtt_us_ - r : r - srtt_us_;
    rttvar_us_ = (3 * rttvar_us_ + err) / 4;
    srtt_us_ = (7 * srtt_us_ + r) / 8;
  }

  // RTO = SRTT + max(G, 4 RTTVAR), bounded (2.4, 2.5 with our own bounds).
  std::uint32_t rto_us() const {
    if (fixed_ || !have_sample_) return initial_us_;
    const std::int64_t rto = srtt_us_ + std::max<std::int64_t>(kGranularity_us, 4 * rttvar_us_);
    return static_cast<std::uint32_t>(std::clamp<std::int64_t>(rto, min_us_, max_us_));
  }
  // The probe timeout of a tail loss probe (RFC 8985 §7.2), for a wait whose timeout costs
  // one probe frame rather than a round of data: PTO = 2 SRTT + G, never later than the RTO
  // (and the RTO itself before the first sample, or in fixed mode). For a peer that answers
  // at once (no ack delay in the samples: the bulk stream's BlockAcks).
  std::uint32_t probe_timeout_us() const {
    if (fixed_ || !have_sample_) return rto_us();
    return static_cast<std::uint32_t>(std::min<std::int64_t>(2 * srtt_us_ + kGranularity_us, rto_us()));
  }
  bool has_sample() const { return have_sample_; }
  std::int64_t srtt_us() const { return srtt_us_; }
  std::int64_t rttvar_us() const { return rttvar_us_; }

  static constexpr std::int64_t kGranularity_us = 1'000;  // G: the hosts' poll granularity

 private:
  bool fixed_;
  std::uint32_t initial_us_, min_us_, max_us_;
  bool have_sample_ = false;
  std::int64_t srtt_us_ = 0, rttvar_us_ = 0;
};

}  // namespace rig::link
