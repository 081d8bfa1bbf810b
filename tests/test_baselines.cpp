// The baseline tracers — parallax occlusion mapping (Tatarchuk 2006) and relaxed cone stepping
// (Policarpo & Oliveira, GPU Gems 3 ch. 18) — held against the exact CGAL ray caster, and the relaxed
// cone map's defining property against a brute force over rays from the top of each cone's axis.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/bake/relaxed_cone_map.h"
#include "reliefdf/runtime/pom_trace.h"
#include "reliefdf/runtime/relaxed_cone_trace.h"
#include "test_support.h"

namespace reliefdf {
namespace {

constexpr double kTunnel = 1e-3;  // a ray that stops this far beyond the true first hit tunnelled

using test::Scene;

/// Exit points of the ray from lattice (px, py) at depth 0 along d: where it leaves the solid (the
/// depth gap z - surface goes from >= 0 to < 0), walking the lattice cells and the two triangles of
/// each exactly, until the ray is deeper than z_stop or farther than r_stop horizontally. Calls
/// exit(qx, qy, z) for each. Independent of the baker: it only evaluates the surface along the ray.
template <class Exit>
void walk_exits(const HeightField& f, double px, double py, const Direction& d, double z_stop, double r_stop, Exit&& exit) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double horiz = std::hypot(d.x, d.y);
    const double t_end = std::min(z_stop / d.z, horiz > 0 ? r_stop / horiz : kInf);
    // Amanatides & Woo over the lattice cells; within a cell the gap is linear on each triangle.
    struct Axis {
        long cell;
        int step;
        double next, delta;
        Axis(double p, double dir) : cell(long(std::floor(p))) {
            step = dir > 0 ? 1 : (dir < 0 ? -1 : 0);
            next = dir > 0 ? (double(cell) + 1 - p) / dir : (dir < 0 ? (p - double(cell)) / -dir : kInf);
            delta = dir != 0 ? 1 / std::abs(dir) : kInf;
        }
    } wx(px, d.x), wy(py, d.y);
    double t0 = 0;
    while (t0 < t_end) {
        const double t1 = std::min({wx.next, wy.next, t_end});
        const long ci = wx.cell, cj = wy.cell;
        const double d00 = f.sample(ci, cj), d10 = f.sample(ci + 1, cj), d01 = f.sample(ci, cj + 1), d11 = f.sample(ci + 1, cj + 1);
        const double fx0 = px - double(ci), fy0 = py - double(cj);
        auto gap = [&](double t) { return t * d.z - cell_depth(d00, d10, d01, d11, fx0 + t * d.x, fy0 + t * d.y); };
        double cuts[3] = {t0, t1, t1};
        int n = 2;
        if (d.x != d.y) {
            const double td = -(fx0 - fy0) / (d.x - d.y);
            if (td > t0 && td < t1) {
                cuts[1] = td;
                n = 3;
            }
        }
        for (int k = 0; k + 1 < n; ++k) {
            const double ga = gap(cuts[k]), gb = gap(cuts[k + 1]);
            if (ga >= 0 && gb < 0) {
                const double t = cuts[k] + (cuts[k + 1] - cuts[k]) * ga / (ga - gb);
                exit(px + t * d.x, py + t * d.y, t * d.z);
            }
        }
        if (wx.next <= wy.next) {
            wx.cell += wx.step;
            wx.next += wx.delta;
        } else {
            wy.cell += wy.step;
            wy.next += wy.delta;
        }
        t0 = t1;
    }
}

/// Error statistics of a tracer against the exact first hit over random rays. "tunnelled": stopped
/// more than kTunnel beyond the first hit. "skipped": stopped beyond the point where the ray leaves
/// the solid again after its first hit, i.e. on relief behind the first hit or in the free space
/// after it (a stop inside the first solid segment is only the search's resolution). "early":
/// stopped more than kTunnel in front of the first hit.
struct Stats {
    int rays = 0, tunnelled = 0, skipped = 0, early = 0, unconverged = 0;
    double sum_error = 0, sum_fetches = 0;
    std::vector<double> errors;
    void add(double t, double exact, double exit_after, int fetches, bool converged) {
        ++rays;
        const double e = std::abs(t - exact);
        sum_error += e;
        errors.push_back(e);
        sum_fetches += fetches;
        if (t > exact + kTunnel) ++tunnelled;
        if (t > exit_after + 1e-6) ++skipped;
        if (t < exact - kTunnel) ++early;
        if (!converged) ++unconverged;
    }
    void add(const Stats& o) {
        rays += o.rays, tunnelled += o.tunnelled, skipped += o.skipped, early += o.early, unconverged += o.unconverged;
        sum_error += o.sum_error, sum_fetches += o.sum_fetches;
        errors.insert(errors.end(), o.errors.begin(), o.errors.end());
    }
    double mean_error() const { return rays ? sum_error / rays : 0; }
    double percentile(double q) const {
        if (errors.empty()) return 0;
        std::vector<double> e = errors;
        const std::size_t k = std::min(e.size() - 1, std::size_t(q * double(e.size())));
        std::nth_element(e.begin(), e.begin() + std::ptrdiff_t(k), e.end());
        return e[k];
    }
    double rate(int n) const { return rays ? 100.0 * n / rays : 0; }
    void print(const std::string& label) const {
        std::printf(
            "  %-34s rays %5d  err mean %.5f p95 %.4f max %.4f  tunnelled %5.2f%%  skipped %5.2f%%  early %5.2f%%  "
            "unconverged %5.2f%%  fetches %.1f\n",
            label.c_str(), rays, mean_error(), percentile(0.95), percentile(1.0), rate(tunnelled), rate(skipped),
            rate(early), rate(unconverged), rays ? sum_fetches / rays : 0);
    }
};

std::vector<Scene> smooth_scenes() {
    std::vector<Scene> out;
    out.emplace_back(test::smooth_map(32, 32, 1), WrapMode::Repeat, 4);
    out.emplace_back(test::smooth_map(32, 32, 2), WrapMode::Repeat, 4);
    out.emplace_back(test::smooth_map(48, 40, 3), WrapMode::Repeat, 6);
    out.emplace_back(test::smooth_map(32, 32, 4), WrapMode::Clamp, 4);
    return out;
}

std::vector<Scene> adversarial_scenes() {
    std::vector<Scene> out;
    for (const auto& m : test::adversarial_maps()) out.emplace_back(m, WrapMode::Repeat, 4);
    out.emplace_back(test::random_map(12, 10, 4), WrapMode::Repeat, 4);
    out.emplace_back(test::random_map(9, 11, 8), WrapMode::Clamp, 4);
    return out;
}

template <class Trace>
Stats measure(const Scene& s, int rays, double max_angle, unsigned seed, Trace&& trace) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Stats st;
    for (int n = 0; n < rays; ++n) {
        const Direction d = sample_cone_direction(max_angle, rng);
        const double x = u(rng) * s.field->width(), y = u(rng) * s.field->height();
        const double exact = s.exact(x, y, d);
        if (!std::isfinite(exact)) {
            ADD_FAILURE() << "the exact caster found no hit";
            continue;
        }
        // Where the ray leaves the solid again after its first hit (+inf: it stays in to the floor).
        double exit_after = std::numeric_limits<double>::infinity();
        walk_exits(*s.field, texel_to_lattice(x), texel_to_lattice(y), d, s.depth, std::numeric_limits<double>::infinity(),
                   [&](double, double, double z) {
                       if (z / d.z > exact + 1e-9) exit_after = std::min(exit_after, z / d.z);
                   });
        const TraceHit h = trace(x, y, d, exact);
        st.add(h.t, exact, exit_after, h.fetches, h.converged);
    }
    return st;
}

// ---------------------------------------------------------------------------------------------
// Parallax occlusion mapping

TEST(Pom, SampleCountFollowsTheSdkFormula) {
    EXPECT_EQ(pom_sample_count(1.0), 8);
    EXPECT_EQ(pom_sample_count(0.0), 50);
    EXPECT_EQ(pom_sample_count(0.5), 29);
    EXPECT_EQ(pom_sample_count(0.51), 29);  // 50 - 42 * 0.51 = 28.58: rounded, not truncated
    PomOptions o;
    o.min_samples = 4;
    o.max_samples = 4;
    EXPECT_EQ(pom_sample_count(0.3, o), 4);
}

TEST(Pom, CountsItsFetchesAndIsExactOnPlanes) {
    // A plane (the constant map) is hit exactly: the final chord through the bracketing samples is
    // the surface itself.
    const Scene s(test::make_map("constant_0.3", 6, 5, [](int, int) { return 0.3; }), WrapMode::Repeat, 4);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    for (int n = 0; n < 200; ++n) {
        const Direction d = sample_cone_direction(radians(85), rng);
        const double x = u(rng) * 6, y = u(rng) * 5;
        const PomOptions o;
        const TraceHit h = pom_trace(*s.field, s.depth, x, y, d, o);
        EXPECT_NEAR(h.t, s.exact(x, y, d), 1e-9);
        EXPECT_TRUE(h.converged);
        // The surface is at 2.8 of 4 texels: the linear search stops at the first sample below it.
        const int samples = pom_sample_count(d.z, o);
        const int k = int(std::ceil(2.8 / (4.0 / samples) - 1e-9));
        EXPECT_EQ(h.fetches, k + 1 + o.refine_steps);
        EXPECT_EQ(h.steps, h.fetches);
        EXPECT_NEAR(h.z, h.t * d.z, 1e-12);
        EXPECT_NEAR(h.x, x + h.t * d.x, 1e-12);
    }
    // Surface at the top plane: the first sample ends the search at t = 0.
    const Scene top(test::make_map("constant1", 4, 4, [](int, int) { return 1.0; }), WrapMode::Repeat, 4);
    const TraceHit h = pom_trace(*top.field, top.depth, 1.2, 2.3, direction_from_angles(0.7, 1.0));
    EXPECT_EQ(h.t, 0.0);
    EXPECT_EQ(h.fetches, 1);
    EXPECT_THROW(pom_trace(*top.field, top.depth, 1, 1, Direction{0, 0, -1}), std::invalid_argument);
}

TEST(Pom, ConvergesToTheFirstHitOnSmoothMaps) {
    std::printf("POM on smooth maps (rays up to 80 degrees; errors in texels along the ray):\n");
    struct Config {
        const char* name;
        int max_samples;
        bool chord;
    };
    const Config configs[] = {{"defaults (8..50)", 50, true},
                              {"defaults, bisection only", 50, false},
                              {"max_samples 200", 200, true},
                              {"max_samples 200, bisection only", 200, false}};
    for (const Config& c : configs) {
        PomOptions o;
        o.max_samples = c.max_samples;
        o.final_chord = c.chord;
        Stats all;
        for (const Scene& s : smooth_scenes()) {
            SCOPED_TRACE(s.name + " " + c.name);
            const Stats st = measure(s, 1000, radians(80), 11, [&](double x, double y, const Direction& d, double exact) {
                const TraceHit h = pom_trace(*s.field, s.depth, x, y, d, o);
                // Within the final bracket of the first crossing: R / (n d.z 2^refine_steps).
                const double bracket = s.depth / pom_sample_count(d.z, o) / d.z / std::ldexp(1.0, o.refine_steps);
                EXPECT_LE(std::abs(h.t - exact), (c.chord ? 1.0 : 0.5) * bracket + 1e-9);
                return h;
            });
            // Smooth relief is wider than POM's steps: no ray steps over any of it.
            EXPECT_EQ(st.skipped, 0);
            if (c.chord) {
                EXPECT_EQ(st.tunnelled, 0);
                EXPECT_EQ(st.early, 0);
            }
            if (c.max_samples == 200) {
                EXPECT_LT(st.mean_error(), 0.05);
            }
            all.add(st);
        }
        all.print(c.name);
    }
}

TEST(Pom, NeverStopsInFrontOfTheSurfaceByMoreThanItsResolution) {
    // Every sample before POM's final bracket is above the surface and the bracket's far end is at or
    // below it, so the returned point is at most one final bracket width in front of the first hit;
    // it may be any distance behind it (tunnelling), which is reported.
    std::printf("POM (defaults) on adversarial maps (rays up to 80 degrees; tunnelled = stops > %g beyond the first hit):\n",
                kTunnel);
    Stats all;
    for (const Scene& s : adversarial_scenes()) {
        SCOPED_TRACE(s.name);
        const PomOptions o;
        const Stats st = measure(s, 400, radians(80), 21, [&](double x, double y, const Direction& d, double exact) {
            const TraceHit h = pom_trace(*s.field, s.depth, x, y, d, o);
            const double bracket = s.depth / pom_sample_count(d.z, o) / d.z / std::ldexp(1.0, o.refine_steps);
            EXPECT_GE(h.t, exact - bracket - 1e-9);
            EXPECT_LE(h.t, s.depth / d.z + 1e-9);
            EXPECT_LE(h.fetches, pom_sample_count(d.z, o) + o.refine_steps);
            return h;
        });
        st.print(s.name);
        all.add(st);
    }
    all.print("POM, all adversarial maps");
    EXPECT_GT(all.tunnelled, 0);  // the maps are adversarial: POM does step over thin relief
}

// ---------------------------------------------------------------------------------------------
// The relaxed cone map

/// Brute force of the defining property at lattice point (i, j): rays from the top of the axis
/// through a dense set of surface points within reach. Returns the smallest exit ratio
/// |q - p| / (D - z) seen along them.
double brute_force_ratio(const HeightField& f, int i, int j, double reach, int& rays) {
    const double D = f.sample(i, j);
    double best = std::numeric_limits<double>::infinity();
    const int R = int(std::ceil(reach)) + 1;
    auto shoot = [&](double qx, double qy) {
        const double dx = qx - i, dy = qy - j, dz = f.depth_at_lattice(qx, qy);
        const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (!(dz > 1e-9) || std::hypot(dx, dy) < 1e-9) return;
        ++rays;
        walk_exits(f, i, j, Direction{dx / len, dy / len, dz / len}, D, reach + 1, [&](double x, double y, double z) {
            if (z < D) best = std::min(best, std::hypot(x - i, y - j) / (D - z));
        });
    };
    // Barycentric grids (1/8) on both triangles of every cell, pulled 1e-6 into the triangle: the
    // widest cone is often bounded only in the limit, by exits that approach an edge or a corner
    // (a wall's crest as the ray grazes the top plane, say).
    constexpr int kN = 8;
    constexpr double kShrink = 1 - 3e-6;
    for (int cj = j - R; cj <= j + R; ++cj)
        for (int ci = i - R; ci <= i + R; ++ci) {
            if (std::hypot(ci - i, cj - j) > reach + 2) continue;
            for (int k1 = 0; k1 <= kN; ++k1)
                for (int k2 = 0; k1 + k2 <= kN; ++k2) {
                    const double u = 1 / 3.0 + (double(k1) / kN - 1 / 3.0) * kShrink;
                    const double v = 1 / 3.0 + (double(k2) / kN - 1 / 3.0) * kShrink;
                    shoot(ci + u + v, cj + v);  // lower triangle (0,0) + u (1,0) + v (1,1)
                    shoot(ci + v, cj + u + v);  // upper triangle (0,0) + u (0,1) + v (1,1)
                }
        }
    return best;
}

TEST(RelaxedConeMap, MatchesTheBruteForceDefinition) {
    // For texels of random, smooth and adversarial maps: no ray from the top of the axis leaves the
    // solid strictly inside the stored cone (at most one crossing inside it), and the stored cone is
    // the widest such (a sampled ray leaves the solid within 1 % of its boundary), unless capped.
    std::mt19937 rng(7);
    int checked = 0, capped = 0, rays = 0;
    double worst = 0;  // largest relative gap between the brute force's narrowest exit and the stored cone
    for (const auto& [map, wrap] : test::tracer_maps()) {
        SCOPED_TRACE(map.name);
        const Scene s(map, wrap, 4);
        RelaxedConeBakeOptions o;
        o.max_ratio = 8;
        const std::vector<float> cones = bake_relaxed_cone_map(*s.field, o);
        for (int n = 0; n < 8; ++n) {
            const int i = int(rng() % unsigned(map.width)), j = int(rng() % unsigned(map.height));
            const double c = cones[std::size_t(j) * map.width + i];
            const double D = s.field->sample(i, j);
            const double reach = std::min(1.05 * c, o.max_ratio) * (D - s.field->min_depth());
            const double brute = brute_force_ratio(*s.field, i, j, reach, rays);
            SCOPED_TRACE("texel " + std::to_string(i) + ", " + std::to_string(j) + " stored " + std::to_string(c) +
                         " brute " + std::to_string(brute));
            EXPECT_GE(brute, c * (1 - 1e-6) - 1e-9) << "a ray leaves the solid inside the stored cone";
            if (c < o.max_ratio * (1 - 1e-6)) {
                EXPECT_LE(brute, c * 1.01 + 1e-9) << "the stored cone is not the widest";
                worst = std::max(worst, brute / c - 1);
            } else {
                ++capped;
            }
            ++checked;
        }
    }
    std::printf(
        "relaxed cone map vs brute force: %d texels (%d capped), %d rays from the top of the axis; the narrowest exit "
        "seen is at most %.3f%% outside the stored cone\n",
        checked, capped, rays, 100 * worst);
    EXPECT_GT(checked - capped, checked / 2);  // the check is mostly about real, uncapped cones
}

TEST(RelaxedConeMap, CapsFlatAndTopTexelsAndIsDeterministic) {
    const Scene flat(test::make_map("constant_half", 5, 6, [](int, int) { return 0.5; }), WrapMode::Repeat, 4);
    for (float c : bake_relaxed_cone_map(*flat.field)) EXPECT_EQ(c, 16.0f);  // no exit point anywhere
    // Texels at the top plane have an empty cone.
    const Scene pit(test::make_map("pit", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 0.0 : 1.0; }), WrapMode::Repeat, 4);
    const std::vector<float> p = bake_relaxed_cone_map(*pit.field);
    EXPECT_EQ(p[0], 16.0f);
    EXPECT_LT(p[4 * 9 + 4], 16.0f);  // the pit's rays leave the solid again in the next pits of the tiling
    const Scene spike(test::make_map("spike", 9, 9, [](int i, int j) { return i == 4 && j == 4 ? 1.0 : 0.0; }),
                      WrapMode::Repeat, 4);
    const std::vector<float> sp = bake_relaxed_cone_map(*spike.field);
    // Next to the spike, a ray through its near flank leaves it through the far flank, near the top.
    EXPECT_LT(sp[4 * 9 + 3], 1.0f);
    EXPECT_GT(sp[0], sp[4 * 9 + 3]);

    const Scene s(test::random_map(40, 33, 3), WrapMode::Repeat, 4);
    const std::vector<float> all = bake_relaxed_cone_map(*s.field);
    std::vector<float> one;
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        one = bake_relaxed_cone_map(*s.field);
    }
    EXPECT_EQ(all, one);
}

// ---------------------------------------------------------------------------------------------
// Relaxed cone stepping

TEST(RelaxedCone, FirstStepFromATexelCentreCrossesAtMostOnce) {
    // The definition, as the tracer uses it: one cone step from the top of a texel's axis (nearest
    // lookup) ends above the surface with no hit before it, or in the solid - never back out of it.
    std::mt19937 rng(13);
    int crossed = 0, total = 0;
    for (const Scene& s : adversarial_scenes()) {
        SCOPED_TRACE(s.name);
        const std::vector<float> cones = bake_relaxed_cone_map(*s.field);
        const RelaxedConeTracer tracer(*s.field, cones);
        RelaxedConeTraceOptions o;
        o.cone_steps = 1;
        o.binary_steps = 0;
        o.lookup = ConeLookup::Nearest;
        for (int n = 0; n < 500; ++n) {
            const int i = int(rng() % unsigned(s.field->width())), j = int(rng() % unsigned(s.field->height()));
            const Direction d = sample_cone_direction(radians(85), rng);
            const TraceHit h = tracer.trace(lattice_to_texel(i), lattice_to_texel(j), d, o);
            EXPECT_EQ(h.fetches, 2);
            EXPECT_EQ(h.steps, 1);
            const double exact = s.exact(lattice_to_texel(i), lattice_to_texel(j), d);
            const double gap = h.z - s.field->depth_at_texel(h.x, h.y);
            if (exact < h.t - 1e-9) {
                ++crossed;
                EXPECT_GE(gap, -1e-6) << "the ray crossed the surface twice inside the cone";
            }
            ++total;
        }
    }
    std::printf("first cone steps from texel centres: %d of %d crossed the surface, all stayed in the solid\n", crossed, total);
    EXPECT_GT(crossed, 50);  // not vacuous
}

TEST(RelaxedCone, FindsTheFirstHitOnSmoothMaps) {
    std::printf("relaxed cone stepping on smooth maps (rays up to 80 degrees):\n");
    struct Config {
        const char* name;
        int cone_steps, binary_steps;
        ConeSearchRange range;
        ConeLookup lookup;
    };
    const Config configs[] = {
        {"defaults (15 + 8, whole ray, bilinear)", 15, 8, ConeSearchRange::WholeRay, ConeLookup::Bilinear},
        {"15 + 8, whole ray, nearest", 15, 8, ConeSearchRange::WholeRay, ConeLookup::Nearest},
        {"15 + 8, last step, bilinear", 15, 8, ConeSearchRange::LastStep, ConeLookup::Bilinear},
        {"15 + 20, last step, bilinear", 15, 20, ConeSearchRange::LastStep, ConeLookup::Bilinear},
        {"50 + 20, last step, bilinear", 50, 20, ConeSearchRange::LastStep, ConeLookup::Bilinear},
    };
    std::vector<std::vector<float>> cones;
    for (const Scene& s : smooth_scenes()) cones.push_back(bake_relaxed_cone_map(*s.field));
    double defaults_error = 0;
    for (const Config& c : configs) {
        RelaxedConeTraceOptions o;
        o.cone_steps = c.cone_steps;
        o.binary_steps = c.binary_steps;
        o.search = c.range;
        o.lookup = c.lookup;
        Stats all;
        const std::vector<Scene> scenes = smooth_scenes();
        for (std::size_t k = 0; k < scenes.size(); ++k) {
            const Scene& s = scenes[k];
            SCOPED_TRACE(s.name + " " + c.name);
            const RelaxedConeTracer tracer(*s.field, cones[k]);
            const Stats st = measure(s, 1000, radians(80), 31, [&](double x, double y, const Direction& d, double exact) {
                const TraceHit h = tracer.trace(x, y, d, o);
                EXPECT_LE(h.fetches, 2 * o.cone_steps + o.binary_steps);
                // Beyond the hit by at most the binary search's last half-width: the searched range
                // is at most the whole ray down to the deepest surface point, R / d.z.
                EXPECT_LE(h.t, exact + s.depth / d.z / std::ldexp(1.0, o.binary_steps + 1) + 1e-9);
                return h;
            });
            EXPECT_EQ(st.skipped, 0);  // no relief stepped over
            if (c.binary_steps >= 20) {
                EXPECT_EQ(st.tunnelled, 0);
            }
            all.add(st);
        }
        all.print(c.name);
        EXPECT_LT(all.mean_error(), 0.05);
        if (c.cone_steps == 15 && c.binary_steps == 8 && c.range == ConeSearchRange::WholeRay && c.lookup == ConeLookup::Bilinear)
            defaults_error = all.mean_error();
        if (c.cone_steps == 50) {
            EXPECT_LT(all.mean_error(), 0.5 * defaults_error);  // more steps do converge
        }
    }
}

TEST(SteeperSmoothRelief, BothBaselinesStepOverFewCrests) {
    // The smooth maps' relief on a tile half as wide (slopes twice as steep): grazing rays skim the
    // crests, and both baselines start to step over a few of them (reported; fewer than 1 %).
    const Scene s(test::smooth_map(16, 16, 5), WrapMode::Repeat, 4);
    const std::vector<float> cones = bake_relaxed_cone_map(*s.field);
    const RelaxedConeTracer tracer(*s.field, cones);
    PomOptions fine;
    fine.max_samples = 200;
    const Stats pom = measure(s, 2000, radians(80), 61, [&](double x, double y, const Direction& d, double) {
        return pom_trace(*s.field, s.depth, x, y, d);
    });
    const Stats pom_fine = measure(s, 2000, radians(80), 61, [&](double x, double y, const Direction& d, double) {
        return pom_trace(*s.field, s.depth, x, y, d, fine);
    });
    const Stats rcs = measure(s, 2000, radians(80), 61, [&](double x, double y, const Direction& d, double) {
        return tracer.trace(x, y, d);
    });
    std::printf("steeper smooth map %s (16x16, R = 4), the same 2000 rays up to 80 degrees:\n", s.name.c_str());
    pom.print("POM defaults");
    pom_fine.print("POM max_samples 200");
    rcs.print("relaxed cones defaults");
    EXPECT_LT(pom.skipped, pom.rays / 100);
    EXPECT_LE(pom_fine.skipped, pom.skipped);  // finer steps step over less
    EXPECT_LT(rcs.skipped, rcs.rays / 100);
}

TEST(TunnellingOnAdversarialMaps, PomAndRelaxedConeStepping) {
    // The same rays for both baselines (defaults). Both may tunnel; the rates are reported.
    std::printf("adversarial maps, the same 400 rays per map (up to 80 degrees) for both, defaults:\n");
    Stats pom_all, rcs_all;
    for (const Scene& s : adversarial_scenes()) {
        SCOPED_TRACE(s.name);
        const std::vector<float> cones = bake_relaxed_cone_map(*s.field);
        const RelaxedConeTracer tracer(*s.field, cones);
        const RelaxedConeTraceOptions o;
        const Stats pom = measure(s, 400, radians(80), 51, [&](double x, double y, const Direction& d, double) {
            return pom_trace(*s.field, s.depth, x, y, d);
        });
        const Stats rcs = measure(s, 400, radians(80), 51, [&](double x, double y, const Direction& d, double) {
            const TraceHit h = tracer.trace(x, y, d, o);
            EXPECT_GE(h.t, 0);
            EXPECT_LE(h.z, s.depth + 1e-9);
            EXPECT_LE(h.fetches, 2 * o.cone_steps + o.binary_steps);
            return h;
        });
        pom.print(s.name + " POM");
        rcs.print(s.name + " relaxed cones");
        pom_all.add(pom);
        rcs_all.add(rcs);
    }
    pom_all.print("all adversarial maps, POM");
    rcs_all.print("all adversarial maps, relaxed cones");
}

}  // namespace
}  // namespace reliefdf
