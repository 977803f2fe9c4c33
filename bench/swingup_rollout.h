#pragma once
// The rollout the simulation benchmarks time: a 15 s closed-loop swing-up (swingup-tuned,
// ω = 3.36 rad/s, K_e = 0.47, R = 1.1, kick θ̇ = 1 rad/s) with both neighbouring bars watched
// for capture and closest approach, not stopping at capture, so the whole 15 s is integrated
// (its stick-slip friction makes ~33 restarts). No output samples; rtol = atol = 1e-9.

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"

namespace brachio::bench {

struct SwingUpRollout {
  SwingUpRollout()
      : model(model::LoadModel("swingup-tuned")),
        source(control::TargetDynamicsLaw(model.parameters, control::TargetDynamics::SwingUp(3.36, 0.47, 1.1))),
        x0(sim::ApplyElbowImpulse(model.parameters, model::State::Zero(), 1.0)) {
    options.t_final = 15.0;
    options.bars = {{0.6, 0.0}, {-0.6, 0.0}};
    options.stop_at_capture = false;
    options.stop_at_joint_limit = false;
    options.output_rate = 0.0;
    options.integrator.rtol = options.integrator.atol = 1e-9;
  }
  sim::SimulationResult Run() const { return sim::Simulate(model.parameters, source, x0, options); }

  model::RobotModel model;
  control::LawVoltage source;
  sim::SimulationOptions options;
  model::State x0;
};

}  // namespace brachio::bench
