#pragma once
// The sanity bounds of a run configuration: the one place where each limit
// is defined (config.cpp enforces them, README "Bounds" lists them). A value
// outside is refused before anything is written, with the bound in the message.
namespace granular::bounds {

// Work: a run longer than this is a mistake (1e10 steps of even 100 grains is
// decades of CPU), not a plan; --print-config shows the estimate.
constexpr double kMaxSteps = 1e10;

// I = gamma_dot d sqrt(rho/p) above 1 is a dilute collisional gas, outside
// the dense-flow regime this simulator is built for (and its auto dt).
constexpr double kMaxInertia = 1.0;

// Scales (pressure, density, radius_min): masses ~ rho r^3, forces ~ p r^2,
// box sums over 5e7 grains; within [1e-6, 1e6] every such product stays
// many decades away from double overflow and underflow.
constexpr double kMinScale = 1e-6;
constexpr double kMaxScale = 1e6;

constexpr double kMaxRadiusRatio = 10.0;  // radius_max / radius_min
constexpr double kMinAspect = 1e-3;       // box.aspect entries
constexpr double kMaxAspect = 1e3;
constexpr double kMinBarostatMass = 1e-6;  // in total grain masses: the box
constexpr double kMaxBarostatMass = 1e6;   // gain 1/(Ly M) stays finite
constexpr double kMaxFriction = 10.0;
// The velocity rule's tolerance, in gamma_dot d: a step whose contacts may
// still approach at 100 gamma_dot d is not solved at all.
constexpr double kMaxVelocityTolerance = 100.0;

constexpr long long kMinGrains = 2;
constexpr long long kMaxGrains = 50'000'000;
constexpr long long kMaxSweeps = 1'000'000;
constexpr long long kMaxThreads = 1024;
constexpr long long kMaxLayers = 100'000;
// A layer profile averages grain centres: with fewer grains than this per
// layer on average, a short run leaves layers empty (their velocity is
// undefined). Measured on 80-400 grains sheared to 0.05: 4 per layer left an
// empty layer in 1 of 3 runs, 5 in 1 of 8, 6 in none of 16; 8 leaves a margin.
constexpr long long kMinGrainsPerLayer = 8;

// Time step: the automatic dt is capped so that the strain per step stays
// below kAutoStrainPerStep; an explicit dt may not exceed kMaxStrainPerStep
// (the Lees-Edwards images would jump by a sizeable fraction of a grain) nor
// kMaxDtScale t0 (the time of a rearrangement).
constexpr double kAutoStrainPerStep = 1e-3;
constexpr double kMaxStrainPerStep = 1e-2;
constexpr double kMaxDtScale = 1.0;

// Samples: every sample is a row of timeseries.csv kept in memory.
constexpr double kMaxSamples = 1e6;
// Trajectory frames a run may write (drive.strain / output.snapshot_strain):
// at N = 5000 a frame with contacts is ~2.8 MB.
constexpr double kMaxFrames = 1e5;
// An error bar needs at least two samples after the transient.
constexpr int kMinSteadySamples = 2;

}  // namespace granular::bounds
