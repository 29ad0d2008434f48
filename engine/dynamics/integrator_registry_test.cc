// The integrator registry: every name maps to its kind and back, the factory makes that kind,
// and a name not in the table is an error that lists the names.
#include "engine/dynamics/integrator_registry.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/model/structure.h"
#include "engine/testing/test_models.h"

namespace vida::dynamics {
namespace {

TEST(IntegratorRegistry, FindsEachIntegratorByNameAndMakesIt) {
  const model::Structure s = model::Structure::Build(testing::PaperModel()).value();
  for (const std::string& name : IntegratorNames()) {
    const auto kind = IntegratorKindFromName(name);
    ASSERT_TRUE(kind) << name;
    EXPECT_EQ(Name(*kind), name);
    const auto integrator = MakeIntegrator(s, *kind);
    ASSERT_NE(integrator, nullptr) << name;
    EXPECT_EQ(integrator->kind(), *kind);
  }
}

TEST(IntegratorRegistry, NamesAreThoseJobIdentitiesHash) {
  // The integrator options' JSON carries these names and job ids hash it: renaming one
  // would give every stored job a new identity.
  EXPECT_EQ(IntegratorNames(), (std::vector<std::string>{"exact", "newmark"}));
  EXPECT_STREQ(Name(IntegratorKind::kExact), "exact");
  EXPECT_STREQ(Name(IntegratorKind::kNewmark), "newmark");
  EXPECT_EQ(IntegratorList(), "exact or newmark");
}

TEST(IntegratorRegistry, AnUnknownNameListsTheKnownOnes) {
  for (const char* name : {"rk4", "Exact", "", "newmark "}) {
    const auto kind = IntegratorKindFromName(name);
    ASSERT_FALSE(kind) << name;
    EXPECT_EQ(kind.error(), "must be exact or newmark") << name;
  }
}

}  // namespace
}  // namespace vida::dynamics
