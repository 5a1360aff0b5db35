#pragma once
/// @file
/// @brief smarticles' public API for embedding it as a library: include this
/// one header and link `smarticles::smarticles`.
///
/// A run in three calls:
/// @code
/// #include <smarticles/smarticles.hpp>
///
/// const smarticles::Model model = smarticles::Model::load("pear.json");
/// const smarticles::Result result = model.run({.threads = 2, .seed = 7});
/// smarticles::write_svg(smarticles::make_drawing(result), "pear.svg");
/// @endcode
///
/// - A Model comes from JSON text (Model::parse()), a file (Model::load())
///   or a tree built in code (Node, ModelSpec, Model::build()). It owns the
///   compiled field, is immutable and may be run from many threads at once.
/// - Model::run() takes RunOptions (threads or the caller's
///   tbb::task_arena, seed, resolution, LOD, budgets, a stop flag and
///   callbacks) and returns a Result: lines with kind, stage and per-point
///   visibility, statistics, and whether the run was stopped early.
/// - A Result is drawn by make_drawing() and written by write_svg(),
///   write_png(), handed to a DrawingSink by draw(), or written as data by
///   write_features_json().
/// - Behaviours of the host's own (Behaviour, Behaviours) run on the surface
///   by name like the built-in ones, from seeds the host gives
///   (RunOptions::tasks).
/// - Every failure is an Error, with the JSON path when the model is at fault.
///
/// Only the headers under `smarticles/` are the public API.

#include <smarticles/behaviour.hpp>
#include <smarticles/camera.hpp>
#include <smarticles/drawing.hpp>
#include <smarticles/error.hpp>
#include <smarticles/features.hpp>
#include <smarticles/model.hpp>
#include <smarticles/node.hpp>
#include <smarticles/result.hpp>
#include <smarticles/run_options.hpp>
#include <smarticles/style.hpp>
#include <smarticles/vec.hpp>
#include <smarticles/version.hpp>
