// The closed-form local solve against answers worked out by hand.
#include "granular/contact_law.hpp"

#include <gtest/gtest.h>

using granular::ContactLaw;
using granular::Vec3;

namespace {
// Two equal solid spheres, m = 1, r = 1: a_n = 2, a_t = 2 + 2 * (1/0.4) = 7.
const double kAn = 2.0, kAt = 7.0;
ContactLaw law(double mu) { return ContactLaw{1.0 / kAn, 1.0 / kAt, mu}; }
const Vec3 n(0.0, 1.0, 0.0);
}  // namespace

TEST(ContactLaw, SeparatingContactCarriesNoImpulse) {
    EXPECT_TRUE(law(0.5).solve(Vec3(0.3, 0.1, 0.0), n, 0.0).isZero(0.0));
}

TEST(ContactLaw, OpenGapThatStaysOpenCarriesNoImpulse) {
    // Approaching at 1 but the gap/dt is 1.5: it does not close in this step.
    EXPECT_TRUE(law(0.5).solve(Vec3(0.0, -1.0, 0.0), n, 1.5).isZero(0.0));
}

TEST(ContactLaw, HeadOnImpulseClosesTheGapExactly) {
    // u_n = -1, gap/dt = 0.25: the impulse must leave u_n' = -0.25.
    const Vec3 r = law(0.5).solve(Vec3(0.0, -1.0, 0.0), n, 0.25);
    EXPECT_NEAR(r.y(), 0.75 / kAn, 1e-15);
    EXPECT_NEAR(r.x(), 0.0, 1e-15);
    const Vec3 u_after = Vec3(0.0, -1.0, 0.0) + ContactLaw::delassus_times(kAn, kAt, n, r);
    EXPECT_NEAR(u_after.y(), -0.25, 1e-15);
}

TEST(ContactLaw, ObliqueStickingStopsTheTangentialSlip) {
    // u = (0.1, -1, 0.05): R_n = 1/2, sticking needs |R_t| = |u_t|/7 = 0.016 < 0.25.
    const Vec3 u(0.1, -1.0, 0.05);
    const Vec3 r = law(0.5).solve(u, n, 0.0);
    EXPECT_NEAR(r.y(), 0.5, 1e-15);
    EXPECT_NEAR(r.x(), -0.1 / kAt, 1e-15);
    EXPECT_NEAR(r.z(), -0.05 / kAt, 1e-15);
    const Vec3 u_after = u + ContactLaw::delassus_times(kAn, kAt, n, r);
    EXPECT_NEAR(u_after.norm(), 0.0, 1e-14);
}

TEST(ContactLaw, ObliqueSlidingPutsTheImpulseOnTheCone) {
    // u_t = (3, 0, 4), |u_t| = 5: sticking would need 5/7 > mu R_n = 0.1 * 0.5.
    const Vec3 u(3.0, -1.0, 4.0);
    const double mu = 0.1;
    const Vec3 r = law(mu).solve(u, n, 0.0);
    const double rn = r.dot(n);
    const Vec3 rt = r - rn * n;
    EXPECT_NEAR(rn, 0.5, 1e-15);
    EXPECT_NEAR(rt.norm(), mu * rn, 1e-15);  // on the cone
    // Opposite to the slip, which keeps its direction (isotropic a_t).
    EXPECT_NEAR(rt.x(), -mu * rn * 3.0 / 5.0, 1e-15);
    EXPECT_NEAR(rt.z(), -mu * rn * 4.0 / 5.0, 1e-15);
    const Vec3 ut_after = (u + ContactLaw::delassus_times(kAn, kAt, n, r)) - 0.0 * n;
    EXPECT_NEAR(ut_after.x() / ut_after.z(), 3.0 / 4.0, 1e-12);
    EXPECT_GT(ut_after.x(), 0.0);
}

TEST(ContactLaw, FrictionlessContactHasOnlyANormalImpulse) {
    const Vec3 r = law(0.0).solve(Vec3(2.0, -1.0, -1.0), n, 0.0);
    EXPECT_NEAR(r.x(), 0.0, 1e-15);
    EXPECT_NEAR(r.z(), 0.0, 1e-15);
    EXPECT_NEAR(r.y(), 0.5, 1e-15);
}

TEST(ContactLaw, DelassusBlockMatchesRigidBodyKinematics) {
    // Apply an impulse to two spheres by hand and compare the change of the
    // contact-point velocity with W R.
    const double mi = 2.0, mj = 3.0, ri = 1.0, rj = 1.5;
    const double Ii = 0.4 * mi * ri * ri, Ij = 0.4 * mj * rj * rj;
    const Vec3 normal = Vec3(1.0, 2.0, -0.5).normalized();
    const Vec3 R(0.3, -0.2, 0.7);
    const Vec3 dvi = R / mi, dvj = -R / mj;
    const Vec3 dwi = (-ri * normal).cross(R) / Ii;
    const Vec3 dwj = (rj * normal).cross(-R) / Ij;
    const Vec3 du = dvi + dwi.cross(-ri * normal) - dvj - dwj.cross(rj * normal);
    const double an = 1.0 / mi + 1.0 / mj;
    const double at = an + ri * ri / Ii + rj * rj / Ij;
    EXPECT_NEAR((du - ContactLaw::delassus_times(an, at, normal, R)).norm(), 0.0, 1e-14);
}
