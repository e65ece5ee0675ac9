/**
 * @file ik.hpp
 * @brief One entry point to the IK solvers for the CLI, the browser view and Python: a solver
 *        for a shape model (cc, pcc, cosserat) and, for Cosserat, a command space.
 */
#pragma once

#include "endo/host/ik/cosserat_model.hpp"
#include "endo/host/ik/solver.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::ik {

/**
 * A solver for a model. Constant and piecewise constant curvature solve in the bending chart
 * with analytic Jacobians; Cosserat solves the rod (loads and tolerances in `cosserat`) in
 * the given command space.
 * @param robot    robot file (geometry, servos, physics, calibration)
 * @param model    shape model that predicts the tip
 * @param command  Cosserat only: configuration through the mapping, or tendon displacements
 * @param options  goal, tolerances, mapping and constraints
 * @param cosserat Cosserat only: gravity, tip load, tolerances of the rod solves
 */
IkSolver makeSolver(const RobotDescription& robot, ShapeModel model, CosseratCommand command,
                    const IkOptions& options,
                    const mechanics::CosseratOptions& cosserat = ikCosseratOptions());

}  // namespace endo::host::ik
