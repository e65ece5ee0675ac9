/**
 * @file Endo-Continuum-Robot.h
 * @brief v1.0's header name: a sketch written for the v1.0 library (`#include
 * <Endo-Continuum-Robot.h>`) compiles against this library unchanged and gets v1.0's
 * `Continuum` class (EndoContinuumV1.h, which documents the few differences).
 */
#ifndef ENDO_CONTINUUM_ROBOT_V1_NAME_H
#define ENDO_CONTINUUM_ROBOT_V1_NAME_H

#include "EndoContinuumV1.h"

#endif  // ENDO_CONTINUUM_ROBOT_V1_NAME_H
