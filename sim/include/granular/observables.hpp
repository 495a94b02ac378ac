#pragma once
// Measured quantities, kept apart from the dynamics: the stress tensor,
// layer profiles in y and block-averaged error bars.
#include "granular/contact_solver.hpp"
#include "granular/grains.hpp"
#include "granular/sheared_cell.hpp"

#include <vector>

namespace granular {

// Mean x velocity per layer of the current configuration (grain centres
// binned by y / Ly); used as the streaming velocity for kinetic stresses.
std::vector<double> layer_mean_vx(const Grains& grains, const ShearedCell& cell, int layers);

// sigma = (1/V) [sum_c b (x) R/dt + sum_i m_i dv_i (x) dv_i], compressive
// positive; dv = velocity relative to the streaming velocity of the grain's layer.
Mat3 stress_tensor(const ContactSolver& solver, const Grains& grains, const ShearedCell& cell,
                   double dt, const std::vector<double>& streaming_vx);

// Volume of a sphere of radius r (centre at 0) between planes y=a and y=b.
double sphere_slab_volume(double r, double a, double b);

// Time-accumulated per-layer quantities on fractions of Ly, with the
// standard error of each layer's columns from block averages over time.
//
// Besides the running totals, the accumulate() calls are grouped into time
// blocks of equal length (equal numbers of calls); when kMaxBlocks blocks are
// full, neighbouring pairs are merged and the block length doubles, so the
// memory stays bounded whatever the run length. The error of a layer's value
// is block_average() over the values of the closed blocks, like the global
// observables in summary.json.
class LayerProfile {
public:
    static constexpr int kMaxBlocks = 256;  // a power of two

    explicit LayerProfile(int layers = 1);
    // Adds one configuration with weight `weight` (e.g. the time step). The
    // grains' and the contacts' parts are summed apart and then added, on
    // two threads if `threads` > 1: the same numbers for any count.
    void accumulate(const Grains& grains, const ShearedCell& cell, const ContactSolver& solver,
                    double dt, const std::vector<double>& streaming_vx, double weight,
                    int threads = 1);

    int layers() const { return layers_; }
    double total_weight() const { return weight_; }
    int closed_blocks() const;

    struct Row {
        double y_frac, vx_over_vshear, shear_rate_ratio, phi, tau, syy;
    };
    // target_pressure normalises syy; layers with no data give NaN.
    std::vector<Row> rows(double target_pressure) const;
    // Standard error of every column of rows() (y_frac: 0); NaN with fewer
    // than two closed blocks.
    std::vector<Row> row_errors(double target_pressure) const;

    // Raw accumulators (totals, time blocks and their bookkeeping), for checkpoints.
    std::vector<double>& raw() { return data_; }
    double& raw_weight() { return weight_; }

private:
    // One stretch of time (a block): per layer sum m vx/vshear, sum m, solid
    // volume fraction, sxy, syy (each weighted), then the stretch's weight.
    int stride() const { return 5 * layers_ + 1; }
    // data_ = totals (5 per layer) | calls per block, calls in the open block |
    //         open block (stride) | closed blocks (stride each)
    int header() const { return 5 * layers_; }
    double* stretch(int i) { return data_.data() + header() + 2 + i * stride(); }
    const double* stretch(int i) const { return data_.data() + header() + 2 + i * stride(); }
    void close_block();

    int layers_;
    double weight_ = 0.0;
    std::vector<double> data_;
    std::vector<double> contact_part_;  // scratch of accumulate(): sxy, syy per layer
};

// Error of the mean of a correlated series: the largest standard error over
// blocking levels with at least `min_blocks` blocks (Flyvbjerg–Petersen).
struct MeanWithError {
    double mean = 0.0;
    double err = 0.0;
};
MeanWithError block_average(const std::vector<double>& samples, int min_blocks = 8);

}  // namespace granular
