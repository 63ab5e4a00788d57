#include "tsattitude/model/attitude.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>

namespace tsattitude::model {

YawPitchRoll yawPitchRoll(const Eigen::Matrix3d& station_from_body) {
  const TableAngles a = tableAnglesFromMatrix(station_from_body.transpose());
  return {a.alpha_rad, a.beta_rad, a.gamma_rad};
}

bool twoVectorAttitudeCovariance(const Eigen::Vector3d& r1, double sigma1_rad, const Eigen::Vector3d& r2,
                                 double sigma2_rad, Eigen::Matrix3d* covariance) {
  const Eigen::Matrix3d info = (Eigen::Matrix3d::Identity() - r1 * r1.transpose()) / (sigma1_rad * sigma1_rad) +
                               (Eigen::Matrix3d::Identity() - r2 * r2.transpose()) / (sigma2_rad * sigma2_rad);
  bool invertible = false;
  double det = 0;
  info.computeInverseAndDetWithCheck(*covariance, det, invertible, 1e-300);
  return invertible && covariance->allFinite() && r1.cross(r2).norm() > 1e-9;
}

bool yawPitchRollCovariance(const YawPitchRoll& ypr, const Eigen::Matrix3d& p, Eigen::Matrix3d* out) {
  const double ca = std::cos(ypr.yaw_rad), sa = std::sin(ypr.yaw_rad);
  const double cb = std::cos(ypr.pitch_rad), sb = std::sin(ypr.pitch_rad);
  if (std::abs(cb) < 1e-9) return false;
  Eigen::Matrix3d e;
  e << 0, -sa, ca * cb,  //
      0, ca, sa * cb,    //
      1, 0, -sb;
  const Eigen::Matrix3d ei = e.inverse();
  *out = ei * p * ei.transpose();
  return true;
}

}  // namespace tsattitude::model
