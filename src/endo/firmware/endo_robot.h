/**
 * @file endo_robot.h
 * @brief The ENDO robot on an Uno: PCA9685 + Controller, and optionally the serial protocol
 * with the calibration in EEPROM.
 *
 *     #include <EndoContinuum.h>
 *     endo::EndoRobot robot;                    // default ENDO from robots/endo.toml
 *     void setup() { robot.begin(); robot.setSegment_deg(0, 90, 45); }
 *     void loop() { robot.update(); }           // never blocks
 */
#ifndef ENDO_FIRMWARE_ENDO_ROBOT_H
#define ENDO_FIRMWARE_ENDO_ROBOT_H

#include <Arduino.h>

#include "../core/controller.h"
#include "../core/protocol.h"
#include "eeprom_store.h"
#include "pca9685.h"
#include "print_sink.h"

namespace endo {

/// The default ENDO robot (src/endo/firmware/default_robot.h, generated), in flash.
const RobotConfig* defaultRobot_P();
/// The default ENDO robot in the board's units (what the controller runs on), in flash.
const BoardConfig* defaultBoard_P();
/// The default robot file's mapping.
Mapping defaultMapping();

/// A robot driven from the sketch's own code.
class EndoRobot {
 public:
  /**
   * @param board_P robot description in flash (ENDO_PROGMEM), e.g. the BoardConfig of a
   *                header that `endo firmware-config` generated; the default ENDO when omitted
   */
  explicit EndoRobot(const BoardConfig* board_P = defaultBoard_P(),
                     Mapping mapping = defaultMapping());

  /**
   * Finds the PCA9685 (address from the robot description), switches its outputs off and
   * starts Relaxed. False when the board does not answer (the robot then stays relaxed and
   * every later write reports an I2C error).
   */
  bool begin();

  /// Runs the motion; call every loop(). Returns what happened (arrival, watchdog, error).
  Event update() { return controller_.update(millis()); }

  /// Moves one segment (degrees); segments count from 0 at the base.
  Status setSegment_deg(uint8_t segment, float theta1_deg, float theta2_deg);
  /// Moves the whole robot; theta_deg holds theta1, theta2 for each segment, base first.
  Status setPose_deg(const float* theta_deg);
  /// Moves one servo (PCA9685 channel) to an angle within its limits.
  Status setServo_deg(uint8_t channel, float angle_deg) {
    return controller_.setServoAngle(channel, angle_deg, millis());
  }
  /// Opens (true) or closes the gripper.
  Status setGripperOpen(bool open);
  /// Stops where the robot is now.
  Status stop() { return controller_.stop(millis()); }
  /// Switches the servos off.
  Status relax() { return controller_.relax(); }
  /// True while a move runs.
  bool moving() const { return controller_.state() == MotionState::kMoving; }

  Controller& controller() { return controller_; }
  Pca9685& pca9685() { return pca_; }

 private:
  const BoardConfig* board_P_;
  Pca9685 pca_;
  Controller controller_;
};

#ifdef SERIAL_RX_BUFFER_SIZE
/// Bytes HardwareSerial's receive ring holds (one slot tells full from empty).
const uint8_t kSerialRxCapacity = SERIAL_RX_BUFFER_SIZE - 1;
#else
const uint8_t kSerialRxCapacity = kDefaultInflightBudget + 1;
#endif

/**
 * The robot behind the serial line protocol (docs/protocol.md), with the calibration kept in
 * EEPROM. SerialControl.ino is this class and three lines.
 *
 * Flow control: a host keeps at most rx_capacity - 1 bytes of lines in flight (sent, not yet
 * answered), which the capability line states as "inflight"; then the receive buffer never
 * fills, however long an answer holds the loop on the transmit buffer. A buffer found full
 * means a host sent more: the line where bytes may be missing is answered "error: input lost".
 */
class SerialRobot {
 public:
  /**
   * @param serial  the port (Serial); begin it at 115200 before begin()
   * @param board_P robot description in flash, in the board's units
   * @param eeprom_base address of the calibration record
   * @param rx_capacity bytes the port's receive buffer holds (2..255; Serial's by default)
   */
  explicit SerialRobot(Stream& serial, const BoardConfig* board_P = defaultBoard_P(),
                       Mapping mapping = defaultMapping(), uint16_t eeprom_base = 0,
                       uint8_t rx_capacity = kSerialRxCapacity);

  /// Starts the board and the protocol; prints "info: ..." and any warnings.
  bool begin();

  /// Reads what arrived, answers it, runs the motion; call every loop().
  void update();

  Controller& controller() { return controller_; }
  Protocol& protocol() { return protocol_; }
  Pca9685& pca9685() { return pca_; }

 private:
  Stream& serial_;
  const BoardConfig* board_P_;
  Pca9685 pca_;
  Controller controller_;
  EepromStore eeprom_;
  PrintSink sink_;
  Protocol protocol_;
  InputGaps gaps_;
  uint8_t rx_capacity_;
};

}  // namespace endo

#endif  // ENDO_FIRMWARE_ENDO_ROBOT_H
