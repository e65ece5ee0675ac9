#include "endo/host/ik/ik.hpp"

namespace endo::host::ik {

IkSolver makeSolver(const RobotDescription& robot, ShapeModel model, CosseratCommand command,
                    const IkOptions& options, const mechanics::CosseratOptions& cosserat) {
  switch (model) {
    case ShapeModel::kPiecewiseConstantCurvature:
      return makeBendingSolver(robot.core, makePiecewiseConstantCurvatureModel(robot.core),
                               options);
    case ShapeModel::kCosserat:
      return makeCosseratSolver(robot, command, cosserat, options);
    default:
      return makeBendingSolver(robot.core, makeConstantCurvatureModel(robot.core), options);
  }
}

}  // namespace endo::host::ik
