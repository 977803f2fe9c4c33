#pragma once
// Internal to the library: MuJoCo behind one class (src/interop/mujoco_adapter.cc is the only
// file that includes <mujoco/mujoco.h>).

#include <memory>
#include <string>

#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"

namespace brachio::interop::internal {

/// A MuJoCo model of the two-link robot loaded from MJCF text, stepped with the elbow's control
/// v_r(t, x) from a VoltageSource evaluated at every integrator stage.
class MujocoPlant {
 public:
  /// Throws std::runtime_error with MuJoCo's message when the text does not load.
  explicit MujocoPlant(const std::string& mjcf);
  ~MujocoPlant();
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  void Reset(const model::State& x, const control::VoltageSource* source);
  /// One step of the model's integrator. False when MuJoCo reported a warning (a bad state).
  bool Step();
  double time() const;
  model::State state() const;
  /// The power of the joint forces other than gravity and inertia, (actuator + passive +
  /// constraint)·q̇, W.
  double Power() const;
  double timestep() const;
  void set_timestep(double step);

  static std::string Version();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brachio::interop::internal
