#include "controller/servo_config.h"

#include <cmath>

#include "common/math/rotation.h"

namespace vsgrasp {

Transform DefaultEeTCam() {
  // simulator/models/robot.xml, camera eye_in_hand: ER_c = R0 RotX(-5 deg) with
  // R0 = [-y_E x_E z_E] (image x = -y_E, image down = the jaw axis x_E), the
  // camera 6 cm along -x_E and 10 cm behind the TCP.
  Eigen::Matrix3d R0;
  R0.col(0) = -Eigen::Vector3d::UnitY();
  R0.col(1) = Eigen::Vector3d::UnitX();
  R0.col(2) = Eigen::Vector3d::UnitZ();
  Transform T = Transform::Identity();
  T.linear() = R0 * RotX(-5.0 * M_PI / 180.0);
  T.translation() = Eigen::Vector3d(-6.0, 0.0, -10.0);
  return T;
}

}  // namespace vsgrasp
