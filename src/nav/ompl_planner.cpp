#include "explore/nav/ompl_planner.hpp"

#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <memory>

namespace explore::nav {

namespace ob = ompl::base;
namespace og = ompl::geometric;

PlanResult PlanWithOmpl(const Costmap& costmap, const Eigen::Vector2d& start_m,
                        const Eigen::Vector2d& goal_m, const OmplOptions& options) {
  PlanResult result;
  int sx, sy, gx, gy;
  costmap.WorldToCell(start_m.x(), start_m.y(), &sx, &sy);
  costmap.WorldToCell(goal_m.x(), goal_m.y(), &gx, &gy);
  if (!costmap.InBounds(sx, sy)) {
    result.status = PlanStatus::kStartOutOfMap;
    return result;
  }
  if (!costmap.InBounds(gx, gy)) {
    result.status = PlanStatus::kGoalOutOfMap;
    return result;
  }
  auto valid_cell = [&](int cx, int cy) {
    return costmap.InBounds(cx, cy) && costmap.cost(cx, cy) <= options.max_cost;
  };
  if (!valid_cell(sx, sy)) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  if (!valid_cell(gx, gy)) {
    result.status = PlanStatus::kGoalBlocked;
    return result;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(options.seed);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, costmap.origin_x_m());
  bounds.setLow(1, costmap.origin_y_m());
  bounds.setHigh(0, costmap.origin_x_m() + costmap.width() * costmap.resolution_m());
  bounds.setHigh(1, costmap.origin_y_m() + costmap.height() * costmap.resolution_m());
  space->setBounds(bounds);
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker([&](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    int cx, cy;
    costmap.WorldToCell(v->values[0], v->values[1], &cx, &cy);
    return valid_cell(cx, cy);
  });
  const double extent = space->getMaximumExtent();
  setup.getSpaceInformation()->setStateValidityCheckingResolution(
      options.check_resolution_m / std::max(extent, 1e-9));
  ob::ScopedState<> start(space), goal(space);
  start[0] = start_m.x();
  start[1] = start_m.y();
  goal[0] = goal_m.x();
  goal[1] = goal_m.y();
  setup.setStartAndGoalStates(start, goal, costmap.resolution_m());
  setup.setOptimizationObjective(
      std::make_shared<ob::PathLengthOptimizationObjective>(setup.getSpaceInformation()));
  auto planner = std::make_shared<og::InformedRRTstar>(setup.getSpaceInformation());
  planner->setRange(options.range_m);
  setup.setPlanner(planner);
  const ob::PlannerStatus status = setup.solve(options.time_budget_s);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.status = status == ob::PlannerStatus::TIMEOUT || status == ob::PlannerStatus::APPROXIMATE_SOLUTION
                        ? PlanStatus::kTimedOut
                        : PlanStatus::kNoPath;
    return result;
  }
  const og::PathGeometric& path = setup.getSolutionPath();
  for (size_t i = 0; i < path.getStateCount(); ++i) {
    const auto* v = path.getState(i)->as<ob::RealVectorStateSpace::StateType>();
    const Eigen::Vector2d p(v->values[0], v->values[1]);
    if (!result.path_m.empty()) result.length_m += (p - result.path_m.back()).norm();
    result.path_m.push_back(p);
    int cx, cy;
    costmap.WorldToCell(p.x(), p.y(), &cx, &cy);
    result.cells.emplace_back(cx, cy);
  }
  result.cost = result.length_m;
  result.status = PlanStatus::kSuccess;
  return result;
}

}  // namespace explore::nav
