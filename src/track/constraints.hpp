#pragma once
// Constraints applied after each iteration's step (the paper's joint limits, plus
// velocity limits and self-collision). Joint limits live in body (clampToLimits).
#include "hulltrack/body.hpp"
#include "hulltrack/tracker.hpp"

namespace hulltrack::detail {

// Pulls `pose` back towards `frame_start` so that no DOF group changed more than the
// per-frame velocity limits allow over `frames` frames (more than 1 when the frames before
// were not tracked, so the body moved for that long). Returns true when it had to.
bool limitVelocity(const BodyModel& model, const Pose& frame_start, const TrackerOptions& options,
                   Pose* pose, double frames = 1);

// Largest surface overlap (m) of the guarded segment pairs, for `data` (after FK).
double selfPenetration(const BodyModel& model, const BodyData& data);

// When a step made a limb pass into the torso or another limb (overlap beyond the
// tolerance and deeper than before the step), that limb's joints go back to `before`.
// Returns true when a limb was held back. `before_data` and `scratch` are FK buffers.
bool preventSelfCollision(const BodyModel& model, const Pose& before, const TrackerOptions& options,
                          Pose* after, BodyData& before_data, BodyData& scratch);

}  // namespace hulltrack::detail
