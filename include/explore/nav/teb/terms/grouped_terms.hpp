#pragma once
// The cost terms stacked into one residual block per band pose and one per band step. Ceres's
// fixed cost per residual block dominated a cost evaluation of the band, which the projected line
// search repeats about 60 times per solve; grouped, a band of n poses has 3n blocks instead of 8n.
// A group only stacks its terms' residuals (the sum of squares is unchanged); each formula is in
// its term's file. Absent terms (a second footprint circle, the kinematics of a holonomic robot,
// the midpoint of the first step) give zero residuals.

#include "explore/nav/teb/terms/kinematics_term.hpp"
#include "explore/nav/teb/terms/obstacle_term.hpp"
#include "explore/nav/teb/terms/path_term.hpp"
#include "explore/nav/teb/terms/time_term.hpp"
#include "explore/nav/teb/terms/velocity_term.hpp"

namespace explore::nav::teb {

/// An interior pose's terms: path following (2 residuals), then the clearance of each footprint
/// circle (2 each, up to 2 circles: front and back at the same offset are one circle).
/// Parameters: the pose (x, y, yaw).
struct PoseTerms {
  static constexpr int kResiduals = 6;
  PoseTerms(const PathTerm& path, const ObstacleTerm& front, const ObstacleTerm& back)
      : path(path), front(front), back(back), two_circles(back.offset_m != front.offset_m) {}
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    path(pose, r);
    front(pose, r + 2);
    if (two_circles) {
      back(pose, r + 4);
    } else {
      r[4] = r[5] = T(0.0);
    }
    return true;
  }
  PathTerm path;
  ObstacleTerm front, back;
  bool two_circles;
};

/// A step's terms from pose a to pose b over dt: time (1 residual), velocity (4), the clearance
/// at the step's midpoint of each footprint circle (2 each, up to 2, as in PoseTerms), and for a
/// differential drive the kinematics (2). Parameters: a, b (x, y, yaw) and dt.
struct StepTerms {
  static constexpr int kResiduals = 11;
  StepTerms(const TimeTerm& time, const VelocityTerm& velocity, const ObstacleTerm& front,
            const ObstacleTerm& back, const KinematicsTerm& kinematics, bool midpoint,
            bool nonholonomic)
      : time(time),
        velocity(velocity),
        front(front),
        back(back),
        kinematics(kinematics),
        midpoint(midpoint),
        two_circles(back.offset_m != front.offset_m),
        nonholonomic(nonholonomic) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* dt, T* r) const {
    time(dt, r);
    velocity(a, b, dt, r + 1);
    for (int k = 5; k < kResiduals; ++k) r[k] = T(0.0);
    if (midpoint) {
      front(a, b, r + 5);
      if (two_circles) back(a, b, r + 7);
    }
    if (nonholonomic) kinematics(a, b, r + 9);
    return true;
  }
  TimeTerm time;
  VelocityTerm velocity;
  ObstacleMidpointTerm front, back;
  KinematicsTerm kinematics;
  bool midpoint, two_circles, nonholonomic;
};

}  // namespace explore::nav::teb
