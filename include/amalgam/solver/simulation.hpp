// SPDX-License-Identifier: BSD-3-Clause
//! \file simulation.hpp
//! \brief One run: scene, time loop (kick-drift-kick leapfrog, adaptive dt), run-time checks,
//! output, checkpoints, progress line.
//!
//! The step is a list of stages (model.md, Algorithm 2). Each stage names the ghost field
//! groups its neighbour sums read (FieldGroup); the communicator refreshes exactly those.
#pragma once

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/config.hpp>
#include <amalgam/fluid/interact.hpp>
#include <amalgam/neighbor/cell_list.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/solver/run_state.hpp>

#include <memory>
#include <stdexcept>
#include <string>

namespace amalgam {

class ParticleWriter;

//! Thrown when a run-time check fails; the last good state has been written.
struct InstabilityError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

//! Exit codes of `amalgam`.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2, kExitUnstable = 3 };

struct StepTimings {
    double grid{0}, density{0}, wall{0}, forces{0}, integrate{0}, checks{0}, output{0};
};

class Simulation {
public:
    Simulation(const Config& cfg, const Communicator& comm);
    ~Simulation();

    //! Build the particles from the deck and evaluate the first forces.
    void initialize();
    //! Continue from a checkpoint written by a run of the same deck.
    void restart(const std::string& checkpoint);

    //! Run to time.end (or until the wall limit, the stop file or max_steps).
    //! Returns an ExitCode. Writes outputs and checkpoints on the way.
    int run();

    //! Steps (no outputs) until the simulated time reaches `t_target` exactly (the last
    //! step is shortened). Throws InstabilityError like step().
    void advance(double t_target);

    //! One step; throws InstabilityError (after writing the last good state) on failure.
    void step();

    Particles& particles() { return p_; }
    const RunState& state() const { return st_; }
    const Config& config() const { return cfg_; }
    const StepTimings& timings() const { return t_; }
    const std::string& dtLimiter() const { return limiter_; }
    const FluidParams& fluidParams() const { return fp_; }

    //! Stages, exposed for tests and the GPU backend's comparisons.
    void rebuildNeighbors();
    void computeDensitySummation();
    void computeWalls();
    void computeForces();
    double computeTimeStep(std::string& limiter) const;

    //! Writes a viewing output now.
    void writeOutput();
    //! Writes a checkpoint now (to the configured path unless one is given).
    void writeCheckpoint(const std::string& path = "");

private:
    FluidView view() const;
    void evaluate();  //!< rebuild + density/walls/forces at the current state
    void check(const char* where);
    void fail(const std::string& msg);
    void progress(bool force);

    Config cfg_;
    const Communicator& comm_;
    Particles p_;
    Particles backup_;
    RunState st_;
    RunState st_backup_;
    CellList cells_;
    FluidParams fp_;
    std::unique_ptr<ParticleWriter> writer_;
    std::vector<real> wvx_, wvy_, wvz_;       //!< wall no-slip velocities (scratch)
    std::vector<real> vhx_, vhy_, vhz_, rhoh_; //!< half-step velocity and density (scratch)
    StepTimings t_;
    std::string limiter_;
    double wall_start_{0}, last_progress_{0}, last_checkpoint_wall_{0}, run_start_time_{0};
    long steps_this_run_{0};
    double particle_steps_{0};
};

} // namespace amalgam
