#pragma once
/// @file Figures through gnuplot (the `gnuplot-nox` package): SVG or PNG by file extension.

#include <string>

namespace brachio::io {

/// True when a gnuplot executable is on PATH.
bool GnuplotAvailable();

/// Throws InputError naming `flag` for a figure path gnuplot's script cannot carry (quotes,
/// control characters).
void CheckFigurePath(const std::string& output_path, const std::string& flag);

/// The gnuplot terminal line for an output path ending in .svg or .png (throws InputError
/// naming `flag` for any other extension). A PNG is drawn by cairo in DejaVu Sans 12; an SVG
/// names Helvetica 13 and leaves the font to its viewer.
std::string TerminalFor(const std::string& output_path, const std::string& flag, int width = 900,
                        int height = 600);

/// Runs a gnuplot script that writes `output_path`. The script must `set output` to the
/// placeholder `@OUTPUT@`, which is replaced by a temporary path renamed to `output_path` on
/// success. Throws InputError(output_path, ...) if gnuplot is missing or fails.
void RunGnuplot(const std::string& script, const std::string& output_path);

}  // namespace brachio::io
