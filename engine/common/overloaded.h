// std::visit over lambdas, one per alternative: std::visit(Overloaded{[](const A&) {...},
// [](const B&) {...}}, v).
#pragma once

namespace vida {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace vida
