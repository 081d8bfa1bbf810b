#include "reliefdf/bake/donnelly_distance.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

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
    long wrap(long t) const {
        if (!periodic) return std::clamp<long>(t, 0, count - 1);
        const long r = t % count;
        return r < 0 ? r + count : r;
    }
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

/// What the per-site bound F(c, z) needs to know about one lattice cell and its two triangles
/// T0 = {x >= y} (corners 00, 10, 11) and T1 = {y >= x} (corners 00, 11, 01).
struct CellBound {
    float min0, min1;  ///< shallowest vertex of T0, T1
    float k0, k1;      ///< 1 / sqrt(1 + |grad|^2) of T0, T1
    float far0, far1;  ///< T0's plane at corner 01 and T1's at corner 10 (the corners they miss)
};

/// Per-cell data on a padded grid: cell (ci, cj), ci in [-1, W-1], cj in [-1, H-1], at index
/// (cj + 1) * (W + 1) + ci + 1, so that every site's four cells exist without wrapping. Cells outside
/// the tile use the wrapped or clamped samples, which is the surface there (the neighbouring tile,
/// or the flat extension).
std::vector<CellBound> make_cell_bounds(const HeightField& field) {
    const int W = field.width(), H = field.height();
    std::vector<CellBound> cells(std::size_t(W + 1) * (H + 1));
    tbb::parallel_for(-1, H, [&](int cj) {
        for (int ci = -1; ci < W; ++ci) {
            const double d00 = field.sample(ci, cj), d10 = field.sample(ci + 1, cj);
            const double d01 = field.sample(ci, cj + 1), d11 = field.sample(ci + 1, cj + 1);
            const double g0x = d10 - d00, g0y = d11 - d10, g1x = d11 - d01, g1y = d01 - d00;
            CellBound& c = cells[std::size_t(cj + 1) * (W + 1) + std::size_t(ci + 1)];
            c.min0 = float(std::min({d00, d10, d11}));
            c.min1 = float(std::min({d00, d11, d01}));
            c.k0 = float(1.0 / std::sqrt(1.0 + g0x * g0x + g0y * g0y));
            c.k1 = float(1.0 / std::sqrt(1.0 + g1x * g1x + g1y * g1y));
            c.far0 = float(d00 + g0y);  // T0 at (0,1)
            c.far1 = float(d00 + g1x);  // T1 at (1,0)
        }
    });
    return cells;
}

/// Lower bound of the squared distance from (c, z) to the solid over triangle T, for a site c with
/// depth dc that is a vertex of T: the larger of the shallowest-vertex bound and the distance to the
/// half-space below T's plane, (dc - z)^2 / (1 + |grad T|^2).
inline float vertex_term(float min_depth, float k, float dc, float z) {
    const float hm = std::max(0.0f, min_depth - z), h = std::max(0.0f, dc - z) * k;
    return std::max(hm * hm, h * h);
}
/// The same when c is the cell corner T misses: T lies at least 1/sqrt(2) away laterally, and its
/// plane's value at c stands in for dc.
inline float far_term(float min_depth, float k, float plane_at_c, float z) {
    const float hm = std::max(0.0f, min_depth - z), h = std::max(0.0f, plane_at_c - z) * k;
    return std::max(0.5f + hm * hm, h * h);
}

class DonnellyBaker {
public:
    /// Within this lateral distance every surface point lies over the 4x4 cells around P.
    static constexpr double kNearBand = 2.0;

    DonnellyBaker(const HeightField& field, const VolumeShape& shape)
        : field_(field), shape_(shape), ax_{field.width(), field.wrap() == WrapMode::Repeat},
          ay_{field.height(), field.wrap() == WrapMode::Repeat}, cells_(make_cell_bounds(field)) {}

    void bake_slice(int k, float* out) const {
        const int W = shape_.width, H = shape_.height;
        const float z = float(shape_.slice_depth(k));
        // F(p, z) <= max(0, d(p) - z)^2 (the column at p is solid), so no minimiser of E(P) lies
        // farther than this; at or below the deepest sample every voxel is solid.
        const double reach = field_.max_depth() - z;
        if (reach <= 0) {
            std::fill(out, out + std::size_t(W) * H, 0.0f);
            return;
        }
        // x pass: g(i, b) = min over sites a of (i - a)^2 + F((a, b), z); stored transposed (b
        // fastest) so that the y pass reads contiguous columns. Rows go in blocks so that the
        // transposed writes fill whole cache lines.
        constexpr int kBlock = 16;
        std::vector<float> g(std::size_t(W) * H);
        const auto [x0, x1] = ax_.span(reach);
        tbb::parallel_for(tbb::blocked_range<int>(0, (H + kBlock - 1) / kBlock), [&](const tbb::blocked_range<int>& r) {
            LowerEnvelope env;
            std::vector<float> row(static_cast<std::size_t>(W)), f(static_cast<std::size_t>(x1 - x0 + 1));
            std::vector<float> block(std::size_t(kBlock) * W);
            for (int blk = r.begin(); blk != r.end(); ++blk) {
                const int b0 = blk * kBlock, n = std::min(kBlock, H - b0);
                for (int rb = 0; rb < n; ++rb) {
                    if (!site_bounds_row(b0 + rb, z, row.data())) {  // the whole row is solid
                        for (int i = 0; i < W; ++i) block[std::size_t(i) * kBlock + rb] = 0.0f;
                        continue;
                    }
                    ax_.gather(row.data(), x0, x1, f.data());
                    env.build(f.data(), x0, x1);
                    env.evaluate(W, [&](int i, double v) { block[std::size_t(i) * kBlock + rb] = float(v); });
                }
                for (int i = 0; i < W; ++i) std::copy_n(&block[std::size_t(i) * kBlock], n, &g[std::size_t(i) * H + b0]);
            }
        });
        // y pass: D(i, j) = min over rows b of (j - b)^2 + g(i, b), columns in blocks likewise.
        const auto [y0, y1] = ay_.span(reach);
        tbb::parallel_for(tbb::blocked_range<int>(0, (W + kBlock - 1) / kBlock), [&](const tbb::blocked_range<int>& r) {
            LowerEnvelope env;
            std::vector<float> f(std::size_t(y1 - y0 + 1)), block(std::size_t(kBlock) * H);
            for (int blk = r.begin(); blk != r.end(); ++blk) {
                const int i0 = blk * kBlock, n = std::min(kBlock, W - i0);
                for (int c = 0; c < n; ++c) {
                    ay_.gather(&g[std::size_t(i0 + c) * H], y0, y1, f.data());
                    env.build(f.data(), y0, y1);
                    env.evaluate(H, [&](int j, double v) { block[std::size_t(j) * kBlock + c] = float(std::sqrt(v)); });
                }
                for (int j = 0; j < H; ++j)
                    std::copy_n(&block[std::size_t(j) * kBlock], n, out + std::size_t(j) * W + i0);
            }
        });
        tighten_near_surface(z, out);
    }

private:
    /// F((a, b), z) for every site a of row b: the minimum over the triangles of the four cells
    /// around the site (the site is corner 11, 01, 10 and 00 of them). False if all are 0.
    bool site_bounds_row(int b, float z, float* f) const {
        const int W = shape_.width;
        const float* d = &field_.depths()[std::size_t(b) * W];
        const CellBound* below = &cells_[std::size_t(b) * (W + 1)];  // cells (a-1, b-1) at [a]
        const CellBound* above = below + (W + 1);                    // cells (a-1, b) at [a]
        float any = 0;
        for (int a = 0; a < W; ++a) {
            const float dc = d[a];
            const CellBound &ll = below[a], &lr = below[a + 1], &ul = above[a], &ur = above[a + 1];
            f[a] = std::min({vertex_term(ll.min0, ll.k0, dc, z), vertex_term(ll.min1, ll.k1, dc, z),
                             vertex_term(lr.min1, lr.k1, dc, z), far_term(lr.min0, lr.k0, lr.far0, z),
                             vertex_term(ul.min0, ul.k0, dc, z), far_term(ul.min1, ul.k1, ul.far1, z),
                             vertex_term(ur.min0, ur.k0, dc, z), vertex_term(ur.min1, ur.k1, dc, z)});
            any = std::max(any, f[a]);
        }
        return any > 0;
    }

    /// The lattice bound is weakest next to steep surfaces, where a cell's shallowest corner stands in
    /// for the whole cell. Within kNearBand of P every surface point lies over the 4x4 cells around P,
    /// so the exact distance m to those cells gives E >= min(m, kNearBand): exact when m < kNearBand,
    /// and otherwise a bound at least as good as the band.
    void tighten_near_surface(float z, float* out) const {
        const int W = shape_.width, H = shape_.height;
        tbb::parallel_for(0, H, [&](int j) {
            for (int i = 0; i < W; ++i) {
                float& value = out[std::size_t(j) * W + i];
                if (value >= kNearBand || z >= field_.sample(i, j)) continue;
                double best = kNearBand * kNearBand;
                // Inner cells first (lateral distance 0), then the ring, skipping cells that cannot beat
                // the best so far: lateral gap^2 + (shallowest corner above z)^2.
                for (int ring = 0; ring < 2; ++ring)
                    for (int cj = -2; cj < 2; ++cj)
                        for (int ci = -2; ci < 2; ++ci) {
                            const bool inner = ci >= -1 && ci <= 0 && cj >= -1 && cj <= 0;
                            if (inner != (ring == 0)) continue;
                            const double gx = ci < -1 ? -1.0 - ci : std::max(0, ci), gy = cj < -1 ? -1.0 - cj : std::max(0, cj);
                            const double d00 = field_.sample(i + ci, j + cj), d10 = field_.sample(i + ci + 1, j + cj);
                            const double d01 = field_.sample(i + ci, j + cj + 1), d11 = field_.sample(i + ci + 1, j + cj + 1);
                            const double hm = std::max(0.0, std::min({d00, d10, d01, d11}) - z);
                            if (gx * gx + gy * gy + hm * hm >= best) continue;
                            best = std::min(best, cell_squared_distance(-ci, -cj, z, d00, d10, d01, d11));
                        }
                value = std::max(value, float(std::sqrt(best)));
            }
        });
    }

    const HeightField& field_;
    VolumeShape shape_;
    Axis ax_, ay_;
    std::vector<CellBound> cells_;
};

}  // namespace

std::vector<float> bake_donnelly(const HeightField& field, const VolumeShape& shape, const DonnellyOptions& options) {
    if (shape.width != field.width() || shape.height != field.height() || shape.slices < 1 ||
        !(shape.depth_texels > 0))
        throw std::invalid_argument("bake_donnelly: volume shape does not match the height field");

    const DonnellyBaker baker(field, shape);
    std::vector<float> volume(shape.voxel_count());
    const std::size_t slice_size = std::size_t(shape.width) * shape.height;
    std::atomic<int> done{0};
    tbb::parallel_for(0, shape.slices, [&](int k) {
        baker.bake_slice(k, volume.data() + std::size_t(k) * slice_size);
        const int n = ++done;
        if (options.progress) options.progress(n, shape.slices);
    });
    return volume;
}

}  // namespace reliefdf
