// SPDX-License-Identifier: BSD-3-Clause
//! \file step_time_log.hpp
//! \brief The wall times of a run's steps in bounded memory, for the "late" step time of the
//! run summary: the mean over the second half of the steps, past the start-up (the first cost
//! fit, the first rebalance).
#pragma once

#include <cstddef>
#include <vector>

namespace amalgam {

//! Step times summed in blocks of stride() steps. When max_blocks blocks are full, neighbouring
//! pairs merge and the stride doubles, so memory stays bounded however long the run. The late
//! window is the second half of the blocks: exactly the second half of the steps (steps
//! n/2 + 1 ... n) while no blocks have merged, and within one block of it after.
class StepTimeLog {
public:
    explicit StepTimeLog(std::size_t max_blocks = 65536) : max_blocks_(max_blocks < 2 ? 2 : max_blocks) {}

    void add(double seconds) {
        if (in_block_ == 0) blocks_.push_back(0);
        blocks_.back() += seconds;
        if (++in_block_ == stride_) {
            in_block_ = 0;
            if (blocks_.size() == max_blocks_) {
                for (std::size_t k = 0; k < blocks_.size() / 2; ++k) blocks_[k] = blocks_[2 * k] + blocks_[2 * k + 1];
                blocks_.resize(blocks_.size() / 2);
                stride_ *= 2;
            }
        }
    }

    //! Seconds and step count of the late window (0 and 0 before the first step).
    struct Window {
        double seconds{0};
        long steps{0};
    };
    Window late() const {
        Window w;
        const std::size_t nb = blocks_.size(), half = nb / 2;
        if (nb == 0) return w;
        for (std::size_t k = half; k < nb; ++k) w.seconds += blocks_[k];
        const long last = in_block_ > 0 ? in_block_ : stride_;
        w.steps = static_cast<long>(nb - half - 1) * stride_ + last;
        return w;
    }

    long stride() const { return stride_; }
    std::size_t blocks() const { return blocks_.size(); }

private:
    std::size_t max_blocks_;
    std::vector<double> blocks_;
    long stride_{1}, in_block_{0};
};

} // namespace amalgam
