#include "reliefdf/bake/donnelly_distance.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cell_distance.h"
#include "lower_envelope.h"

namespace reliefdf {
namespace {

/// Sample (site) indices along one axis. Repeat wraps with the tile period. Clamp keeps only the
/// tile: beyond it the surface is flat at the border depth, so a point there is never nearer to P
/// than its projection onto the border.
struct Axis {
    int count = 0;
    bool periodic = false;
    long wrap(long t) const { return wrap_index(t, count, periodic ? WrapMode::Repeat : WrapMode::Clamp); }
    /// dst[t - first] = src[wrap(t)] for t in [first, last], in contiguous runs.
    void gather(const float* src, long first, long last, float* dst) const {
        for (long t = first; t <= last;) {
            const long r = wrap(t), run = std::min(last - t + 1, long(count) - r);
            std::copy_n(src + r, run, dst + (t - first));
            t += run;
        }
    }
    /// Sites one pass must see so that every output in [0, count) finds its minimiser, when no
    /// minimiser lies farther than `reach` texels: periodic axes gather images from the neighbouring
    /// tiles, never more than half a period beyond the outputs.
    std::pair<long, long> span(double reach) const {
        if (!periodic) return {0, count - 1};
        const long ext = std::min<long>(long(std::ceil(reach)), (count + 1) / 2) + 1;
        return {-ext, count - 1 + ext};
    }
};

/// The height field on a grid padded by kPad samples and cells on each side, with the wrap mode
/// applied (the neighbouring tile, or the flat extension of the border, which is the surface there),
/// so that the per-voxel loops index without wrapping. Per cell, what the site bound F(c, z) needs,
/// for the triangles T0 = {x >= y} (corners 00, 10, 11) and T1 = {y >= x} (corners 00, 11, 01).
struct PaddedField {
    static constexpr int kPad = 2;
    int width = 0, height = 0;      ///< samples of the field it pads
    int stride = 0;                 ///< width + 2 kPad + 1
    std::vector<float> depth;       ///< sample (i, j) at at(i, j)
    std::vector<float> min0, min1;  ///< shallowest vertex of T0, T1 of cell (ci, cj), at at(ci, cj)
    std::vector<float> k0, k1;      ///< 1 / sqrt(1 + |grad|^2) of T0, T1
    std::vector<float> far0, far1;  ///< T0's plane at corner 01, T1's at corner 10 (the corners they miss)

    std::size_t at(long i, long j) const { return std::size_t(j + kPad) * stride + std::size_t(i + kPad); }
};

PaddedField make_padded_field(const HeightField& field) {
    const int W = field.width(), H = field.height(), pad = PaddedField::kPad;
    PaddedField p;
    p.width = W;
    p.height = H;
    p.stride = W + 2 * pad + 1;
    const std::size_t n = std::size_t(p.stride) * (H + 2 * pad + 1);
    p.depth.resize(n);
    for (auto* v : {&p.min0, &p.min1, &p.k0, &p.k1, &p.far0, &p.far1}) v->resize(n);
    for (long j = -pad; j <= H + pad; ++j)
        for (long i = -pad; i <= W + pad; ++i) p.depth[p.at(i, j)] = field.sample(i, j);
    tbb::parallel_for(long(-pad), long(H + pad), [&](long cj) {
        for (long ci = -pad; ci < W + pad; ++ci) {
            const double d00 = p.depth[p.at(ci, cj)], d10 = p.depth[p.at(ci + 1, cj)];
            const double d01 = p.depth[p.at(ci, cj + 1)], d11 = p.depth[p.at(ci + 1, cj + 1)];
            const double g0x = d10 - d00, g0y = d11 - d10, g1x = d11 - d01, g1y = d01 - d00;
            const std::size_t c = p.at(ci, cj);
            p.min0[c] = float(std::min({d00, d10, d11}));
            p.min1[c] = float(std::min({d00, d11, d01}));
            p.k0[c] = float(1.0 / std::sqrt(1.0 + g0x * g0x + g0y * g0y));
            p.k1[c] = float(1.0 / std::sqrt(1.0 + g1x * g1x + g1y * g1y));
            p.far0[c] = float(d00 + g0y);  // T0 at (0,1)
            p.far1[c] = float(d00 + g1x);  // T1 at (1,0)
        }
    });
    return p;
}

/// The same surface on a lattice s times finer, in its own units (positions and depths times s):
/// sub-cells on a cell's diagonal split on it, the others lie in one triangle, so the triangulation
/// of the finer samples is the original surface. Clamp keeps the tile's extent, [0, s (n - 1)].
HeightField subdivided(const HeightField& field, int s) {
    const bool repeat = field.wrap() == WrapMode::Repeat;
    const int W = repeat ? field.width() * s : (field.width() - 1) * s + 1;
    const int H = repeat ? field.height() * s : (field.height() - 1) * s + 1;
    std::vector<float> depth(std::size_t(W) * H);
    tbb::parallel_for(0, H, [&](int b) {
        for (int a = 0; a < W; ++a)
            depth[std::size_t(b) * W + a] = float(s * field.depth_at_lattice(double(a) / s, double(b) / s));
    });
    return HeightField(W, H, std::move(depth), field.wrap());
}

// min/max for non-NaN inputs, matching _mm_min_ps/_mm_max_ps in the vector path.
inline float fmax2(float a, float b) { return a > b ? a : b; }
inline float fmin2(float a, float b) { return a < b ? a : b; }
inline float fmax0(float a) { return a > 0.0f ? a : 0.0f; }

/// Lower bound of the squared distance from (c, z) to the solid over triangle T, for a site c with
/// depth dc that is a vertex of T: the larger of the shallowest-vertex bound and the distance to the
/// half-space below T's plane, (dc - z)^2 / (1 + |grad T|^2).
inline float vertex_term(float min_depth, float k, float dc, float z) {
    const float hm = fmax0(min_depth - z), h = fmax0(dc - z) * k;
    return fmax2(hm * hm, h * h);
}
/// The same when c is the cell corner T misses: T lies at least 1/sqrt(2) away laterally, and its
/// plane's value at c stands in for dc.
inline float far_term(float min_depth, float k, float plane_at_c, float z) {
    const float hm = fmax0(min_depth - z), h = fmax0(plane_at_c - z) * k;
    return fmax2(0.5f + hm * hm, h * h);
}

/// Copies n <= kBlock floats; a full block compiles to a few vector moves instead of a memmove call.
template <int kBlock>
inline void copy_block(const float* src, int n, float* dst) {
    if (n == kBlock) {
        for (int c = 0; c < kBlock; ++c) dst[c] = src[c];
    } else {
        for (int c = 0; c < n; ++c) dst[c] = src[c];
    }
}

class DonnellyBaker {
public:
    /// Within this lateral distance every surface point lies over the 4x4 cells around P.
    static constexpr double kNearBand = 2.0;

    DonnellyBaker(const HeightField& field, const VolumeShape& shape, int subdivision)
        : field_(field), shape_(shape), s_(subdivision), padded_(make_padded_field(field)) {
        if (s_ > 1) fine_ = make_padded_field(subdivided(field, s_));
        const PaddedField& sites = s_ > 1 ? fine_ : padded_;
        const bool periodic = field.wrap() == WrapMode::Repeat;
        ax_ = {sites.width, periodic};
        ay_ = {sites.height, periodic};
    }

    void bake_slice(int k, float* out) const {
        const int W = shape_.width, H = shape_.height;
        const float z = float(shape_.slice_depth(k));
        // At or below the deepest sample every voxel is solid.
        if (field_.max_depth() <= z) {
            std::fill(out, out + std::size_t(W) * H, 0.0f);
            return;
        }
        // The envelope passes run on the site lattice (spacing 1/s), in its units: positions and
        // depths scaled by s; outputs are taken at every s-th position (the voxel centres).
        const int s = s_, rows = ay_.count;
        const float zs = z * float(s);
        // F(p, z) <= max(0, d(p) - z)^2 (the column at p is solid), so no minimiser of E(P) lies
        // farther than this.
        const double reach = (field_.max_depth() - z) * s;
        // x pass: g(i, b) = min over sites a of (i - a)^2 + F((a, b), z); stored transposed (b
        // fastest) so that the y pass reads contiguous columns. Rows go in blocks so that the
        // transposed writes fill whole cache lines.
        constexpr int kBlock = 16;
        std::vector<float> g(std::size_t(W) * rows);
        // Plain variables, not a structured binding: clang before 16 cannot capture those in lambdas.
        const auto x_span = ax_.span(reach);
        const long x0 = x_span.first, x1 = x_span.second;
        tbb::parallel_for(tbb::blocked_range<int>(0, (rows + kBlock - 1) / kBlock), [&](const tbb::blocked_range<int>& r) {
            LowerEnvelope env;
            std::vector<float> row(static_cast<std::size_t>(ax_.count)), f(static_cast<std::size_t>(x1 - x0 + 1));
            std::vector<float> block(std::size_t(kBlock) * W);
            for (int blk = r.begin(); blk != r.end(); ++blk) {
                const int b0 = blk * kBlock, n = std::min(kBlock, rows - b0);
                for (int rb = 0; rb < n; ++rb) {
                    if (!site_bounds_row(b0 + rb, zs, row.data())) {  // the whole row is solid
                        for (int i = 0; i < W; ++i) block[std::size_t(i) * kBlock + rb] = 0.0f;
                        continue;
                    }
                    ax_.gather(row.data(), x0, x1, f.data());
                    env.build(f.data(), x0, x1);
                    env.evaluate(W, s, [&](int i, double v) { block[std::size_t(i) * kBlock + rb] = float(v); });
                }
                for (int i = 0; i < W; ++i) copy_block<kBlock>(&block[std::size_t(i) * kBlock], n, &g[std::size_t(i) * rows + b0]);
            }
        });
        // y pass: D(i, j) = min over rows b of (j - b)^2 + g(i, b), columns in blocks likewise.
        const auto y_span = ay_.span(reach);
        const long y0 = y_span.first, y1 = y_span.second;
        tbb::parallel_for(tbb::blocked_range<int>(0, (W + kBlock - 1) / kBlock), [&](const tbb::blocked_range<int>& r) {
            LowerEnvelope env;
            std::vector<float> f(std::size_t(y1 - y0 + 1)), block(std::size_t(kBlock) * H);
            for (int blk = r.begin(); blk != r.end(); ++blk) {
                const int i0 = blk * kBlock, n = std::min(kBlock, W - i0);
                for (int c = 0; c < n; ++c) {
                    ay_.gather(&g[std::size_t(i0 + c) * rows], y0, y1, f.data());
                    env.build(f.data(), y0, y1);
                    env.evaluate(H, s, [&](int j, double v) { block[std::size_t(j) * kBlock + c] = float(std::sqrt(v) / s); });
                }
                for (int j = 0; j < H; ++j) copy_block<kBlock>(&block[std::size_t(j) * kBlock], n, out + std::size_t(j) * W + i0);
            }
        });
        tighten_near_surface(z, out);
    }

    /// Slice k from the baked slices k - 1 (above) and k + 1 (below); see bake_donnelly.
    void interpolate_slice(int k, const float* above, const float* below, float* out) const {
        const std::size_t n = std::size_t(shape_.width) * shape_.height;
        const double dz = shape_.slice_thickness();
        const float z = float(shape_.slice_depth(k));
        const float* depth = field_.depths().data();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t v = r.begin(); v != r.end(); ++v) {
                // In the solid: exactly 0, as the baked slices store it (the bounds would give float dust).
                if (z >= depth[v]) {
                    out[v] = 0.0f;
                    continue;
                }
                const double a = above[v], b = below[v];
                const double concave = std::sqrt(std::max(0.0, 0.5 * (a * a + b * b) - dz * dz));
                out[v] = float(std::max({b, a - dz, concave}));
            }
        });
        tighten_near_surface(z, out);
    }

private:
    /// F((a, b), z) for every site a of row b: the minimum over the triangles of the four cells
    /// around the site (the site is corner 11, 01, 10 and 00 of them). False if all are 0.
    bool site_bounds_row(int b, float z, float* f) const {
        const PaddedField& p = s_ > 1 ? fine_ : padded_;
        const std::size_t ll = p.at(-1, b - 1), lr = ll + 1, ul = p.at(-1, b), ur = ul + 1;  // cells at a = 0
        const float* d = &p.depth[p.at(0, b)];
        const float *min0 = p.min0.data(), *min1 = p.min1.data(), *k0 = p.k0.data(), *k1 = p.k1.data();
        const float *far0 = p.far0.data(), *far1 = p.far1.data();
        const int W = p.width;
        int a = 0;
#if defined(__SSE2__)
        // Four sites at a time: GCC does not vectorise these selects on its own.
        const __m128 vz = _mm_set1_ps(z), zero = _mm_setzero_ps(), half = _mm_set1_ps(0.5f);
        auto load = [](const float* base, std::size_t at) { return _mm_loadu_ps(base + at); };
        auto vertex = [&](__m128 m, __m128 k, __m128 dc) {
            const __m128 hm = _mm_max_ps(_mm_sub_ps(m, vz), zero), h = _mm_mul_ps(_mm_max_ps(_mm_sub_ps(dc, vz), zero), k);
            return _mm_max_ps(_mm_mul_ps(hm, hm), _mm_mul_ps(h, h));
        };
        auto far = [&](__m128 m, __m128 k, __m128 plane) {
            const __m128 hm = _mm_max_ps(_mm_sub_ps(m, vz), zero), h = _mm_mul_ps(_mm_max_ps(_mm_sub_ps(plane, vz), zero), k);
            return _mm_max_ps(_mm_add_ps(half, _mm_mul_ps(hm, hm)), _mm_mul_ps(h, h));
        };
        for (; a + 4 <= W; a += 4) {
            const __m128 dc = _mm_loadu_ps(d + a);
            const std::size_t A = std::size_t(a);
            __m128 v = _mm_min_ps(vertex(load(min0, ll + A), load(k0, ll + A), dc), vertex(load(min1, ll + A), load(k1, ll + A), dc));
            v = _mm_min_ps(v, vertex(load(min1, lr + A), load(k1, lr + A), dc));
            v = _mm_min_ps(v, far(load(min0, lr + A), load(k0, lr + A), load(far0, lr + A)));
            v = _mm_min_ps(v, vertex(load(min0, ul + A), load(k0, ul + A), dc));
            v = _mm_min_ps(v, far(load(min1, ul + A), load(k1, ul + A), load(far1, ul + A)));
            v = _mm_min_ps(v, vertex(load(min0, ur + A), load(k0, ur + A), dc));
            v = _mm_min_ps(v, vertex(load(min1, ur + A), load(k1, ur + A), dc));
            _mm_storeu_ps(f + a, v);
        }
#endif
        for (; a < W; ++a) {
            const float dc = d[a];
            float v = fmin2(vertex_term(min0[ll + a], k0[ll + a], dc, z), vertex_term(min1[ll + a], k1[ll + a], dc, z));
            v = fmin2(v, fmin2(vertex_term(min1[lr + a], k1[lr + a], dc, z), far_term(min0[lr + a], k0[lr + a], far0[lr + a], z)));
            v = fmin2(v, fmin2(vertex_term(min0[ul + a], k0[ul + a], dc, z), far_term(min1[ul + a], k1[ul + a], far1[ul + a], z)));
            v = fmin2(v, fmin2(vertex_term(min0[ur + a], k0[ur + a], dc, z), vertex_term(min1[ur + a], k1[ur + a], dc, z)));
            f[a] = v;
        }
        return std::any_of(f, f + W, [](float v) { return v > 0; });
    }

    /// The lattice bound is weakest next to steep surfaces, where a cell's shallowest corner stands in
    /// for the whole cell. Within kNearBand of P every surface point lies over the 4x4 cells around P,
    /// so the exact distance m to their triangles gives E >= min(m, kNearBand): exact when
    /// m < kNearBand, and otherwise a bound at least as good as the band. Triangles whose cheap lower
    /// bound (lateral gap and shallowest vertex, or the half-space below their plane) cannot beat the
    /// best so far are skipped; the four cells at P go first.
    void tighten_near_surface(float z, float* out) const {
        const int W = shape_.width, H = shape_.height;
        const PaddedField& p = padded_;
        tbb::parallel_for(0, H, [&](int j) {
            for (int i = 0; i < W; ++i) {
                float& value = out[std::size_t(j) * W + i];
                if (value >= kNearBand || z >= p.depth[p.at(i, j)]) continue;
                // The nine sample columns around P are solid points: an upper bound of E. Where the
                // lattice bound already reaches it (within float slack, e.g. over flat ground) it is
                // exact; otherwise it lets the search below skip more triangles. A 0 outside the
                // solid (an interpolated slice a hair above the surface) is always made positive, so
                // the zero set is the solid's.
                double best = kNearBand * kNearBand;
                for (int nj = -1; nj <= 1; ++nj)
                    for (int ni = -1; ni <= 1; ++ni) {
                        const double h = std::max(0.0, double(p.depth[p.at(i + ni, j + nj)]) - z);
                        best = std::min(best, double(ni * ni + nj * nj) + h * h);
                    }
                if (value > 0 && value >= std::sqrt(best) - slack_) continue;
                for (int ring = 0; ring < 2; ++ring)
                    for (int cj = -2; cj < 2; ++cj)
                        for (int ci = -2; ci < 2; ++ci) {
                            const bool inner = ci >= -1 && ci <= 0 && cj >= -1 && cj <= 0;
                            if (inner != (ring == 0)) continue;
                            const double gx = ci < -1 ? -1.0 - ci : std::max(0, ci);
                            const double gy = cj < -1 ? -1.0 - cj : std::max(0, cj);
                            const double gap2 = gx * gx + gy * gy;
                            if (gap2 >= best) continue;
                            const std::size_t c = p.at(i + ci, j + cj);
                            const double d00 = p.depth[c], d10 = p.depth[c + 1];
                            const double d01 = p.depth[c + p.stride], d11 = p.depth[c + p.stride + 1];
                            const double px = -ci, py = -cj;  // P in the cell's frame
                            for (CellTriangle t : {CellTriangle::T0, CellTriangle::T1}) {
                                const bool t0 = t == CellTriangle::T0;
                                const double hm = std::max(0.0, double(t0 ? p.min0[c] : p.min1[c]) - z);
                                const double plane = t0 ? d00 + px * (d10 - d00) + py * (d11 - d10)
                                                        : d00 + px * (d11 - d01) + py * (d01 - d00);
                                const double hs = std::max(0.0, plane - z) * (t0 ? p.k0[c] : p.k1[c]);
                                if (std::max(gap2 + hm * hm, hs * hs) >= best) continue;
                                best = std::min(best, triangle_squared_distance(t, px, py, z, d00, d10, d01, d11));
                            }
                        }
                value = std::max(value, float(std::sqrt(best)));
            }
        });
    }

    const HeightField& field_;
    VolumeShape shape_;
    int s_;
    PaddedField padded_;  ///< the field itself: the exact band, and the sites when s = 1
    PaddedField fine_;    ///< the field on the 1/s site lattice, when s > 1
    Axis ax_, ay_;
    double slack_ = 1e-5 * shape_.depth_texels;  ///< well inside the 1e-4 R float slack of the contract
};

}  // namespace

std::vector<float> bake_donnelly(const HeightField& field, const VolumeShape& shape, const DonnellyOptions& options) {
    if (shape.width != field.width() || shape.height != field.height() || shape.slices < 1 ||
        !(shape.depth_texels > 0))
        throw std::invalid_argument("bake_donnelly: volume shape does not match the height field");
    if (options.lateral_subdivision < 1 || options.lateral_subdivision > 8)
        throw std::invalid_argument("bake_donnelly: lateral_subdivision must be in [1, 8]");

    const DonnellyBaker baker(field, shape, options.lateral_subdivision);
    std::vector<float> volume(shape.voxel_count());
    const std::size_t slice_size = std::size_t(shape.width) * shape.height;
    auto slice = [&](int k) { return volume.data() + std::size_t(k) * slice_size; };
    // Odd slices with a baked slice on either side are bounded from them; the rest are baked.
    const bool interpolate = interpolates_slices(shape, options);
    auto between = [&](int k) { return interpolate && k % 2 == 1 && k + 1 < shape.slices; };
    std::vector<int> baked, bounded;
    for (int k = 0; k < shape.slices; ++k) (between(k) ? bounded : baked).push_back(k);
    std::atomic<int> done{0};
    auto report = [&] {
        const int n = ++done;
        if (options.progress) options.progress(n, shape.slices);
    };
    tbb::parallel_for(std::size_t(0), baked.size(), [&](std::size_t i) {
        baker.bake_slice(baked[i], slice(baked[i]));
        report();
    });
    tbb::parallel_for(std::size_t(0), bounded.size(), [&](std::size_t i) {
        const int k = bounded[i];
        baker.interpolate_slice(k, slice(k - 1), slice(k + 1), slice(k));
        report();
    });
    return volume;
}

}  // namespace reliefdf
