// An independent reference for n_contact_steps (engine/dynamics/demands.h): the count a
// fixed-step code with "instantaneous contact" gives. It integrates M x'' + C x' + K x =
// -M r a_g(t) with Newmark's average acceleration at a fixed step dt (the record linearly
// interpolated), and after every step reverses the velocity of each bumper node that is at or
// beyond its gap and moving out (v -> -COR v), counting one flip. Nothing else: no event
// location, no sticking rule, no repositioning of the node. Slow and simple on purpose.
#pragma once

#include "engine/model/structure.h"
#include "engine/motion/record.h"

namespace vida::testing {

struct NaiveFlips {
  long flips = 0;           // all bumpers
  double beyond_time = 0;   // s, summed over the bumpers: steps ending at or beyond the gap x dt
};

// The record, then `tail` s of free vibration; the gap and COR of every bumper.
NaiveFlips NaiveFlipCount(const model::Structure& s, const motion::Record& record, double gap,
                          double cor, double dt, double tail = 0);

}  // namespace vida::testing
