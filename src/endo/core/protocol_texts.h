/**
 * @file protocol_texts.h
 * @brief The protocol's fixed texts, in flash (progmem.h): defined once (protocol_texts.cpp)
 * and shared by the line handling, the reply writer and the command handlers. Private to
 * the protocol's files.
 */
#ifndef ENDO_CORE_PROTOCOL_TEXTS_H
#define ENDO_CORE_PROTOCOL_TEXTS_H

#include "progmem.h"

namespace endo {
namespace text {

extern const char kOk[] ENDO_PROGMEM;
extern const char kError[] ENDO_PROGMEM;
extern const char kField[] ENDO_PROGMEM;
extern const char kMove[] ENDO_PROGMEM;
extern const char kMs[] ENDO_PROGMEM;
extern const char kMsComma[] ENDO_PROGMEM;
extern const char kClamped[] ENDO_PROGMEM;
extern const char kClampedKey[] ENDO_PROGMEM;
extern const char kCommands[] ENDO_PROGMEM;
extern const char kVersion[] ENDO_PROGMEM;
extern const char kSegments[] ENDO_PROGMEM;
extern const char kServos[] ENDO_PROGMEM;
extern const char kInflight[] ENDO_PROGMEM;
extern const char kQueue[] ENDO_PROGMEM;
extern const char kOptEeprom[] ENDO_PROGMEM;
extern const char kOptGripper[] ENDO_PROGMEM;
extern const char kInfo[] ENDO_PROGMEM;
extern const char kUnknownPose[] ENDO_PROGMEM;
extern const char kUnknownPoseCal[] ENDO_PROGMEM;
extern const char kSequence[] ENDO_PROGMEM;
extern const char kStrictNeeds[] ENDO_PROGMEM;
extern const char kNoStore[] ENDO_PROGMEM;
extern const char kNotTendon[] ENDO_PROGMEM;
extern const char kCalNeeds[] ENDO_PROGMEM;
extern const char kWatchdogNeeds[] ENDO_PROGMEM;
extern const char kExpected[] ENDO_PROGMEM;
extern const char kWarnWatchdog[] ENDO_PROGMEM;
extern const char kWarnI2c[] ENDO_PROGMEM;
extern const char kWarnCal[] ENDO_PROGMEM;
extern const char kUsingDefaults[] ENDO_PROGMEM;
extern const char kInfoReady[] ENDO_PROGMEM;
extern const char kWarnNoBoard[] ENDO_PROGMEM;
extern const char kHolding[] ENDO_PROGMEM;
extern const char kRelaxed[] ENDO_PROGMEM;
extern const char kMoving[] ENDO_PROGMEM;
extern const char kOff[] ENDO_PROGMEM;
extern const char kState[] ENDO_PROGMEM;
extern const char kMapping[] ENDO_PROGMEM;
extern const char kSpeed[] ENDO_PROGMEM;
extern const char kDuration[] ENDO_PROGMEM;
extern const char kRemaining[] ENDO_PROGMEM;
extern const char kWatchdog[] ENDO_PROGMEM;
extern const char kTripped[] ENDO_PROGMEM;
extern const char kI2cErrors[] ENDO_PROGMEM;
extern const char kCalSource[] ENDO_PROGMEM;
extern const char kNextSeq[] ENDO_PROGMEM;
extern const char kStrict[] ENDO_PROGMEM;
extern const char kOn[] ENDO_PROGMEM;
extern const char kCh[] ENDO_PROGMEM;
extern const char kMin[] ENDO_PROGMEM;
extern const char kMax[] ENDO_PROGMEM;
extern const char kZero[] ENDO_PROGMEM;
extern const char kDir[] ENDO_PROGMEM;
extern const char kAngle[] ENDO_PROGMEM;
extern const char kTarget[] ENDO_PROGMEM;
extern const char kTicks[] ENDO_PROGMEM;
extern const char kPulse[] ENDO_PROGMEM;
extern const char kOsc[] ENDO_PROGMEM;
extern const char kPrescale[] ENDO_PROGMEM;
extern const char kSaved[] ENDO_PROGMEM;
extern const char kBytes[] ENDO_PROGMEM;
extern const char kDefaults[] ENDO_PROGMEM;
extern const char kSpace[] ENDO_PROGMEM;

}  // namespace text
}  // namespace endo

#endif  // ENDO_CORE_PROTOCOL_TEXTS_H
