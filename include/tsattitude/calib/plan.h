// Calibration plans (docs/calibration.md "The plan"): the poses a bench drives, in an order that keeps the table's
// travel short, and the 1σ every parameter will get from them under the sensor file's noise, from the Jacobian at
// the nominal model (ideal camera, nominal mounting), so that plans can be compared before the bench moves.
// Pure computation. Angles in degrees where named _deg.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "tsattitude/base/result.h"
#include "tsattitude/calib/calibrate.h"
#include "tsattitude/calib/sensor.h"
#include "tsattitude/formats/observations.h"

namespace tsattitude::calib {

struct PlanPose {
  formats::Step step = formats::Step::kImaging;
  double alpha_deg = 0, beta_deg = 0, gamma_deg = 0;
};

// "paper": α −15..15 × β −12..12 in 2° steps (208 imaging poses), β × γ −10..10 in 5° steps (25 inclinometer
// poses); "roll": the same with the roll axis at −10° and +10° on alternate imaging rows. Serpentine order,
// reference first. Empty for an unknown name. (sim::benchPlan drives the same poses; a test keeps them equal.)
std::vector<PlanPose> calibrationPlan(const std::string& name);

// Table travel of a pose sequence: the sum over moves of the largest axis change (the axes turn together).
double tableTravelDeg(const std::vector<PlanPose>& poses);

struct PlanPrediction {
  std::string name;
  std::vector<PlanPose> poses;
  int imaging_poses = 0, imaging_on_sensor = 0, inclinometer_poses = 0;
  double travel_deg = 0;         // in the plan's order
  double raster_travel_deg = 0;  // the same poses row by row, each row from its start (the paper's order)
  Eigen::Matrix<double, kImagingParamCount, 1> imaging_sigma;  // ImagingParam order
  Eigen::Vector3d inclinometer_from_table_sigma_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d attitude_sigma_deg = Eigen::Vector3d::Zero();  // what the calibration would add (yaw, pitch, roll)
};

Result<PlanPrediction> predictPlan(const std::string& name, const SensorDescription& sensor);

}  // namespace tsattitude::calib
