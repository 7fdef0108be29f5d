#pragma once
// comap's figures are drawn by gnuplot (Debian package gnuplot-nox: pngcairo
// and svg terminals, no X). It is a maintained plotting program with round
// ticks, legends, shaded bands, error bars and vector output, and driving it
// keeps comap free of a plotting library's API in its own build.
//
// gnuplot runs as a child process started with fork/exec and an argument
// list (never through a shell); the script, data included as datablocks,
// goes through a temporary file. Nothing here is thread-safe in the sense of
// sharing a script, but separate calls may run from separate threads.

#include <string>

namespace comap::plot {

/// The gnuplot program: $COMAP_GNUPLOT if set and not empty, else "gnuplot"
/// looked up on PATH.
std::string gnuplot_program();

/// Runs `script` through gnuplot and waits for it. `what` names the figure in
/// errors. Throws comap::Exception (kNotFound) when the program cannot be
/// started, with the Debian package to install, and (kInternal) when gnuplot
/// exits with an error, quoting its messages.
void run_gnuplot(const std::string& script, const std::string& what);

/// `text` as a single-quoted gnuplot string literal (no escapes are
/// interpreted inside; a quote is doubled, line breaks become spaces).
std::string quoted(const std::string& text);

}  // namespace comap::plot
