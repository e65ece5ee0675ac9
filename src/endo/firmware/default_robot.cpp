// The default ENDO robot, compiled once: the generated header defines it with internal linkage.
#include "default_robot.h"

#include "endo_robot.h"

namespace endo {

const RobotConfig* defaultRobot_P() { return &kEndoRobot; }

const BoardConfig* defaultBoard_P() { return &kEndoBoard; }

Mapping defaultMapping() { return kEndoRobotMapping; }

}  // namespace endo
