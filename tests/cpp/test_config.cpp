// Config parsing: every mistake is one clear message, before anything runs.
#include "granular/config.hpp"

#include <gtest/gtest.h>

using granular::Config;
using granular::ConfigError;
using granular::parse_config;

namespace {
const char* kValid =
    "[grains]\ncount = 400\nradius_min = 1.0\nradius_max = 1.3\n"
    "[contact]\nfriction = 0.2\n[drive]\npressure = 1.0\ninertia = 5e-3\nstrain = 10\n";

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
    try {
        parse_config(text, "run.toml", sets);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Config, ValidConfigResolvesDefaultsAndDerivedValues) {
    const Config c = parse_config(kValid, "run.toml");
    EXPECT_EQ(c.grains.count, 400);
    EXPECT_DOUBLE_EQ(c.mean_diameter(), 2.3);
    EXPECT_DOUBLE_EQ(c.transient_strain(), 2.5);
    EXPECT_NEAR(c.inertia(), 5e-3, 1e-15);
    EXPECT_NEAR(c.shear_rate(), 5e-3 / 2.3, 1e-15);  // t0 = d sqrt(rho/p) = 2.3
    EXPECT_NEAR(c.time_step(), 0.05 * 2.3, 1e-15);
    EXPECT_EQ(c.output.layers, 40);
}

TEST(Config, ShearToleranceFollowsTheStrainPerStep) {
    // At I = 5e-3 and dt = 0.05 t0 the strain per step is the reference
    // 2.5e-4: numerics.tolerance itself.
    EXPECT_EQ(parse_config(kValid, "run.toml").shear_tolerance(), 1e-3);
    // Ten times slower: ten times tighter.
    EXPECT_NEAR(parse_config(kValid, "run.toml", {"drive.inertia=5e-4"}).shear_tolerance(), 1e-4,
                1e-15);
    // Half the time step: half the strain per step.
    EXPECT_NEAR(parse_config(kValid, "run.toml", {"numerics.dt_scale=0.025"}).shear_tolerance(),
                5e-4, 1e-15);
    // Faster than the reference: never looser than numerics.tolerance.
    EXPECT_EQ(parse_config(kValid, "run.toml", {"drive.inertia=5e-2"}).shear_tolerance(), 1e-3);
    // 0: the fixed tolerance of simulators <= 0.6.
    EXPECT_EQ(parse_config(kValid, "run.toml",
                           {"drive.inertia=5e-4", "numerics.tolerance_strain_step=0",
                            "numerics.tolerance=3e-3"})
                  .shear_tolerance(),
              3e-3);
    EXPECT_NE(error_of(kValid, {"numerics.tolerance_strain_step=-1e-4"})
                  .find("numerics.tolerance_strain_step must be in [0, 0.01]"),
              std::string::npos);
}

TEST(Config, ResolvedTomlParsesBackToTheSameConfig) {
    const Config c = parse_config(kValid, "run.toml");
    const Config again = parse_config(granular::resolved_toml(c), "config.toml");
    EXPECT_EQ(granular::resolved_toml(again), granular::resolved_toml(c));
}

TEST(Config, OverridesUseTomlSyntax) {
    const Config c = parse_config(kValid, "run.toml",
                                  {"drive.inertia=1e-3", "box.aspect=[1, 3, 1]", "output.layers=12"});
    EXPECT_NEAR(c.inertia(), 1e-3, 1e-15);
    EXPECT_DOUBLE_EQ(c.box.aspect[1], 3.0);
    EXPECT_EQ(c.output.layers, 12);
}

TEST(Config, WriterKeysChooseFilesButNotTheVersionFingerprint) {
    const Config d = parse_config(kValid, "run.toml");
    EXPECT_EQ(d.output.snapshot_strain, 0.0);  // final frame only
    EXPECT_FALSE(d.output.contacts);
    const Config c =
        parse_config(kValid, "run.toml", {"output.snapshot_strain=0.5", "output.contacts=true"});
    EXPECT_DOUBLE_EQ(c.output.snapshot_strain, 0.5);
    EXPECT_TRUE(c.output.contacts);
    EXPECT_NE(granular::resolved_toml(c), granular::resolved_toml(d));  // a resume checks them
    EXPECT_EQ(granular::resolved_toml(c, false), granular::resolved_toml(d, false));
    const std::string v = kValid;
    EXPECT_NE(error_of(v, {"output.snapshot_strain=-0.1"}).find("snapshot_strain must be >= 0"),
              std::string::npos);
    EXPECT_NE(error_of(v, {"output.contacts=1"}).find("contacts must be true or false"),
              std::string::npos);
}

TEST(Config, RejectsBadInputWithOneLineMessages) {
    const std::string v = kValid;
    EXPECT_NE(error_of(v + "[grains]\n").find("malformed TOML"), std::string::npos);
    EXPECT_NE(error_of(v + "[output]\nlayer = 3\n").find("unknown key 'output.layer'"),
              std::string::npos);
    EXPECT_NE(error_of(v + "[extras]\na = 1\n").find("unknown section [extras]"), std::string::npos);
    EXPECT_NE(error_of(v, {"grains.radius_min=-1"}).find("radius_min must be > 0"), std::string::npos);
    EXPECT_NE(error_of(v, {"contact.friction=11"}).find("friction must be in [0, 10]"),
              std::string::npos);
    EXPECT_NE(error_of(v, {"contact.friction=-0.1"}).find("friction must be in"), std::string::npos);
    EXPECT_NE(error_of(v, {"drive.shear_rate=1"}).find("exactly one of"), std::string::npos);
    EXPECT_NE(error_of(v, {"grains.count=\"many\""}).find("count must be an integer"),
              std::string::npos);
    EXPECT_NE(error_of(v, {"drive.transient=20"}).find("transient"), std::string::npos);
    EXPECT_NE(error_of(v, {"contact.friction_upper=0.5"}).find("given together"), std::string::npos);
    EXPECT_NE(error_of(v, {"contact.friction_upper=0.5", "contact.interface=1.5"}).find("(0, 1)"),
              std::string::npos);
    EXPECT_NE(error_of(v, {"box.aspect=[1, 2]"}).find("aspect"), std::string::npos);
    EXPECT_NE(error_of(v, {"nodot=3"}).find("expected section.key=value"), std::string::npos);
    EXPECT_NE(error_of("[grains]\nradius_min = 1\n").find("count is required"), std::string::npos);
    for (const std::string& msg : {error_of(v + "[grains]\n"), error_of(v, {"drive.strain=0"})}) {
        EXPECT_FALSE(msg.empty());
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        EXPECT_EQ(msg.rfind("run.toml", 0), 0u) << msg;  // names its source
    }
}

TEST(Config, WorkEstimateIsTheHandCount) {
    // t0 = 2.3, dt = 0.05 t0; preparation 100 t0 = 2000 steps; a shear step
    // advances I * dt/t0 = 2.5e-4 of strain, so strain 10 takes 40000.
    const Config c = parse_config(kValid, "run.toml");
    const Config::StepEstimate e = c.estimated_steps();
    EXPECT_NEAR(e.preparation, 2000.0, 1.0);
    EXPECT_NEAR(e.shear, 40000.0, 1.0);
    // With I = 0.05 the strain per step hits the automatic cap 1e-3.
    EXPECT_NEAR(parse_config(kValid, "run.toml", {"drive.inertia=0.05"}).estimated_steps().shear,
                10.0 / 1e-3, 1.0);
    EXPECT_NE(granular::work_estimate_line(c).find(
                  "42000 (preparation 2000, shear 40000), 1.68e+07 grain-steps"),
              std::string::npos)
        << granular::work_estimate_line(c);
}

TEST(Config, RefusesValuesOutsideTheSanityBoundsWithTheReason) {
    // The seven configs of issue 12 that were accepted or wrote NaN.
    const std::string v = kValid;
    const std::pair<const char*, const char*> cases[] = {
        {"drive.pressure=1e300", "drive.pressure must be in [1e-06, 1e+06]"},
        {"drive.inertia=1e300", "drive.inertia must be in (0, 1]"},
        {"drive.inertia=1e-300", "steps"},
        {"drive.strain=4611686018427387904", "drive.strain"},
        {"numerics.preparation_time=4611686018427387904", "steps (preparation 9.2"},
        {"numerics.dt=1e-300", "steps"},
        {"numerics.dt_scale=1e-300", "steps"},
        // and their relatives
        {"drive.inertia=1.5", "(0, 1]"},
        {"grains.density=1e-300", "grains.density must be in"},
        {"grains.radius_min=1e9", "grains.radius_min must be in"},
        {"grains.radius_max=1e300", "radius_max must be <= 10 x"},
        {"box.aspect=[1e300, 1, 1]", "box.aspect entries must be in"},
        {"numerics.barostat_mass=1e-300", "barostat_mass must be in"},
        {"numerics.dt=100", "numerics.dt must be <= 1 t0"},
        {"output.layers=51", "output.layers must be in [1, 50]"},
        {"output.sample_strain=9", "at least 2 x output.sample_strain"},
        {"output.sample_strain=1e-6", "samples, above 1e+06"},
        {"output.snapshot_strain=1e-7", "more than 100000 frames"},
    };
    for (const auto& [set, reason] : cases) {
        const std::string msg = error_of(v, {set});
        EXPECT_NE(msg.find(reason), std::string::npos) << set << " -> " << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
    // A shear rate is bounded through the inertia it implies: 1 / t0 is I = 1.
    EXPECT_EQ(error_of(v, {"drive.inertia=1", "drive.inertia=1"}), "");
    const std::string no_inertia = v.substr(0, v.find("inertia")) + "strain = 10\n";
    EXPECT_EQ(error_of(no_inertia, {"drive.shear_rate=0.43"}), "");  // I = 0.989
    EXPECT_NE(error_of(no_inertia, {"drive.shear_rate=0.44"}).find("gives I = 1.01"),
              std::string::npos);
}
