// The static HTML report of a benchmark run (`glamr bench ... --out DIR` writes DIR/report.html):
// one self-contained page that opens from disk with no server and no network. CSS is inline,
// there is no JavaScript, plots are inline SVG, and videos are referenced by relative paths.
// The page is described in docs/report.md.
//
// What the page holds, with the ids and classes it gives its elements (stable; tests query them):
//  - <h1 id="report-title">, then the facts as <dl class="facts" id="facts"> (one <dt>/<dd> pair
//    per fact, in the given order), then a table of contents <nav id="toc"> when there are
//    sections.
//  - One <section class="report-section" id="section-S"> per section (S counts from 0), with an
//    <h2>, the text, then its tables, plots and videos in that order.
//  - Tables: <table class="metrics" id="table-N"> with the table's title as <caption>, a header
//    row "Method | <title> (<unit>) ↓/↑", and one <tbody class="sequence-group"
//    data-sequence="..."> per sequence (first-appearance order) that starts with a
//    <tr class="sequence-row"> naming the sequence and then has one <tr class="metric-row"> per
//    method. The best value of each column within a sequence is <td class="best"><b>..</b></td>
//    (compared at the printed precision, ties all bold, like TableToMarkdown); NaN prints as
//    "-" in <td class="na">. The table's notes follow it as <p class="table-note">.
//  - Plots: <figure class="plot" id="plot-N"> holding one <svg class="plot-svg"> (axes with tick
//    labels, axis labels, light <rect class="shade"> per shaded range, one
//    <path class="series" data-series="K"> per series, a legend <g class="legend">) and a
//    <figcaption> with the title. A series is drawn as one SVG <path> rather than a <polyline>
//    because a polyline cannot have gaps: each run of finite values is one "M ... L ..."
//    subpath, so a NaN breaks the line and the number of "M" commands is the number of runs.
//  - Videos: <figure class="video" id="video-N"> holding
//    <video controls muted preload="metadata" src="..." poster="..."> and a <figcaption> with
//    the title and a download link (<a class="download" href="..." download>).
// N counts tables, plots and videos separately over the whole page, from 0.
//
// All text is HTML-escaped; paths are percent-encoded (except "/") and escaped. The output is
// deterministic: the same report gives the same bytes (no dates, no randomness; the caller puts
// a date into `facts` if it wants one).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "eval/report_table.h"

namespace glamr::eval {

// One line of a plot; values[i] is frame i. NaN = a gap in the line.
struct ReportSeries {
  std::string label;
  std::vector<double> values;
};

// One per-frame plot (e.g. per-frame G-MPJPE of each method on one sequence).
struct ReportPlot {
  std::string title;                        // the <figcaption>, e.g. "seq_0000: G-MPJPE per frame"
  std::string x_label = "frame";
  std::string y_label;                      // e.g. "G-MPJPE (mm)"
  std::vector<ReportSeries> series;         // one line per method, coloured from a fixed palette
  std::vector<std::pair<int, int>> shaded;  // frame ranges [begin, end) drawn as light rectangles
  std::string shaded_label = "occluded";    // the legend entry of the shaded ranges (when any)
};

// A video beside the report. Both paths are relative to the report's folder (they are written
// into src/href/poster as they are, percent-encoded); poster_path may be empty.
struct ReportVideo {
  std::string title;
  std::string mp4_path;
  std::string poster_path;
};

struct ReportSection {
  std::string heading;
  // Prose in a small markdown subset: blank lines separate paragraphs; a block whose lines all
  // start with "- " is a bulleted list; inline `code` and **bold**. Everything else is text.
  std::string text_markdownish;
  std::vector<MetricTable> tables;
  std::vector<ReportPlot> plots;
  std::vector<ReportVideo> videos;
};

struct HtmlReport {
  std::string title;
  std::vector<std::pair<std::string, std::string>> facts;  // key/value: spec, seed, commit, date, timings
  std::vector<ReportSection> sections;
};

// The whole page. Throws glamr::Error when a table is malformed (ValidateTable).
std::string RenderHtmlReport(const HtmlReport& report);
// Renders and writes the page atomically (AtomicWriteFile; missing parent folders are created).
void WriteHtmlReport(const HtmlReport& report, const std::string& path);

// Exposed for tests and other HTML writers: escapes & < > " ' as entities.
std::string HtmlEscape(const std::string& text);

}  // namespace glamr::eval
