#include "motion_planner.h"

#include "fixed_point.h"

namespace endo {

uint32_t smoothstepQ16(uint32_t u) {
  if (u >= kProgressDone) return kProgressDone;
  // The curve is symmetric, s(1 - u) = 1 - s(u): compute the lower half only.
  const bool upper = u > kProgressDone / 2;
  const uint32_t v = upper ? kProgressDone - u : u;
  // 3v^2 - 2v^3 is v^2 (3 - 2v): in Q16, a = v^2 (at most 2^30) times b = 3 * 2^16 - 2v over
  // 2^32, rounded once (so the result never decreases). The 48-bit product is taken in 32-bit
  // pieces, a = ah 2^16 + al and b = 2 * 2^16 + bl (b is in [2^17, 3 * 2^16) for 0 < v <= 2^15,
  // and v = 0 gives a = 0): a b = (ah b + 2 al) 2^16 + al bl, the first term below 2^32.
  const uint32_t a = v * v;
  const uint32_t b = 3u * kProgressDone - 2u * v;
  const uint32_t al = a & 0xFFFFu;
  const uint32_t high = (a >> 16) * b + 2u * al;
  const uint32_t s = (high + ((al * (b & 0xFFFFu)) >> 16) + 0x8000u) >> 16;
  return upper ? kProgressDone - s : s;
}

uint32_t moveDuration_ms(uint32_t travel_deg_q20, uint32_t max_speed_cdeg_per_s,
                         uint32_t min_duration_ms) {
  uint32_t duration = 0;
  if (max_speed_cdeg_per_s > 0 && travel_deg_q20 > 0) {
    // Smoothstep peaks at 1.5 times its mean speed: 1.5 travel / speed, in ms, is
    // travel_q20 / 2^20 * 1500 * 100 / speed_cdeg = (travel_q20 * 9375 / 2^16) / speed_cdeg.
    if (travel_deg_q20 > 0x7FFFFFFFUL) travel_deg_q20 = 0x7FFFFFFFUL;
    const uint32_t scaled =
        static_cast<uint32_t>(mulShift16(static_cast<int32_t>(travel_deg_q20), 9375));
    duration = scaled / max_speed_cdeg_per_s + 1u;
  }
  return duration < min_duration_ms ? min_duration_ms : duration;
}

MotionPlanner::MotionPlanner() : start_ms_(0), duration_ms_(0) {
  for (uint8_t i = 0; i < kMaxServos; ++i) place(i, 0);
}

void MotionPlanner::place(uint8_t i, uint16_t pulse_q4) {
  if (i >= kMaxServos) return;
  start_q4_[i] = target_q4_[i] = pulse_q4;
}

void MotionPlanner::freeze(uint32_t now_ms) {
  const uint32_t s = progress(now_ms);
  for (uint8_t i = 0; i < kMaxServos; ++i) start_q4_[i] = target_q4_[i] = pulse(i, s);
  start_ms_ = now_ms;
  duration_ms_ = 0;
}

void MotionPlanner::restart(uint32_t now_ms) {
  const uint32_t s = progress(now_ms);
  for (uint8_t i = 0; i < kMaxServos; ++i) start_q4_[i] = pulse(i, s);
  start_ms_ = now_ms;
  duration_ms_ = 0;
}

void MotionPlanner::setTarget(uint8_t i, uint16_t pulse_q4) {
  if (i >= kMaxServos) return;
  target_q4_[i] = pulse_q4;
}

uint16_t MotionPlanner::travel(uint8_t i) const {
  return target_q4_[i] >= start_q4_[i] ? static_cast<uint16_t>(target_q4_[i] - start_q4_[i])
                                       : static_cast<uint16_t>(start_q4_[i] - target_q4_[i]);
}

void MotionPlanner::start(uint32_t now_ms, uint32_t duration_ms) {
  start_ms_ = now_ms;
  duration_ms_ = duration_ms;
}

uint32_t MotionPlanner::progress(uint32_t now_ms) const {
  if (duration_ms_ == 0) return kProgressDone;
  const uint32_t elapsed = now_ms - start_ms_;
  if (elapsed >= duration_ms_) return kProgressDone;
  if (elapsed == 0) return 0;  // the first write of a move
  // u = elapsed / duration in Q16, with both scaled below 2^16 first so that the shifted
  // numerator fits 32 bits (moves up to 65 s lose nothing; longer ones keep 15 bits).
  uint32_t duration = duration_ms_;
  uint32_t done = elapsed;
  while (duration > 0xFFFFUL) {
    duration >>= 1;
    done >>= 1;
  }
  return smoothstepQ16((done << 16) / duration);
}

bool MotionPlanner::moving(uint32_t now_ms) const {
  return duration_ms_ != 0 && now_ms - start_ms_ < duration_ms_;
}

uint32_t MotionPlanner::remaining_ms(uint32_t now_ms) const {
  const uint32_t elapsed = now_ms - start_ms_;
  return elapsed >= duration_ms_ ? 0 : duration_ms_ - elapsed;
}

uint16_t MotionPlanner::pulse(uint8_t i, uint32_t s) const {
  if (s >= kProgressDone) return target_q4_[i];
  if (s == 0) return start_q4_[i];
  const int32_t delta = static_cast<int32_t>(target_q4_[i]) - static_cast<int32_t>(start_q4_[i]);
  return static_cast<uint16_t>(start_q4_[i] + mulShift16(delta, static_cast<int32_t>(s)));
}

}  // namespace endo
