// Bumpers as a list: one-bumper results unchanged bit for bit, two symmetric bumpers.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "engine/dynamics/simulate.h"
#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

}  // namespace
}  // namespace vida::dynamics
