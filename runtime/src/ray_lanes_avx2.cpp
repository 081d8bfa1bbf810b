// The AVX2 kernel. Only the functions marked RELIEFDF_AVX2 are compiled for AVX2 (a target attribute, not a
// file-wide -mavx2), so no inline function shared with other files (std::, VolumeSampler) can come
// out as AVX2 code and be picked by the linker for callers on CPUs without it. The runtime is built
// with -ffp-contract=off (runtime/CMakeLists.txt): no fused multiply-adds, so that every lane rounds
// exactly as step_ray() does. Entered only after avx2_lanes_available() has checked the CPU.
#include <immintrin.h>

#include <array>
#include <cstdint>

#include "ray_lanes.h"

#define RELIEFDF_AVX2 __attribute__((target("avx2")))

namespace reliefdf::detail {
namespace {

constexpr int kVectors = 4;  // 16 rays in flight
constexpr int kSlots = 4 * kVectors;

/// Corner indices and weight along one axis for four lanes, as VolumeSampler::axis does it
/// (u in voxel-centre units; indices returned as exact integer doubles).
RELIEFDF_AVX2 inline void axis(__m256d u, double n, bool periodic, __m256d& lo, __m256d& hi, __m256d& t) {
    const __m256d f = _mm256_floor_pd(u);
    const __m256d vn = _mm256_set1_pd(n), one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
    t = _mm256_sub_pd(u, f);
    if (periodic) {
        // f mod n, the vector form of wrap_periodic (wrap.h); for integers |f| < 2^53 the quotient is within one of the true one, which the two
        // corrections below absorb (the tracer keeps positions far below that).
        lo = _mm256_sub_pd(f, _mm256_mul_pd(vn, _mm256_floor_pd(_mm256_div_pd(f, vn))));
        lo = _mm256_add_pd(lo, _mm256_and_pd(_mm256_cmp_pd(lo, zero, _CMP_LT_OQ), vn));
        lo = _mm256_sub_pd(lo, _mm256_and_pd(_mm256_cmp_pd(lo, vn, _CMP_GE_OQ), vn));
        hi = _mm256_add_pd(lo, one);
        hi = _mm256_andnot_pd(_mm256_cmp_pd(hi, vn, _CMP_EQ_OQ), hi);
    } else {
        const __m256d below = _mm256_cmp_pd(f, zero, _CMP_LT_OQ);
        const __m256d last = _mm256_sub_pd(vn, one);
        const __m256d above = _mm256_andnot_pd(below, _mm256_cmp_pd(_mm256_add_pd(f, one), vn, _CMP_GE_OQ));
        lo = _mm256_blendv_pd(_mm256_blendv_pd(f, last, above), zero, below);
        hi = _mm256_blendv_pd(_mm256_blendv_pd(_mm256_add_pd(f, one), last, above), zero, below);
    }
    // A no-op for every position the tracer admits; it keeps the gathers in bounds whatever comes
    // in (max_pd returns its second operand for NaN).
    const __m256d last = _mm256_sub_pd(vn, one);
    lo = _mm256_min_pd(_mm256_max_pd(lo, zero), last);
    hi = _mm256_min_pd(_mm256_max_pd(hi, zero), last);
}

RELIEFDF_AVX2 inline __m128i to_int(__m256d v) { return _mm256_cvttpd_epi32(v); }

RELIEFDF_AVX2 inline __m256d lerp(__m256d a, __m256d b, __m256d t) { return _mm256_add_pd(a, _mm256_mul_pd(t, _mm256_sub_pd(b, a))); }

RELIEFDF_AVX2 inline __m256d gather(const float* base, __m256i grid, __m128i index) {
    const __m256i at = _mm256_add_epi64(grid, _mm256_cvtepi32_epi64(index));
    return _mm256_cvtps_pd(_mm256_i64gather_ps(base, at, 4));
}

}  // namespace

RELIEFDF_AVX2 void step_rays_avx2(LaneRay* rays, std::size_t count, const LaneOptions& options) {
    if (options.limit <= 0) return;
    // Lanes address their own grid by a 64-bit offset, in floats, from the lowest grid in the batch.
    const float* base = nullptr;
    const VolumeSampler* any = nullptr;
    for (std::size_t i = 0; i < count; ++i)
        if (const VolumeSampler* g = rays[i].grid) {
            if (base == nullptr || std::uintptr_t(g->values()) < std::uintptr_t(base)) base = g->values();
            any = g;
        }
    if (any == nullptr) return;
    const VolumeShape& shape = any->shape();
    const bool periodic = any->wrap() == WrapMode::Repeat;
    const double W = shape.width, H = shape.height, D = shape.slices, inv_dz = shape.slices / shape.depth_texels;
    const __m128i vW = _mm_set1_epi32(shape.width), vH = _mm_set1_epi32(shape.height);

    // Slot state, structure of arrays. An idle slot keeps its last ray's (finite) state, so its
    // gathers stay in bounds; its results are ignored.
    alignas(32) double x0[kSlots], y0[kSlots], dx[kSlots], dy[kSlots], dz[kSlots], t[kSlots], off[kSlots], stop_at[kSlots],
        steps[kSlots], live[kSlots];
    alignas(32) std::int64_t grid[kSlots];
    std::array<std::size_t, kSlots> ray{};
    std::size_t next = 0;
    int busy = 0;
    auto load = [&](int s) {
        while (next < count && rays[next].grid == nullptr) ++next;  // nothing to step
        if (next == count) {
            if (live[s] != 0) --busy;
            live[s] = 0;
            return;
        }
        const LaneRay& r = rays[next];
        ray[std::size_t(s)] = next++;
        x0[s] = r.x, y0[s] = r.y, dx[s] = r.d.x, dy[s] = r.d.y, dz[s] = r.d.z;
        t[s] = r.t, off[s] = r.offset, stop_at[s] = r.stop, steps[s] = r.steps;
        grid[s] = std::int64_t((std::uintptr_t(r.grid->values()) - std::uintptr_t(base)) / sizeof(float));
        if (live[s] == 0) ++busy;
        live[s] = 1;
    };
    // Idle slots start as a harmless ray at the origin of the first grid. (Plain loops: a std::fill
    // instantiated here would be AVX2 code the linker could share with other files.)
    const std::int64_t first_grid = std::int64_t((std::uintptr_t(any->values()) - std::uintptr_t(base)) / sizeof(float));
    for (int s = 0; s < kSlots; ++s) {
        live[s] = 0, x0[s] = y0[s] = 0.5, dx[s] = dy[s] = 0, dz[s] = 1, t[s] = off[s] = stop_at[s] = steps[s] = 0;
        grid[s] = first_grid;
    }
    for (int s = 0; s < kSlots; ++s) load(s);

    const __m256d R = _mm256_set1_pd(options.depth_texels);
    const __m256d limit = _mm256_set1_pd(options.limit), half = _mm256_set1_pd(0.5), zero = _mm256_setzero_pd();
    const __m256d one = _mm256_set1_pd(1.0), vinv_dz = _mm256_set1_pd(inv_dz);
    const __m256d converge = options.converge ? _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) : zero;
    while (busy > 0) {
        for (int v = 0; v < kVectors; ++v) {
            const int s0 = 4 * v;
            const __m256d act = _mm256_cmp_pd(_mm256_load_pd(live + s0), zero, _CMP_NEQ_OQ);
            if (_mm256_movemask_pd(act) == 0) continue;
            const __m256d tv = _mm256_load_pd(t + s0), st = _mm256_load_pd(steps + s0);
            const __m256d z = _mm256_mul_pd(tv, _mm256_load_pd(dz + s0));
            const __m256d go = _mm256_and_pd(act, _mm256_and_pd(_mm256_cmp_pd(st, limit, _CMP_LT_OQ), _mm256_cmp_pd(z, R, _CMP_LT_OQ)));
            const __m256d px = _mm256_add_pd(_mm256_load_pd(x0 + s0), _mm256_mul_pd(tv, _mm256_load_pd(dx + s0)));
            const __m256d py = _mm256_add_pd(_mm256_load_pd(y0 + s0), _mm256_mul_pd(tv, _mm256_load_pd(dy + s0)));
            __m256d i0, i1, fx, j0, j1, fy, k0, k1, fz;
            axis(_mm256_sub_pd(px, half), W, periodic, i0, i1, fx);  // texel_to_lattice, four lanes
            axis(_mm256_sub_pd(py, half), H, periodic, j0, j1, fy);
            axis(_mm256_sub_pd(_mm256_mul_pd(z, vinv_dz), half), D, false, k0, k1, fz);
            const __m128i a0 = to_int(i0), a1 = to_int(i1), b0 = to_int(j0), b1 = to_int(j1);
            const __m128i c0 = _mm_mullo_epi32(to_int(k0), vH), c1 = _mm_mullo_epi32(to_int(k1), vH);
            const __m128i r00 = _mm_mullo_epi32(_mm_add_epi32(c0, b0), vW), r01 = _mm_mullo_epi32(_mm_add_epi32(c0, b1), vW);
            const __m128i r10 = _mm_mullo_epi32(_mm_add_epi32(c1, b0), vW), r11 = _mm_mullo_epi32(_mm_add_epi32(c1, b1), vW);
            const __m256i g = _mm256_load_si256(reinterpret_cast<const __m256i*>(grid + s0));
            const __m256d v000 = gather(base, g, _mm_add_epi32(r00, a0)), v100 = gather(base, g, _mm_add_epi32(r00, a1));
            const __m256d v010 = gather(base, g, _mm_add_epi32(r01, a0)), v110 = gather(base, g, _mm_add_epi32(r01, a1));
            const __m256d v001 = gather(base, g, _mm_add_epi32(r10, a0)), v101 = gather(base, g, _mm_add_epi32(r10, a1));
            const __m256d v011 = gather(base, g, _mm_add_epi32(r11, a0)), v111 = gather(base, g, _mm_add_epi32(r11, a1));
            const __m256d near = lerp(lerp(v000, v100, fx), lerp(v010, v110, fx), fy);
            const __m256d far = lerp(lerp(v001, v101, fx), lerp(v011, v111, fx), fy);
            // The sampler returns float: round there as it does.
            const __m256d sample = _mm256_cvtps_pd(_mm256_cvtpd_ps(lerp(near, far, fz)));
            const __m256d value = _mm256_sub_pd(sample, _mm256_load_pd(off + s0));
            const __m256d stop =
                _mm256_and_pd(go, _mm256_and_pd(converge, _mm256_cmp_pd(value, _mm256_load_pd(stop_at + s0), _CMP_LE_OQ)));
            const __m256d advance = _mm256_andnot_pd(stop, _mm256_and_pd(go, _mm256_cmp_pd(value, zero, _CMP_GT_OQ)));
            _mm256_store_pd(t + s0, _mm256_add_pd(tv, _mm256_and_pd(advance, value)));
            _mm256_store_pd(steps + s0, _mm256_add_pd(st, _mm256_and_pd(go, one)));
            // Done: it did not step (cap or floor), or it converged.
            const int done = _mm256_movemask_pd(_mm256_and_pd(act, _mm256_or_pd(_mm256_andnot_pd(go, act), stop)));
            if (done == 0) continue;
            for (int l = 0; l < 4; ++l)
                if (done & (1 << l)) {
                    const int s = s0 + l;
                    LaneRay& r = rays[ray[std::size_t(s)]];
                    r.t = t[s];
                    r.steps = int(steps[s]);
                    load(s);
                }
        }
    }
}

}  // namespace reliefdf::detail
