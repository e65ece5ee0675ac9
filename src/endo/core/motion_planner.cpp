#include "motion_planner.h"

#include "fixed_point.h"

namespace endo {

namespace {
// Peak speed of smoothstep relative to its mean (ds/du at u = 1/2).
const float kSmoothstepPeak = 1.5f;
}  // namespace

float smoothstep(float u) {
  if (u <= 0.0f) return 0.0f;
  if (u >= 1.0f) return 1.0f;
  return u * u * (3.0f - 2.0f * u);
}

uint32_t moveDuration_ms(float travel_deg, float max_speed_deg_s, uint32_t min_duration_ms) {
  uint32_t duration = 0;
  if (max_speed_deg_s > 0.0f && travel_deg > 0.0f) {
    duration = static_cast<uint32_t>(kSmoothstepPeak * travel_deg * 1000.0f / max_speed_deg_s) + 1u;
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
  if (elapsed == 0) return 0;  // the first write of a move: no float work
  const float s = smoothstep(static_cast<float>(elapsed) / static_cast<float>(duration_ms_));
  return static_cast<uint32_t>(roundToInt(s * 65536.0f));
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
