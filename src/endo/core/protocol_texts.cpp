// The protocol's fixed texts (protocol_texts.h). Every text is in flash: on the Uno, RAM is
// the scarce resource.
#include "protocol_texts.h"

#include "protocol.h"  // ENDO_FIRMWARE_VERSION

namespace endo {
namespace text {

const char kOk[] ENDO_PROGMEM = "ok";
const char kError[] ENDO_PROGMEM = "error: ";
const char kField[] ENDO_PROGMEM = " (field ";
const char kMove[] ENDO_PROGMEM = " move ";
const char kMs[] ENDO_PROGMEM = " ms";
const char kMsComma[] ENDO_PROGMEM = " ms, ";
const char kClamped[] ENDO_PROGMEM = " clamped ";
const char kClampedKey[] ENDO_PROGMEM = " clamped=";
const char kCommands[] ENDO_PROGMEM = " commands:";
const char kVersion[] ENDO_PROGMEM = " endo-fw " ENDO_FIRMWARE_VERSION " protocol ";
const char kSegments[] ENDO_PROGMEM = " segments ";
const char kServos[] ENDO_PROGMEM = " servos ";
const char kInflight[] ENDO_PROGMEM = " inflight ";
const char kQueue[] ENDO_PROGMEM = " queue 0 options strict,watchdog";
const char kOptEeprom[] ENDO_PROGMEM = ",eeprom";
const char kOptGripper[] ENDO_PROGMEM = ",gripper";
const char kInfo[] ENDO_PROGMEM = "info:";
const char kUnknownPose[] ENDO_PROGMEM = "pose unknown after raw servo moves";
const char kUnknownPoseCal[] ENDO_PROGMEM = "pose unknown after a calibration change";
const char kSequence[] ENDO_PROGMEM = "sequence: expected #";
const char kStrictNeeds[] ENDO_PROGMEM = "strict: checksum and sequence required";
const char kNoStore[] ENDO_PROGMEM = "no calibration store";
const char kNotTendon[] ENDO_PROGMEM = "not a tendon servo";
const char kCalNeeds[] ENDO_PROGMEM = "cal: show, jog, zero, dir, osc, save, load or reset";
const char kWatchdogNeeds[] ENDO_PROGMEM = "watchdog: off, or MS [hold|relax]";
const char kExpected[] ENDO_PROGMEM = "expected a word";
const char kWarnWatchdog[] ENDO_PROGMEM = "warning: watchdog: host silent for ";
const char kWarnI2c[] ENDO_PROGMEM = "warning: i2c error (PCA9685 not answering)";
const char kWarnCal[] ENDO_PROGMEM = "warning: calibration ";
const char kUsingDefaults[] ENDO_PROGMEM = ": using the robot file's defaults";
const char kInfoReady[] ENDO_PROGMEM =
    "info: endo-fw " ENDO_FIRMWARE_VERSION " ready, relaxed; type help";
const char kWarnNoBoard[] ENDO_PROGMEM = "warning: PCA9685 not found";
const char kHolding[] ENDO_PROGMEM = "holding";
const char kRelaxed[] ENDO_PROGMEM = "relaxed";
const char kMoving[] ENDO_PROGMEM = "moving";
const char kOff[] ENDO_PROGMEM = "off";
const char kState[] ENDO_PROGMEM = " state=";
const char kMapping[] ENDO_PROGMEM = " mapping=";
const char kSpeed[] ENDO_PROGMEM = " speed=";
const char kDuration[] ENDO_PROGMEM = " duration=";
const char kRemaining[] ENDO_PROGMEM = " move_ms=";
const char kWatchdog[] ENDO_PROGMEM = " watchdog=";
const char kTripped[] ENDO_PROGMEM = " tripped";
const char kI2cErrors[] ENDO_PROGMEM = " i2c_errors=";
const char kCalSource[] ENDO_PROGMEM = " cal=";
const char kNextSeq[] ENDO_PROGMEM = " next_seq=";
const char kStrict[] ENDO_PROGMEM = " strict=";
const char kOn[] ENDO_PROGMEM = "on";
const char kCh[] ENDO_PROGMEM = " ch=";
const char kMin[] ENDO_PROGMEM = " min=";
const char kMax[] ENDO_PROGMEM = " max=";
const char kZero[] ENDO_PROGMEM = " zero=";
const char kDir[] ENDO_PROGMEM = " dir=";
const char kAngle[] ENDO_PROGMEM = " angle=";
const char kTarget[] ENDO_PROGMEM = " target=";
const char kTicks[] ENDO_PROGMEM = " ticks=";
const char kPulse[] ENDO_PROGMEM = " pulse=";
const char kOsc[] ENDO_PROGMEM = " osc=";
const char kPrescale[] ENDO_PROGMEM = " prescale=";
const char kSaved[] ENDO_PROGMEM = " saved ";
const char kBytes[] ENDO_PROGMEM = " bytes";
const char kDefaults[] ENDO_PROGMEM = "defaults";
const char kSpace[] ENDO_PROGMEM = " ";

}  // namespace text
}  // namespace endo
