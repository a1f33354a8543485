// SPDX-License-Identifier: BSD-3-Clause
//! \file run_state.hpp
//! \brief Scalar state of a run that a checkpoint must carry besides the particle fields.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace amalgam {

//! One entry of the viewing-output series (what the XDMF master lists).
struct OutputRecord {
    long step{0};
    double time{0};
    std::int64_t n_particles{0};
    std::string file; //!< HDF5 file name, relative to the output folder
};

struct RunState {
    long step{0};              //!< steps taken
    double time{0};            //!< simulated time [s]
    double dt{0};              //!< the step the next step will take [s]
    double dt_first{0};        //!< first step's dt (for the collapse check) [s]
    double next_output{0};     //!< simulated time of the next viewing output [s]
    double next_checkpoint{0}; //!< simulated time of the next checkpoint [s]
    long output_index{0};      //!< number of viewing outputs written so far
    std::vector<OutputRecord> outputs; //!< the series so far (restart rebuilds the master)
};

} // namespace amalgam
