# Styles: presets and style files (docs/styles.md) for the illustration and
# the look of the drawing's layers.
smarticles_add_module(style
  SOURCES style.cpp
  PUBLIC smarticles::engine smarticles::render
  PRIVATE nlohmann_json::nlohmann_json)
