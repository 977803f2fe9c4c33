#pragma once
/// @file The report's Markdown → HTML, through libcmark-gfm (Debian's libcmark-gfm-dev and
/// libcmark-gfm-extensions-dev): CommonMark with the GFM table extension. The one file of the
/// report tool that sees cmark-gfm's API.

#include <functional>
#include <string>

namespace brachio::report {

/// Maps the target of a figure (an image alone in its paragraph) to the file the HTML shows.
using FigureSource = std::function<std::string(const std::string& target)>;

/// The HTML body of `markdown` (no <html> or <head>). An image alone in its paragraph becomes
/// `<figure><img src="..." alt="..." /></figure>` with the source `figure_source(target)`.
/// Soft line breaks render as spaces. Raw HTML in the Markdown is not passed through (it is
/// replaced by an HTML comment), so text can never inject markup. Throws std::runtime_error if
/// the library lacks the table extension.
std::string MarkdownToHtml(const std::string& markdown, const FigureSource& figure_source);

}  // namespace brachio::report
