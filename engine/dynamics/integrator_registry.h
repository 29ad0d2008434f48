// The integrators by name, as the impact laws are (impact_law.h): one table of name, kind and
// factory, which configs (integrator.type), the wire (the integrator options' JSON) and the
// command line (--integrator) all read. A name is part of every job's identity (the job id
// hashes the integrator options' JSON), so a registered name never changes.
//
// The table also defines Name(IntegratorKind) and MakeIntegrator() (simulation.h).
//
// Thread-safety: the table is immutable; every function may be called from any thread.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/common/expected.h"
#include "engine/dynamics/simulation.h"

namespace vida::dynamics {

// The kind registered under `name`. The error lists the registered names, to follow a key or
// an option: "must be exact or newmark".
Expected<IntegratorKind> IntegratorKindFromName(std::string_view name);

// The registered names in registry order, and as the error lists them ("exact or newmark").
std::vector<std::string> IntegratorNames();
std::string IntegratorList();

}  // namespace vida::dynamics
