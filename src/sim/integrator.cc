#include <stdexcept>
#include <string_view>

#include "cvodes_adapter_internal.h"

namespace brachio::sim {

std::unique_ptr<Integrator> MakeErkIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options);
std::unique_ptr<Integrator> MakeDopri5Integrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options);

void Integrator::EnableSensitivities(const int*, int, const double*) {
  throw std::logic_error("this integrator has no forward sensitivities (dopri5 and CVODES have)");
}
bool Integrator::ResetSensitivities(const double*) {
  throw std::logic_error("this integrator has no forward sensitivities (dopri5 and CVODES have)");
}
bool Integrator::Sensitivities(double*) const { return false; }

std::unique_ptr<Integrator> MakeIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options) {
  switch (options.method) {
    case OdeMethod::kAdams:
    case OdeMethod::kBdf: return std::make_unique<CvodesIntegrator>(n, n_guards, system, options);
    case OdeMethod::kDopri5: return MakeDopri5Integrator(n, n_guards, system, options);
    case OdeMethod::kArkodeVerner65:
    case OdeMethod::kArkodeFehlberg78:
    case OdeMethod::kArkodeDopri5: return MakeErkIntegrator(n, n_guards, system, options);
  }
  throw std::logic_error("MakeIntegrator: unknown method");
}

}  // namespace brachio::sim
