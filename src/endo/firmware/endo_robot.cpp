#include "endo_robot.h"

#include "../core/angles.h"
#include "../core/progmem.h"

namespace endo {

namespace {

uint8_t pcaAddress(const BoardConfig* board_P) {
  uint8_t address;
  copyFromProgmem(&address, &board_P->i2c_address, 1);
  return address;
}

uint32_t pcaOscillator(const BoardConfig* board_P) {
  uint32_t hz;
  copyFromProgmem(&hz, &board_P->oscillator_hz, sizeof hz);
  return hz;
}
}  // namespace

EndoRobot::EndoRobot(const BoardConfig* board_P, Mapping mapping)
    : board_P_(board_P), pca_(pcaAddress(board_P)), controller_(board_P, pca_, mapping) {}

bool EndoRobot::begin() {
  const bool found = pca_.begin(pcaOscillator(board_P_));
  // The controller starts Relaxed either way; without a board every write reports an error.
  const Status status = controller_.begin(millis());
  return found && status == Status::kOk;
}

Status EndoRobot::setSegment_deg(uint8_t segment, float theta1_deg, float theta2_deg) {
  return controller_.setSegment(segment, theta1_deg * kRadPerDegF, theta2_deg * kRadPerDegF,
                                millis());
}

Status EndoRobot::setPose_deg(const float* theta_deg) {
  Pose pose = straightPose();
  for (uint8_t i = 0; i < controller_.segmentCount(); ++i, theta_deg += 2) {
    pose.theta1_rad[i] = theta_deg[0] * kRadPerDegF;
    pose.theta2_rad[i] = theta_deg[1] * kRadPerDegF;
  }
  return controller_.setPose(pose, millis());
}

Status EndoRobot::setGripperOpen(bool open) {
  return controller_.setGripper_cdeg(controller_.gripperPosition_cdeg(open), millis());
}

SerialRobot::SerialRobot(Stream& serial, const BoardConfig* board_P, Mapping mapping,
                         uint16_t eeprom_base, uint8_t rx_capacity)
    : serial_(serial),
      board_P_(board_P),
      pca_(pcaAddress(board_P)),
      controller_(board_P, pca_, mapping),
      sink_(serial),
      protocol_(controller_, sink_, &eeprom_, eeprom_base),
      rx_capacity_(rx_capacity < 2 ? 2 : rx_capacity) {
  protocol_.setInflightBudget(static_cast<uint8_t>(rx_capacity_ - 1));
}

bool SerialRobot::begin() {
  const bool found = pca_.begin(pcaOscillator(board_P_));
  const Status status = protocol_.begin(millis());
  return found && status == Status::kOk;
}

void SerialRobot::update() {
  // Read only what has arrived: never wait for a line to complete. The fill level is looked
  // at before every read, because answering a line may hold us long enough to fill it.
  for (int n = serial_.available(); n > 0; --n) {
    const int held = serial_.available();
    if (held >= rx_capacity_) gaps_.seenFull(static_cast<uint16_t>(held));
    const int c = serial_.read();
    if (c < 0) break;
    if (gaps_.afterRead()) protocol_.inputLost();
    protocol_.receive(static_cast<char>(c), millis());
  }
  protocol_.update(millis());
}

}  // namespace endo
