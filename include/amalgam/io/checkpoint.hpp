// SPDX-License-Identifier: BSD-3-Clause
//! \file checkpoint.hpp
//! \brief Checkpoint files: the full particle state in double precision plus the RunState.
//!
//! Layout of a checkpoint (HDF5, written by ParticleWriter::writeCheckpoint):
//!   /particles/<name>   one 1-D dataset per entry of Particles::realFields() (float64) and
//!                       intFields() (int32 / int64 as the field), length n_particles, in
//!                       global slab order (rank 0's owned particles first); attributes
//!                       `unit`, `description`, `allocated` (0: the field was empty, length 0)
//!   root attributes     format = "amalgam-checkpoint", format_version, code_version, deck,
//!                       dim, n_particles, real_bytes (sizeof(real) of the writer),
//!                       step, time, dt, dt_first, next_output, next_checkpoint, output_index,
//!                       n_outputs, outputs_step, outputs_time, outputs_n_particles,
//!                       outputs_file (the viewing-output series, so a restart rebuilds the
//!                       XDMF master)
//! Written as `path.tmp`; then `path` -> `path.prev` (checkpoint.keep_previous) and
//! `path.tmp` -> `path`, both renames by rank 0.
#pragma once

#include <amalgam/deck/config.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/solver/run_state.hpp>

#include <cstdint>
#include <string>

namespace amalgam {

class Communicator;

//! `<output.dir>/<prefix>_checkpoint.h5`
std::string checkpointPath(const Config& cfg);

//! What a checkpoint says about itself besides the state.
struct CheckpointInfo {
    int dim{0};
    std::int64_t n_particles{0}; //!< total over all ranks
    std::string code_version;
    std::string deck;            //!< the resolved deck of the run that wrote it
};

//! Collective. Reads `path` by slab: rank r gets the contiguous block
//! [r*N/P, (r+1)*N/P) of the N stored particles (about N/P each, any rank count), sets
//! p.n_owned to the block size and n_ghost = 0, and restores every RunState member. The
//! particles are NOT on their owner ranks afterwards: migrate them before use.
//! Fields whose `allocated` attribute is 0 are left empty.
//! Throws std::runtime_error naming the file (and the dataset) when the file is missing,
//! not a readable HDF5 file (e.g. truncated), not an amalgam checkpoint, has a field set
//! different from this build's Particles tables, has a dataset of the wrong length, or
//! (expected_dim != 0) was written for another dimension.
CheckpointInfo readCheckpoint(const std::string& path, Particles& p, RunState& state,
                              const Communicator& comm, int expected_dim = 0);

} // namespace amalgam
