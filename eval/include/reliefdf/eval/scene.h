#pragma once
/// @file scene.h
/// @brief What the compared methods trace: a baked volume, the surface it was baked from, the
/// tracer over both, and the relaxed cone map of the same surface (the baseline's).
#include <functional>
#include <string>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relaxed_cone_trace.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf::eval {

/// A ReliefTracer variant the file has: its name in the output, and the grid it steps.
struct TracerVariant {
    std::string name;
    TraceVariant variant;
};

/// How a scene makes the tracer over its volume and surface (the CLI's names the file in the error
/// of a volume it cannot step).
using MakeTracer = std::function<ReliefTracer(const Volume& volume, const HeightField& field)>;

/// What the methods trace: the file's volume, the surface it was baked from, the tracer over both,
/// and the relaxed cone map of the same surface. The methods refer into it, so it is not copied.
struct Scene {
    /// `volume` must hold its surface samples. `map` names it in the error thrown (reliefdf::Error)
    /// when it has no grid the tracer steps, which comes before the relaxed cone map's bake.
    Scene(Volume volume, const MakeTracer& make_tracer, const std::string& map);
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    const Volume volume;
    const HeightField field;
    const ReliefTracer tracer;
    const std::vector<TracerVariant> variants;  ///< the variants of `volume` the tracer steps, in output order
    const std::vector<float> cone_ratios;
    const RelaxedConeTracer relaxed;
};

}  // namespace reliefdf::eval
