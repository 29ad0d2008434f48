#include "engine/dynamics/integrator_registry.h"

#include <array>
#include <memory>

#include "engine/dynamics/exact_integrator.h"
#include "engine/dynamics/newmark_integrator.h"

namespace vida::dynamics {

namespace {

struct Entry {
  const char* name;  // in configs, on the wire, on the command line: never renamed
  IntegratorKind kind;
  std::unique_ptr<Integrator> (*make)(const model::Structure&);
};

template <typename T>
std::unique_ptr<Integrator> Make(const model::Structure& s) {
  return std::make_unique<T>(s);
}

// The registry: the only place that lists the integrators.
constexpr std::array<Entry, 2> kIntegrators = {{
    {"exact", IntegratorKind::kExact, &Make<ExactIntegrator>},
    {"newmark", IntegratorKind::kNewmark, &Make<NewmarkIntegrator>},
}};

const Entry* Find(IntegratorKind kind) {
  for (const Entry& e : kIntegrators)
    if (e.kind == kind) return &e;
  return nullptr;
}

}  // namespace

const char* Name(IntegratorKind kind) {
  const Entry* e = Find(kind);
  return e ? e->name : "?";
}

std::unique_ptr<Integrator> MakeIntegrator(const model::Structure& s, IntegratorKind kind) {
  const Entry* e = Find(kind);
  return e ? e->make(s) : nullptr;
}

Expected<IntegratorKind> IntegratorKindFromName(std::string_view name) {
  for (const Entry& e : kIntegrators)
    if (name == e.name) return e.kind;
  return Error{"must be " + IntegratorList()};
}

std::vector<std::string> IntegratorNames() {
  std::vector<std::string> names;
  for (const Entry& e : kIntegrators) names.emplace_back(e.name);
  return names;
}

std::string IntegratorList() {
  std::string s;
  for (size_t i = 0; i < kIntegrators.size(); ++i) {
    if (i > 0) s += i + 1 == kIntegrators.size() ? " or " : ", ";
    s += kIntegrators[i].name;
  }
  return s;
}

}  // namespace vida::dynamics
