#include "reliefdf/eval/methods.h"

#include "reliefdf/runtime/relaxed_cone_trace.h"

namespace reliefdf::eval {
namespace {

// The kernels of the entries. Each is called with (x, y, d) for its converge-mode trace; the
// baselines with a step count k as well, for a k-step trace.

/// Sphere tracing through one of the file's grids, with the exact finish.
struct SphereTrace {
    const ReliefTracer& tracer;
    TraceOptions converge;  ///< with the variant to step
    TraceHit operator()(double x, double y, const Direction& d) const { return tracer.trace(x, y, d, converge); }
    /// One recorded trajectory per ray gives all k at the cost of one trace.
    void operator()(double x, double y, const Direction& d, std::span<double> t_after) const {
        tracer.trajectory(x, y, d, converge.variant, t_after);
    }
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        TraceOptions fixed = converge;
        fixed.mode = TraceMode::FixedSteps;
        fixed.fixed_steps = k;
        return tracer.trace(x, y, d, fixed);
    }
};

/// Sphere tracing of at most k steps (fewer where it converges), then the exact finish.
struct SphereTraceBudget {
    const ReliefTracer& tracer;
    TraceOptions converge;
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        TraceOptions budget = converge;
        budget.max_steps = k;
        return tracer.trace(x, y, d, budget);
    }
};

/// POM (DirectX SDK sample: --pom-samples linear samples by view angle, 8 bisections).
struct Pom {
    const HeightField& field;
    double depth_texels;
    PomOptions options;
    TraceHit operator()(double x, double y, const Direction& d) const {
        return pom_trace(field, depth_texels, x, y, d, options);
    }
    /// k linear samples at any view angle, then the bisections.
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        PomOptions o = options;
        o.min_samples = o.max_samples = k;
        return pom_trace(field, depth_texels, x, y, d, o);
    }
};

/// Relaxed cone stepping (GPU Gems 3 ch. 18: 15 cone steps, 8 binary steps).
struct RelaxedCones {
    const RelaxedConeTracer& tracer;
    TraceHit operator()(double x, double y, const Direction& d) const { return tracer.trace(x, y, d); }
    /// k cone steps, then the binary search.
    TraceHit operator()(double x, double y, const Direction& d, int k) const {
        RelaxedConeTraceOptions o;
        o.cone_steps = k;
        return tracer.trace(x, y, d, o);
    }
};

/// TraceSteps of a baseline: a k-step trace of its own for every k. They cannot share one
/// trajectory, since each ends with a search over what its k steps traversed.
template <class Kernel>
TraceSteps each_k(Kernel kernel) {
    return [kernel](double x, double y, const Direction& d, std::span<double> t_after) {
        for (std::size_t k = 1; k <= t_after.size(); ++k) t_after[k - 1] = kernel(x, y, d, int(k)).t;
    };
}

}  // namespace

std::vector<Method> method_table(const Scene& scene, const TraceOptions& converge, const PomOptions& pom_options) {
    std::vector<Method> methods;
    for (const TracerVariant& v : scene.variants) {
        TraceOptions options = converge;
        options.variant = v.variant;
        const SphereTrace sphere{scene.tracer, options};
        methods.push_back({.name = v.name, .trace = sphere, .trace_steps = sphere, .trace_fixed = sphere, .trace_budget = SphereTraceBudget{scene.tracer, options}, .exact_finish = true, .trace_all = {}});
    }
    const Pom pom{scene.field, scene.volume.shape.depth_texels, pom_options};
    methods.push_back({.name = "pom", .trace = pom, .trace_steps = each_k(pom), .trace_fixed = pom, .trace_budget = pom, .exact_finish = false, .trace_all = {}});
    const RelaxedCones cones{scene.relaxed};
    methods.push_back({.name = "relaxed_cone", .trace = cones, .trace_steps = each_k(cones), .trace_fixed = cones, .trace_budget = cones, .exact_finish = false, .trace_all = {}});
    return methods;
}

}  // namespace reliefdf::eval
