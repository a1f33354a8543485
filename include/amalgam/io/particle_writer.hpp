// SPDX-License-Identifier: BSD-3-Clause
//! \file particle_writer.hpp
//! \brief Viewing output (HDF5 + XDMF, one file per step) and checkpoints (HDF5, double).
//!
//! Every member function here is collective over the Communicator: call it on every rank,
//! also on ranks that own no particles. Files are written through MPI-IO with collective
//! transfers; each rank writes its owned slots [0, n_owned) as one slab at the offset
//! `exclusiveScan(n_owned)`. Files appear under their final name only when complete (written
//! as `<name>.tmp`, renamed by rank 0 after a barrier).
//!
//! Viewing output, per call of writeOutput (NNNNNN = RunState::output_index, 6 digits):
//!   `<output.dir>/<prefix>_NNNNNN.h5`  datasets x (N x 3) + output.fields, attributes
//!                                      time, step, dim, n_particles, code_version, deck;
//!                                      per dataset `unit` and `description`
//!   `<output.dir>/<prefix>_NNNNNN.xmf` that step alone
//!   `<output.dir>/<prefix>.xmf`        master: Temporal collection of every output so far
//!                                      (open this one in ParaView with "XDMF Reader")
//! Checkpoints: see checkpoint.hpp for the file layout.
#pragma once

#include <amalgam/deck/config.hpp>
#include <amalgam/io/output_layout.hpp>
#include <amalgam/io/xdmf.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/solver/run_state.hpp>

#include <map>
#include <string>
#include <vector>

namespace amalgam {

class Communicator;

class ParticleWriter {
public:
    //! Throws std::invalid_argument on an unknown name in cfg.output.fields (on every rank).
    ParticleWriter(const Config& cfg, const Communicator& comm);

    //! Write viewing output number state.output_index (HDF5 + per-step .xmf), rewrite the
    //! master .xmf, append an OutputRecord to state.outputs and increment output_index.
    void writeOutput(Particles& p, RunState& state);

    //! Write a full-state checkpoint to `path` (see checkpoint.hpp). With
    //! checkpoint.keep_previous an existing `path` is kept as `path.prev`.
    void writeCheckpoint(Particles& p, const RunState& state, const std::string& path);
    //! Same, at checkpointPath(cfg).
    void writeCheckpoint(Particles& p, const RunState& state);

    //! Rank 0 rewrites the master .xmf from state.outputs (e.g. after a restart). For
    //! outputs this writer did not write, the layout is read back from the HDF5 file;
    //! records whose file is missing are left out (with a warning on stderr).
    void writeMaster(const RunState& state);

    const OutputLayout& layout() const { return layout_; }
    //! `<output.dir>/<prefix>_NNNNNN.h5`
    std::string outputPath(long index) const;
    //! `<output.dir>/<prefix>.xmf`
    std::string masterPath() const;

private:
    void ensureOutputDir() const;
    //! Rank 0 only: write the master for `outputs`; returns an error message ("" if fine).
    std::string writeMasterRoot(const std::vector<OutputRecord>& outputs);

    Config cfg_;
    const Communicator& comm_;
    OutputLayout layout_;
    std::map<std::string, OutputLayout> written_; //!< file basename -> layout (rank 0 cache)
};

} // namespace amalgam
