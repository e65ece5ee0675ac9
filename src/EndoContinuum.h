/**
 * @file EndoContinuum.h
 * @brief The ENDO continuum robot library: include this one header in a sketch.
 *
 * - endo::EndoRobot: drive the robot from your sketch (poses, segments, servos, gripper),
 *   smooth synchronized non-blocking motion; call update() from loop().
 * - endo::SerialRobot: the same behind the serial line protocol (docs/protocol.md), with the
 *   calibration kept in EEPROM.
 * - endo::Pca9685: the PWM board driver on its own.
 * - Continuum (EndoContinuumV1.h): the v1.0 library's class, for old sketches.
 */
#ifndef ENDO_CONTINUUM_H
#define ENDO_CONTINUUM_H

#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/core/base_plane.h"
#include "endo/core/calibration.h"
#include "endo/core/controller.h"
#include "endo/core/mapping.h"
#include "endo/core/protocol.h"
#include "endo/core/robot_config.h"
#include "endo/firmware/endo_robot.h"
#include "endo/firmware/pca9685.h"

#endif  // ENDO_CONTINUUM_H
