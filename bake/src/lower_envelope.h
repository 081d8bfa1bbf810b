#pragma once
/// @file lower_envelope.h
/// @brief One-dimensional distance transform of a sampled function: the lower envelope of the
/// parabolas (x - t)^2 + f_t over integer sites t, after Felzenszwalb & Huttenlocher, "Distance
/// Transforms of Sampled Functions", Theory of Computing 8 (2012), algorithm DT(f). Linear in sites
/// plus queries.
///
/// The boundary between parabolas p < q lies at x = num / den with num = f_q - f_p + q^2 - p^2 and
/// den = 2 (q - p) > 0. Boundaries are kept as such fractions and compared by cross-multiplication,
/// so the build performs no division (which would sit on its critical path); in double precision
/// every product is exact to ~1e-16 relative for the magnitudes that occur here (q < 2^21).

#include <cstddef>
#include <vector>

namespace reliefdf {

class LowerEnvelope {
public:
    /// Sites at integer positions first..last with values f[t - first] (all finite, >= 0).
    void build(const float* f, long first, long last) {
        const std::size_t n = std::size_t(last - first + 1);
        site_.resize(n);
        val_.resize(n);
        num_.resize(n + 1);
        den_.resize(n + 1);
        std::size_t k = 0;
        site_[0] = double(first);
        val_[0] = f[0];
        num_[0] = -1.0, den_[0] = 0.0;  // -infinity
        for (std::size_t t = 1; t < n; ++t) {
            const double q = double(first + long(t)), fq = f[t], q2 = fq + q * q;
            double num, den;
            for (;;) {
                const double p = site_[k];
                num = q2 - (val_[k] + p * p);
                den = 2.0 * (q - p);
                // Pop parabola k while the new one undercuts it before k's own left boundary.
                if (k > 0 && num * den_[k] <= num_[k] * den) --k;
                else
                    break;
            }
            ++k;
            site_[k] = q;
            val_[k] = fq;
            num_[k] = num, den_[k] = den;
        }
        size_ = k + 1;
    }

    /// Calls out(i, value) for the queries x = i * stride, i = 0, 1, ..., count-1, in order.
    template <class Out>
    void evaluate(int count, int stride, Out&& out) const {
        std::size_t k = 0;
        for (int i = 0; i < count; ++i) {
            const double x = double(i) * stride;
            // Advance while the next parabola's left boundary lies before x.
            while (k + 1 < size_ && num_[k + 1] < x * den_[k + 1]) ++k;
            const double dx = x - site_[k];
            out(i, dx * dx + val_[k]);
        }
    }

private:
    std::vector<double> site_, val_, num_, den_;
    std::size_t size_ = 0;
};

}  // namespace reliefdf
