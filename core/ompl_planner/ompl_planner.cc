#include "core/ompl_planner/ompl_planner.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>

namespace vantage::ompl_planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

Eigen::Vector3d ToEigen(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1], v->values[2]};
}

// Thread safe: the ray caster's const queries are.
class ClearMotion final : public ob::MotionValidator {
 public:
  ClearMotion(const ob::SpaceInformationPtr& si,
              const visibility::RayCaster& rc)
      : ob::MotionValidator(si), rc_(rc) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return rc_.Clear(ToEigen(s1), ToEigen(s2));
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last) const override {
    if (checkMotion(s1, s2)) return true;
    last.second = 0.0;
    si_->copyState(last.first, s1);
    return false;
  }

 private:
  const visibility::RayCaster& rc_;
};

}  // namespace

absl::StatusOr<OmplPath> PlanClearPath(const visibility::RayCaster& inflated,
                                       const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b,
                                       const OmplParams& params,
                                       const CancelToken& cancel) {
  if (!(params.time_budget_s > 0) || !(params.margin_m >= 0))
    return absl::InvalidArgumentError("bad OMPL params");
  const auto t0 = std::chrono::steady_clock::now();
  OmplPath out;
  if (inflated.Clear(a, b)) {
    out.outcome = PlanOutcome::kExact;
    out.points = {a, b};
    out.length_m = (b - a).norm();
    return out;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(params.seed));
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  const Eigen::Vector3d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  bounds.setLow(0, lo.x() - params.margin_m);
  bounds.setHigh(0, hi.x() + params.margin_m);
  bounds.setLow(1, lo.y() - params.margin_m);
  bounds.setHigh(1, hi.y() + params.margin_m);
  bounds.setLow(2, lo.z());
  bounds.setHigh(2, std::max(hi.z() + params.margin_m, params.max_altitude_m));
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  const auto si = ss.getSpaceInformation();
  ss.setStateValidityChecker([&inflated](const ob::State* s) {
    const Eigen::Vector3d p = ToEigen(s);
    return inflated.Clear(p, p + Eigen::Vector3d(0, 0, 1e4));
  });
  si->setMotionValidator(std::make_shared<ClearMotion>(si, inflated));
  ob::ScopedState<> start(space), goal(space);
  for (int k = 0; k < 3; ++k) {
    start[static_cast<unsigned>(k)] = a[k];
    goal[static_cast<unsigned>(k)] = b[k];
  }
  ss.setStartAndGoalStates(start, goal);
  ss.getProblemDefinition()->setOptimizationObjective(
      std::make_shared<ob::PathLengthOptimizationObjective>(si));
  ss.setPlanner(std::make_shared<og::RRTstar>(si));
  try {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration<double>(params.time_budget_s);
    const ob::PlannerStatus st = ss.solve(ob::PlannerTerminationCondition([&] {
      return cancel.IsCancelled() ||
             std::chrono::steady_clock::now() >= deadline;
    }));
    out.solve_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    if (st == ob::PlannerStatus::EXACT_SOLUTION) {
      ss.simplifySolution();
      const og::PathGeometric& path = ss.getSolutionPath();
      for (size_t i = 0; i < path.getStateCount(); ++i)
        out.points.push_back(ToEigen(path.getState(i)));
      for (size_t i = 1; i < out.points.size(); ++i)
        out.length_m += (out.points[i] - out.points[i - 1]).norm();
      out.outcome = PlanOutcome::kExact;
    } else if (st == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
      out.outcome = PlanOutcome::kApproximate;  // not flyable
    } else if (st == ob::PlannerStatus::TIMEOUT) {
      out.outcome = PlanOutcome::kTimeout;
    } else {
      out.outcome = PlanOutcome::kInfeasible;
    }
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("OMPL: ") + e.what());
  }
  return out;
}

}  // namespace vantage::ompl_planner
