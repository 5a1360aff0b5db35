#pragma once
/// @file
/// @brief smarticles' public entry points, for embedding it as a library.
///
/// A run, in four calls:
///  1. a model: field::load_model_file() or field::parse_model() (JSON, SPEC
///     §2; errors name the JSON path), or a field::Model built in code;
///  2. its field: field::Field, the compiled tape and the Embree BVH;
///  3. the lines: engine::run() with engine::EngineOptions (the CLI's flags);
///  4. the output: engine::write_features_json() (SPEC §5.1), or
///     render::make_drawing() with render::write_svg() / render::write_png().
///
/// Threads: engine::run() uses the oneTBB task arena it is called in; run it
/// inside a tbb::task_arena to choose the number of threads. The result does
/// not depend on that number (docs/architecture.md). A field::Field is
/// immutable and may be shared by any number of runs on any threads; each run
/// owns its blackboard and smarticles.
///
/// Only what these headers declare is the public API; the rest of the tree
/// may change freely.

#include "engine/features_json.hpp"
#include "engine/manager.hpp"
#include "field/field.hpp"
#include "field/loader.hpp"
#include "render/drawing.hpp"
#include "render/writers.hpp"
