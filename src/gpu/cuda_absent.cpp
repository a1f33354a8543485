// SPDX-License-Identifier: BSD-3-Clause
//! \file cuda_absent.cpp
//! \brief The CUDA backend's entry points in a build without CUDA: no device, and a stepper
//! whose constructor says so. With AMALGAM_ENABLE_CUDA the real ones live in cuda/.
#include <amalgam/core/config.hpp>

#if !AMALGAM_ENABLE_CUDA
#include <amalgam/gpu/cuda_fluid.hpp>

#include <stdexcept>

namespace amalgam::gpu {

bool cudaDeviceAvailable(std::string* why) {
    if (why) *why = "amalgam was built without CUDA (AMALGAM_ENABLE_CUDA=OFF)";
    return false;
}

std::string cudaDeviceDescription() { return {}; }

struct CudaFluidStepper::Impl {};

CudaFluidStepper::CudaFluidStepper(const Config&, const FluidParams&, StepperOptions) {
    throw std::runtime_error("the CUDA backend is not built: reconfigure with -DAMALGAM_ENABLE_CUDA=ON");
}
CudaFluidStepper::~CudaFluidStepper() = default;
void CudaFluidStepper::upload(const Particles&) {}
void CudaFluidStepper::upload(const Particles&, const GhostPlan&, GhostExchange) {}
void CudaFluidStepper::uploadSlots(const Particles&) {}
void CudaFluidStepper::download(Particles&) const {}
std::size_t CudaFluidStepper::size() const { return 0; }
std::size_t CudaFluidStepper::ownedSize() const { return 0; }
void CudaFluidStepper::rebuildNeighbors() {}
void CudaFluidStepper::computeDensitySummation() {}
void CudaFluidStepper::computeWalls() {}
void CudaFluidStepper::computeForces(double) {}
void CudaFluidStepper::kickDrift(double) {}
void CudaFluidStepper::finalKick(double) {}
void CudaFluidStepper::evaluate() {}
bool CudaFluidStepper::hasSolids() const { return false; }
void CudaFluidStepper::computeSolidPredict(double) {}
void CudaFluidStepper::computeSolidCorrection() {}
void CudaFluidStepper::computeSolidForces(double) {}
void CudaFluidStepper::computeSolidCorrect(double) {}
void CudaFluidStepper::downloadHalfStepDensity(std::vector<real>& rho_half) const { rho_half.clear(); }
void CudaFluidStepper::downloadHalfStepVelocity(std::vector<real>& vx, std::vector<real>& vy,
                                                std::vector<real>& vz) const {
    vx.clear();
    vy.clear();
    vz.clear();
}
CheckResult CudaFluidStepper::check() { return {}; }
StepMaxima CudaFluidStepper::maxima() { return {}; }
double CudaFluidStepper::computeTimeStep(std::string&) { return 0; }
StepReport CudaFluidStepper::step(double) { return {}; }
void CudaFluidStepper::synchronize() const {}
const StageTimes& CudaFluidStepper::stageTimes() const {
    static StageTimes t;
    return t;
}
void CudaFluidStepper::resetStageTimes() {}
void CudaFluidStepper::setTimeStages(bool) {}
DeviceCeilings measureDeviceCeilings() { return {}; }
std::size_t CudaFluidStepper::deviceBytes() const { return 0; }
NeighborStats CudaFluidStepper::neighborStats() { return {}; }
bool CudaFluidStepper::leanPairs() const { return false; }
const StepperOptions& CudaFluidStepper::options() const {
    static StepperOptions o;
    return o;
}

} // namespace amalgam::gpu
#endif
