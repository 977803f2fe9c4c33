// MuJoCo's C API, behind one class: the only file that includes <mujoco/mujoco.h>.
#include <mujoco/mujoco.h>

#include <fmt/format.h>

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "interop/mujoco_adapter_internal.h"

namespace brachio::interop::internal {
namespace {

// mjcb_control is one global: the plant being stepped on this thread says what drives it.
thread_local const control::VoltageSource* tls_source = nullptr;

void ControlCallback(const mjModel* m, mjData* d) {
  if (tls_source == nullptr || m->nu < 1) return;
  model::State x;
  x << d->qpos[0], d->qpos[1], d->qvel[0], d->qvel[1];
  d->ctrl[0] = tls_source->Voltage(d->time, x, model::VelocitySign(x));
}

std::once_flag install_callback;

}  // namespace

struct MujocoPlant::Impl {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  const control::VoltageSource* source = nullptr;
};

MujocoPlant::MujocoPlant(const std::string& mjcf) : impl_(std::make_unique<Impl>()) {
  std::call_once(install_callback, [] { mjcb_control = ControlCallback; });
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "brachio-model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(mjcf.size())) != 0) {
    throw std::runtime_error("MuJoCo: could not make the model file in its virtual file system");
  }
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], mjcf.data(), mjcf.size());
  char error[1000] = "";
  impl_->model = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (impl_->model == nullptr) throw std::runtime_error(std::string("MuJoCo refused the model: ") + error);
  if (impl_->model->nq != 2 || impl_->model->nv != 2) {
    mj_deleteModel(impl_->model);
    throw std::runtime_error("MuJoCo: expected a model with two hinge joints");
  }
  impl_->data = mj_makeData(impl_->model);
}

MujocoPlant::~MujocoPlant() {
  if (impl_->data != nullptr) mj_deleteData(impl_->data);
  if (impl_->model != nullptr) mj_deleteModel(impl_->model);
}

void MujocoPlant::Reset(const model::State& x, const control::VoltageSource* source) {
  mj_resetData(impl_->model, impl_->data);
  impl_->source = source;
  impl_->data->qpos[0] = x[0];
  impl_->data->qpos[1] = x[1];
  impl_->data->qvel[0] = x[2];
  impl_->data->qvel[1] = x[3];
  impl_->data->time = 0.0;
}

bool MujocoPlant::Step() {
  tls_source = impl_->source;
  int before = 0;
  for (int i = 0; i < mjNWARNING; ++i) before += impl_->data->warning[i].number;
  mj_step(impl_->model, impl_->data);
  int after = 0;
  for (int i = 0; i < mjNWARNING; ++i) after += impl_->data->warning[i].number;
  tls_source = nullptr;
  return after == before;
}

double MujocoPlant::Power() const {
  tls_source = impl_->source;
  mj_forward(impl_->model, impl_->data);
  tls_source = nullptr;
  const mjData* d = impl_->data;
  double p = 0.0;
  for (int i = 0; i < 2; ++i) p += (d->qfrc_actuator[i] + d->qfrc_passive[i] + d->qfrc_constraint[i]) * d->qvel[i];
  return p;
}

double MujocoPlant::time() const { return impl_->data->time; }

model::State MujocoPlant::state() const {
  model::State x;
  x << impl_->data->qpos[0], impl_->data->qpos[1], impl_->data->qvel[0], impl_->data->qvel[1];
  return x;
}

double MujocoPlant::timestep() const { return impl_->model->opt.timestep; }
void MujocoPlant::set_timestep(double step) { impl_->model->opt.timestep = step; }

std::string MujocoPlant::Version() {
  const int v = mj_version();
  return fmt::format("{}.{}.{}", v / 100, (v / 10) % 10, v % 10);
}

}  // namespace brachio::interop::internal
