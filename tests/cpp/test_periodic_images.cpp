// Contacts across every periodic face and across the Lees–Edwards boundary.
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <vector>

using namespace granular;
using granular::testing::cube;
using granular::testing::frozen_box;
using granular::testing::make_config;

namespace {
const Config& cfg() {
    static const Config c =
        make_config("[numerics]\ndt = 0.1\nstopping_rule = \"impulse\"\ntolerance = 1e-12\nmax_sweeps = 100\n", 2, 0.5);
    return c;
}

std::vector<CandidatePair> pairs_of(const Grains& g, const ShearedCell& cell) {
    NeighborSearch search;
    std::vector<CandidatePair> pairs;
    search.find_pairs(cell, g.position, g.radius, 2.2, 0.2, pairs);
    return pairs;
}
}  // namespace

class AcrossFace : public ::testing::TestWithParam<int> {};

TEST_P(AcrossFace, PairIsFoundWithTheRightImageAndBranch) {
    const int axis = GetParam();
    Grains g;
    Vec3 a(10.0, 10.0, 10.0), b(10.0, 10.0, 10.0);
    a[axis] = 1.0;
    b[axis] = 20.0 - 1.05;  // 2.05 apart through the face
    g.add(a, 1.0);
    g.add(b, 1.0);
    const ShearedCell cell = cube(20.0);
    const auto pairs = pairs_of(g, cell);
    ASSERT_EQ(pairs.size(), 1u);
    const Vec3 d = cell.branch(g.position[0], g.position[1], pairs[0].image);
    EXPECT_NEAR(d.norm(), 2.05, 1e-12);
    EXPECT_NEAR(d[axis], 2.05, 1e-12);  // from j's image to i: +axis
    const int k[3] = {pairs[0].image.kx, pairs[0].image.ky, pairs[0].image.kz};
    EXPECT_EQ(k[axis], -1);  // j's image one box length below
}

TEST_P(AcrossFace, ApproachAcrossTheFaceIsStoppedAtContact) {
    const int axis = GetParam();
    Grains g;
    Vec3 a(10.0, 10.0, 10.0), b(10.0, 10.0, 10.0);
    a[axis] = 1.0;
    b[axis] = 20.0 - 1.05;
    g.add(a, 1.0);
    g.add(b, 1.0);
    g.velocity[1][axis] = 1.0;  // moving towards the face, i.e. towards grain 0's image
    Simulation s(cfg(), g, cube(20.0));
    s.step(frozen_box());
    const auto& cell = s.cell();
    const Grains& after = s.grains();
    const ImageShift k = cell.nearest_image(after.position[0], after.position[1]);
    EXPECT_NEAR(cell.branch(after.position[0], after.position[1], k).norm(), 2.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(XYZ, AcrossFace, ::testing::Values(0, 1, 2));

TEST(LeesEdwards, PairAcrossTheBoundaryUsesTheShiftedImage) {
    ShearedCell cell = cube(20.0);
    cell.shear_offset = 3.0;
    Grains g;
    g.add(Vec3(8.0, 18.9, 10.0), 1.0);  // near the top
    g.add(Vec3(5.0, 0.95, 10.0), 1.0);  // near the bottom: its upper image is at x + 3
    const auto pairs = pairs_of(g, cell);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].image.ky, 1);
    const Vec3 d = cell.branch(g.position[0], g.position[1], pairs[0].image);
    EXPECT_NEAR(d.x(), 0.0, 1e-12);
    EXPECT_NEAR(d.y(), -2.05, 1e-12);
    // Without the offset the bottom grain would be 3 away in x: no contact.
    cell.shear_offset = 0.0;
    EXPECT_TRUE(pairs_of(g, cell).empty());
}

TEST(LeesEdwards, ImageMovesWithTheShearVelocity) {
    // Top grain moving at +v/2, bottom at -v/2: across the boundary they are at
    // rest relative to each other, so a head-on approach makes no friction.
    auto run = [](double bottom_vx_fraction) {
        ShearedCell cell = cube(20.0);
        cell.shear_offset = 3.0;
        Grains g;
        g.add(Vec3(8.0, 18.95, 10.0), 1.0);
        g.add(Vec3(5.0, 0.95, 10.0), 1.0);
        const double v_shear = 2.0 * cfg().shear_rate() * 20.0;
        g.velocity[0] = Vec3(0.5 * v_shear, 0.5, 0.0);  // towards the boundary
        g.velocity[1] = Vec3(bottom_vx_fraction * v_shear, 0.0, 0.0);
        Simulation s(cfg(), g, cell);
        StepControl c;
        c.barostat = false;
        s.step(c);
        return s.solver().rows().at(0).impulse;
    };
    const Vec3 matched = run(-0.5);
    EXPECT_GT(std::abs(matched.y()), 0.0);
    EXPECT_NEAR(matched.x(), 0.0, 1e-12);
    // Bottom grain at rest: its image moves at +v_shear, faster than the top
    // grain, so friction pushes the top grain (i) forward in x.
    const Vec3 dragged = run(0.0);
    EXPECT_GT(dragged.x(), 0.0);
}

TEST(LeesEdwards, CrossingGrainReentersWithShiftedPositionAndVelocity) {
    ShearedCell cell = cube(20.0);
    cell.shear_offset = 3.0;
    cell.v_shear = 0.4;
    Vec3 x(5.0, 20.1, 10.0), v(0.3, 0.1, 0.0);
    const WrapCount w = cell.wrap(x, v);
    EXPECT_NEAR(x.y(), 0.1, 1e-12);
    EXPECT_NEAR(x.x(), 2.0, 1e-12);
    EXPECT_NEAR(v.x(), -0.1, 1e-12);
    EXPECT_EQ(w[1], -1);
    Vec3 x2(1.0, -0.1, 10.0), v2(0.0, 0.0, 0.0);
    cell.wrap(x2, v2);
    EXPECT_NEAR(x2.y(), 19.9, 1e-12);
    EXPECT_NEAR(x2.x(), 4.0, 1e-12);
    EXPECT_NEAR(v2.x(), 0.4, 1e-12);
}

TEST(LeesEdwards, ContactPersistsWhenAGrainCrossesTheBoundary) {
    // A contact straddling y = Ly; grain 0 crosses the top during the step.
    // The impulse carried to the next step must be relabelled with the image
    // that joins the same two grains after the wrap: before, j = 1 was in the
    // same cell image (0, 0, 0) below i = 0; after, i sits at the bottom and
    // j's image one Ly below it: k' = k + w_i - w_j = (0, -1, 0).
    ShearedCell cell = cube(20.0);
    Grains g;
    g.add(Vec3(10.0, 19.999, 10.0), 1.0);
    g.add(Vec3(10.0, 19.999 - 2.0, 10.0), 1.0);
    g.velocity[0] = Vec3(0.0, 0.02, 0.0);   // crosses the top this step
    g.velocity[1] = Vec3(0.0, 0.03, 0.0);  // pushes it
    // A free grain far away balances the momentum, so that drift removal
    // leaves the pair's motion alone.
    g.add(Vec3(3.0, 8.0, 3.0), 1.0);
    g.velocity[2] = Vec3(0.0, -0.05, 0.0);
    Config c = make_config("[numerics]\ndt = 0.1\nstopping_rule = \"impulse\"\ntolerance = 1e-10\nmax_sweeps = 100\n", 3, 0.5);
    Simulation s(c, g, cell);
    s.step(frozen_box());
    ASSERT_EQ(s.solver().rows().size(), 1u);
    const ContactRow before = s.solver().rows()[0];
    EXPECT_EQ(before.image, (ImageShift{0, 0, 0}));
    ASSERT_LT(s.grains().position[0].y(), 1.0);  // wrapped to the bottom
    ASSERT_EQ(s.warm_start().size(), 1u);
    const WarmStartEntry carried = s.warm_start()[0];
    EXPECT_EQ(carried.image, (ImageShift{0, -1, 0}));
    EXPECT_EQ(carried.impulse, before.impulse);
    // Grain 0 pushed up by grain 1: R_y = m (0.03 - 0.02) / 2, m = 4 pi / 3.
    EXPECT_NEAR(carried.impulse.y(), 0.5 * 0.01 * 4.0 / 3.0 * 3.14159265358979, 1e-12);
    // The relabelled image joins the same two grains: still touching.
    const Vec3 b = s.cell().branch(s.grains().position[0], s.grains().position[1], carried.image);
    EXPECT_NEAR(b.norm(), 2.0, 1e-12);
    EXPECT_NEAR(b.y(), 2.0, 1e-12);
    // The next search finds that image, so the warm start is matched.
    s.step(frozen_box());
    ASSERT_EQ(s.solver().rows().size(), 1u);
    EXPECT_EQ(s.solver().rows()[0].image, carried.image);
}

TEST(LeesEdwards, WarmStartFollowsTheWrapOfTheShearOffset) {
    // Grain 0 at the top touches the image of grain 1 (at the bottom) above
    // it: k = (-1, 1, 0) while shear_offset = Lx - 1e-4. The offset wraps past
    // Lx during the step (offset -> offset - Lx), so the same image becomes
    // k_x + k_y = 0: k' = (0, 1, 0).
    ShearedCell cell = cube(20.0);
    cell.shear_offset = 20.0 - 1e-4;
    Grains g;
    g.add(Vec3(10.0, 19.0, 10.0), 1.0);
    g.add(Vec3(10.0 + 1e-4, 1.0, 10.0), 1.0);  // its image above: (10, 21, 10)
    g.velocity[0] = Vec3(0.0, 0.05, 0.0);
    g.velocity[1] = Vec3(0.0, -0.05, 0.0);
    Simulation s(cfg(), g, cell);
    StepControl shear_only;
    shear_only.barostat = false;  // v_shear = 2 gamma_dot Ly = 0.4: offset += 0.04
    s.step(shear_only);
    ASSERT_LT(s.cell().shear_offset, 1.0);  // wrapped
    ASSERT_EQ(s.solver().rows().size(), 1u);
    EXPECT_EQ(s.solver().rows()[0].image, (ImageShift{-1, 1, 0}));
    ASSERT_EQ(s.warm_start().size(), 1u);
    const WarmStartEntry carried = s.warm_start()[0];
    EXPECT_EQ(carried.image, (ImageShift{0, 1, 0}));
    EXPECT_EQ(carried.impulse, s.solver().rows()[0].impulse);
    const Vec3 b = s.cell().branch(s.grains().position[0], s.grains().position[1], carried.image);
    // The same pair, still in contact (sliding past the moving image shifted
    // it by 0.035 in x, hence 2.0003); the unrelabelled k = (-1, 1, 0) would
    // point one box length away.
    EXPECT_NEAR(b.norm(), 2.0, 1e-3);
}

// The inlined rounding of nearest_image() is std::lround, halves and the
// neighbours of halves included.
TEST(NearestImage, NearestIntegerIsLround) {
    std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994,
                              -0.49999999999999994, 1e9 + 0.5, -1e9 - 0.5};
    for (double h = -3.5; h <= 3.5; h += 0.5) {
        xs.push_back(h);
        xs.push_back(std::nextafter(h, 10.0));
        xs.push_back(std::nextafter(h, -10.0));
    }
    for (int k = 0; k < 1000; ++k) xs.push_back(-4.0 + 8.0 * k / 999.0);
    for (double x : xs)
        EXPECT_EQ(ShearedCell::nearest_integer(x), static_cast<int>(std::lround(x))) << x;
}

// NearestImage (multiplications by the inverse box lengths) finds the image
// ShearedCell::nearest_image() (divisions) finds, also for separations a
// hair from half a box, where the two quotients may round apart.
TEST(NearestImage, MultipliedQuotientsGiveTheDividedImages) {
    ShearedCell cell;
    cell.Lx = 10.3;
    cell.Ly = 21.7;
    cell.Lz = 9.9;
    cell.shear_offset = 3.1;
    const NearestImage nearest(cell);
    std::vector<double> fractions = {0.0, 0.25, 0.5, -0.5, 0.75, 1.0, -1.0, 1.5, -1.5};
    for (int k = 0; k < 200; ++k) fractions.push_back(-1.9 + 3.8 * k / 199.0);
    const double L[3] = {cell.Lx, cell.Ly, cell.Lz};
    int cases = 0;
    for (double f : fractions)
        for (int axis = 0; axis < 3; ++axis) {
            double d = f * L[axis];
            for (int step = -3; step <= 3; ++step) {  // d and its neighbours in ulps
                double e = d;
                for (int s = 0; s < std::abs(step); ++s) e = std::nextafter(e, step > 0 ? 1e9 : -1e9);
                Vec3 xi(1.2, 5.4, 3.3), xj = xi;
                xj[axis] -= e;  // x_i - x_j = e along this axis
                EXPECT_EQ(nearest(xi, xj), cell.nearest_image(xi, xj)) << "axis " << axis << " d " << e;
                ++cases;
            }
        }
    EXPECT_GT(cases, 4000);
}
