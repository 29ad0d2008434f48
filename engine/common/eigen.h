// The one place vida names Eigen types. Everything numeric uses these aliases.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>

namespace vida {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Index = Eigen::Index;

}  // namespace vida
