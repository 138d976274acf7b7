#include "eval/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "src/core/fs.h"

namespace glamr::eval {
namespace {

// Plot colours (one per series, cycling), chosen to stay apart on white and for common colour
// blindness.
constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                    "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

constexpr const char* kStyle = R"css(
:root { color-scheme: light; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: #1d1f23;
  background: #fff; margin: 0 auto; padding: 24px 28px 48px; max-width: 1120px; line-height: 1.45; }
h1 { font-size: 1.7em; margin: 0 0 12px; }
h2 { font-size: 1.3em; margin: 32px 0 10px; padding-bottom: 4px; border-bottom: 2px solid #e3e6ea; }
code { font-family: ui-monospace, "DejaVu Sans Mono", monospace; background: #f2f4f7; padding: 0 3px; border-radius: 3px; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 16px; margin: 0 0 16px;
  padding: 10px 14px; background: #f7f8fa; border: 1px solid #e3e6ea; border-radius: 6px; font-size: 0.92em; }
dl.facts dt { font-weight: 600; color: #4a5160; }
dl.facts dd { margin: 0; font-family: ui-monospace, "DejaVu Sans Mono", monospace; overflow-wrap: anywhere; }
nav#toc ul { margin: 0; padding-left: 20px; }
.table-wrap { overflow-x: auto; margin: 14px 0 20px; }
.table-note { font-size: 0.9em; color: #3d4350; margin: 4px 0 0; }
table.metrics { border-collapse: collapse; font-size: 0.92em; font-variant-numeric: tabular-nums; }
table.metrics caption { text-align: left; font-weight: 600; padding: 0 0 6px; caption-side: top; }
table.metrics th, table.metrics td { padding: 4px 10px; border-bottom: 1px solid #e3e6ea; }
table.metrics thead th { background: #eef1f5; border-bottom: 2px solid #c9ced6; text-align: right; vertical-align: bottom; }
table.metrics thead th:first-child { text-align: left; }
table.metrics td { text-align: right; }
table.metrics th[scope="row"] { text-align: left; font-weight: normal; white-space: nowrap; }
table.metrics tr.sequence-row th { text-align: left; background: #f7f8fa; font-weight: 600; padding-top: 8px; }
table.metrics td.best { background: #eaf5ea; }
table.metrics td.na { color: #9aa1ad; }
table.metrics .unit { font-weight: normal; color: #5b6270; }
figure { margin: 16px 0 24px; }
figcaption { font-size: 0.92em; color: #3d4350; margin-top: 4px; }
figure.plot svg { width: 100%; max-width: 860px; height: auto; display: block; }
svg text { font-family: system-ui, "DejaVu Sans", sans-serif; fill: #3d4350; }
figure.video video { display: block; max-width: 100%; height: auto; background: #000; }
a.download { margin-left: 8px; }
)css";

// Fixed-point with `decimals` digits; "-0.0" becomes "0.0" so that output does not depend on
// the sign of a rounded zero. Independent of the C++ and C locales' grouping (snprintf uses the
// "C" numeric locale unless a program changes it; this project does not).
std::string Fixed(double v, int decimals) {
  const int d = std::max(decimals, 0);
  std::string s(static_cast<size_t>(std::snprintf(nullptr, 0, "%.*f", d, v)), '\0');
  std::snprintf(s.data(), s.size() + 1, "%.*f", d, v);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string Coord(double v) { return Fixed(v, 1); }

std::string FormatValue(double v, int decimals) { return std::isfinite(v) ? Fixed(v, decimals) : "-"; }

// Percent-encodes a relative path for use in src/href (keeps unreserved characters and "/").
std::string UrlPath(const std::string& path) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    const bool keep = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                      c == '.' || c == '_' || c == '~' || c == '/';
    if (keep) {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

// Inline markup of the markdown subset: `code` and **bold**; the rest is escaped text.
std::string Inline(const std::string& s) {
  std::string out;
  size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '`') {
      const size_t end = s.find('`', i + 1);
      if (end != std::string::npos) {
        out += "<code>" + HtmlEscape(s.substr(i + 1, end - i - 1)) + "</code>";
        i = end + 1;
        continue;
      }
    } else if (s.compare(i, 2, "**") == 0) {
      const size_t end = s.find("**", i + 2);
      if (end != std::string::npos && end > i + 2) {
        out += "<strong>" + Inline(s.substr(i + 2, end - i - 2)) + "</strong>";
        i = end + 2;
        continue;
      }
    }
    // Plain text up to the next possible markup character.
    size_t next = s.find_first_of("`*", i + 1);
    if (next == std::string::npos) next = s.size();
    out += HtmlEscape(s.substr(i, next - i));
    i = next;
  }
  return out;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Paragraphs (blank-line separated) and "- " bulleted lists.
void RenderText(std::ostringstream& html, const std::string& text) {
  std::vector<std::vector<std::string>> blocks(1);
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line = Trim(line);
    if (line.empty()) {
      if (!blocks.back().empty()) blocks.emplace_back();
    } else {
      blocks.back().push_back(line);
    }
  }
  bool any = false;
  for (const auto& block : blocks) any = any || !block.empty();
  if (!any) return;
  html << "<div class=\"text\">\n";
  for (const auto& block : blocks) {
    if (block.empty()) continue;
    const bool list = std::all_of(block.begin(), block.end(), [](const std::string& l) { return l.rfind("- ", 0) == 0; });
    if (list) {
      html << "<ul>\n";
      for (const std::string& l : block) html << "<li>" << Inline(Trim(l.substr(2))) << "</li>\n";
      html << "</ul>\n";
    } else {
      std::string joined;
      for (const std::string& l : block) joined += (joined.empty() ? "" : " ") + l;
      html << "<p>" << Inline(joined) << "</p>\n";
    }
  }
  html << "</div>\n";
}

std::string ColumnHeader(const MetricColumn& c) {
  std::string h = HtmlEscape(c.title);
  if (!c.unit.empty()) h += " <span class=\"unit\">(" + HtmlEscape(c.unit) + ")</span>";
  if (c.ranked) h += c.lower_is_better ? " \xE2\x86\x93" : " \xE2\x86\x91";  // ↓ / ↑
  return h;
}

void RenderTable(std::ostringstream& html, const MetricTable& table, int id) {
  ValidateTable(table);
  std::vector<std::string> sequences;
  for (const MetricRow& r : table.rows) {
    if (std::find(sequences.begin(), sequences.end(), r.sequence) == sequences.end()) sequences.push_back(r.sequence);
  }
  const size_t ncol = table.columns.size();
  html << "<div class=\"table-wrap\">\n<table class=\"metrics\" id=\"table-" << id << "\">\n<caption>"
       << HtmlEscape(table.title) << "</caption>\n<thead><tr><th scope=\"col\">Method</th>";
  for (const MetricColumn& c : table.columns) {
    html << "<th scope=\"col\" data-key=\"" << HtmlEscape(c.key) << "\" title=\""
         << (!c.ranked ? "not ranked" : c.lower_is_better ? "lower is better" : "higher is better") << "\">" << ColumnHeader(c)
         << "</th>";
  }
  html << "</tr></thead>\n";
  for (const std::string& seq : sequences) {
    // Best value per column among this sequence's rows, compared at the printed precision.
    std::vector<double> best(ncol, std::numeric_limits<double>::quiet_NaN());
    for (const MetricRow& r : table.rows) {
      if (r.sequence != seq) continue;
      for (size_t c = 0; c < ncol; ++c) {
        const double v = r.values[c];
        if (!std::isfinite(v)) continue;
        if (!std::isfinite(best[c]) || (table.columns[c].lower_is_better ? v < best[c] : v > best[c])) best[c] = v;
      }
    }
    html << "<tbody class=\"sequence-group\" data-sequence=\"" << HtmlEscape(seq) << "\">\n"
         << "<tr class=\"sequence-row\"><th scope=\"rowgroup\" colspan=\"" << ncol + 1 << "\">" << HtmlEscape(seq)
         << "</th></tr>\n";
    for (const MetricRow& r : table.rows) {
      if (r.sequence != seq) continue;
      html << "<tr class=\"metric-row\"><th scope=\"row\">" << HtmlEscape(r.method) << "</th>";
      for (size_t c = 0; c < ncol; ++c) {
        const int dec = table.columns[c].decimals;
        const std::string text = FormatValue(r.values[c], dec);
        if (!std::isfinite(r.values[c])) {
          html << "<td class=\"na\">-</td>";
        } else if (table.columns[c].ranked && text == FormatValue(best[c], dec)) {
          html << "<td class=\"best\"><b>" << text << "</b></td>";
        } else {
          html << "<td>" << text << "</td>";
        }
      }
      html << "</tr>\n";
    }
    html << "</tbody>\n";
  }
  html << "</table>\n";
  for (const std::string& n : table.notes) html << "<p class=\"table-note\">" << HtmlEscape(n) << "</p>\n";
  html << "</div>\n";
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` intervals.
double NiceStep(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double f = norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10;
  return f * mag;
}

int StepDecimals(double step) { return step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9)); }

void RenderPlot(std::ostringstream& html, const ReportPlot& plot, int id) {
  // Layout in SVG user units (the svg scales to the page width).
  const double width = 860, left = 70, right = 18, top = 14, plot_h = 250;
  const double plot_w = width - left - right;
  const double bottom = top + plot_h;

  // Data extent.
  size_t frames = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const ReportSeries& s : plot.series) {
    frames = std::max(frames, s.values.size());
    for (double v : s.values) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  const bool has_data = std::isfinite(lo);
  if (!has_data) {
    lo = 0;
    hi = 1;
  }
  if (lo >= 0) lo = 0;  // errors: start the axis at zero
  if (hi <= lo) hi = lo + 1;
  const double ystep = NiceStep(hi - lo, 5);
  const double ylo = std::floor(lo / ystep + 1e-9) * ystep, yhi = std::ceil(hi / ystep - 1e-9) * ystep;
  const double xmax = std::max<double>(1.0, static_cast<double>(frames) - 1.0);
  const double xstep = std::max(1.0, NiceStep(xmax, 8));
  auto X = [&](double f) { return left + f / xmax * plot_w; };
  auto Y = [&](double v) { return bottom - (v - ylo) / (yhi - ylo) * plot_h; };

  // Legend layout: entries left to right, wrapping; width estimated from the label length.
  struct Entry {
    std::string label, colour;
    bool shade;
    double x, y;
  };
  std::vector<Entry> entries;
  for (size_t k = 0; k < plot.series.size(); ++k) {
    entries.push_back({plot.series[k].label, kPalette[k % kPaletteSize], false, 0, 0});
  }
  if (!plot.shaded.empty()) entries.push_back({plot.shaded_label, "#8a8f99", true, 0, 0});
  const double legend_top = bottom + 52;
  double ex = left, ey = legend_top;
  for (Entry& e : entries) {
    const double w = 34 + 7.0 * static_cast<double>(e.label.size()) + 18;
    if (ex > left && ex + w > width - right) {
      ex = left;
      ey += 20;
    }
    e.x = ex;
    e.y = ey;
    ex += w;
  }
  const double height = (entries.empty() ? bottom + 44 : ey + 14);

  html << "<figure class=\"plot\" id=\"plot-" << id << "\">\n"
       << "<svg class=\"plot-svg\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << Coord(width) << ' '
       << Coord(height) << "\" width=\"" << Coord(width) << "\" height=\"" << Coord(height)
       << "\" role=\"img\" aria-label=\"" << HtmlEscape(plot.title) << "\">\n";
  html << "<rect class=\"plot-area\" x=\"" << Coord(left) << "\" y=\"" << Coord(top) << "\" width=\"" << Coord(plot_w)
       << "\" height=\"" << Coord(plot_h) << "\" fill=\"#fcfcfd\" stroke=\"none\"/>\n";

  // Shaded frame ranges [begin, end): frame f covers [f - 0.5, f + 0.5), clipped to the axes.
  for (const auto& [b, e] : plot.shaded) {
    if (e <= b) continue;
    const double x0 = std::clamp(X(b - 0.5), left, left + plot_w), x1 = std::clamp(X(e - 0.5), left, left + plot_w);
    if (x1 <= x0) continue;
    html << "<rect class=\"shade\" data-begin=\"" << b << "\" data-end=\"" << e << "\" x=\"" << Coord(x0) << "\" y=\""
         << Coord(top) << "\" width=\"" << Coord(x1 - x0) << "\" height=\"" << Coord(plot_h)
         << "\" fill=\"#8a8f99\" fill-opacity=\"0.18\"/>\n";
  }

  // Grid lines and tick labels.
  html << "<g class=\"axis y-axis\" font-size=\"12\" text-anchor=\"end\">\n";
  const int ydec = StepDecimals(ystep);
  const int ny = static_cast<int>(std::llround((yhi - ylo) / ystep));
  for (int i = 0; i <= ny; ++i) {
    const double v = ylo + i * ystep;
    const double y = Y(v);
    html << "<line x1=\"" << Coord(left) << "\" y1=\"" << Coord(y) << "\" x2=\"" << Coord(left + plot_w) << "\" y2=\""
         << Coord(y) << "\" stroke=\"#e3e6ea\" stroke-width=\"1\"/>"
         << "<text x=\"" << Coord(left - 6) << "\" y=\"" << Coord(y + 4) << "\">" << Fixed(v, ydec) << "</text>\n";
  }
  html << "</g>\n<g class=\"axis x-axis\" font-size=\"12\" text-anchor=\"middle\">\n";
  for (double f = 0; f <= xmax + 1e-9; f += xstep) {
    const double x = X(f);
    html << "<line x1=\"" << Coord(x) << "\" y1=\"" << Coord(bottom) << "\" x2=\"" << Coord(x) << "\" y2=\""
         << Coord(bottom + 5) << "\" stroke=\"#5b6270\" stroke-width=\"1\"/>"
         << "<text x=\"" << Coord(x) << "\" y=\"" << Coord(bottom + 19) << "\">" << Fixed(f, 0) << "</text>\n";
  }
  html << "</g>\n";
  html << "<path class=\"frame\" d=\"M" << Coord(left) << ' ' << Coord(top) << "V" << Coord(bottom) << "H"
       << Coord(left + plot_w) << "\" fill=\"none\" stroke=\"#5b6270\" stroke-width=\"1\"/>\n";
  html << "<text class=\"x-label\" x=\"" << Coord(left + plot_w / 2) << "\" y=\"" << Coord(bottom + 38)
       << "\" font-size=\"13\" text-anchor=\"middle\">" << HtmlEscape(plot.x_label) << "</text>\n";
  html << "<text class=\"y-label\" x=\"16\" y=\"" << Coord(top + plot_h / 2) << "\" font-size=\"13\" text-anchor=\"middle\""
       << " transform=\"rotate(-90 16 " << Coord(top + plot_h / 2) << ")\">" << HtmlEscape(plot.y_label) << "</text>\n";
  if (!has_data) {
    html << "<text class=\"no-data\" x=\"" << Coord(left + plot_w / 2) << "\" y=\"" << Coord(top + plot_h / 2)
         << "\" font-size=\"14\" text-anchor=\"middle\">no data</text>\n";
  }

  // Series: one path each, a new subpath after every gap. An isolated point is a zero-length
  // subpath, which the round line cap draws as a dot.
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const ReportSeries& s = plot.series[k];
    std::string d;
    bool pen_down = false;
    for (size_t i = 0; i < s.values.size(); ++i) {
      const double v = s.values[i];
      if (!std::isfinite(v)) {
        pen_down = false;
        continue;
      }
      const bool isolated = !pen_down && (i + 1 >= s.values.size() || !std::isfinite(s.values[i + 1]));
      d += (pen_down ? "L" : "M") + Coord(X(static_cast<double>(i))) + ' ' + Coord(Y(v));
      if (isolated) d += "h0";
      pen_down = true;
    }
    html << "<path class=\"series\" data-series=\"" << k << "\" d=\"" << d << "\" fill=\"none\" stroke=\""
         << kPalette[k % kPaletteSize]
         << "\" stroke-width=\"1.8\" stroke-linejoin=\"round\" stroke-linecap=\"round\"><title>" << HtmlEscape(s.label)
         << "</title></path>\n";
  }

  if (!entries.empty()) {
    html << "<g class=\"legend\" font-size=\"12\">\n";
    for (const Entry& e : entries) {
      if (e.shade) {
        html << "<rect x=\"" << Coord(e.x) << "\" y=\"" << Coord(e.y - 8) << "\" width=\"26\" height=\"12\" fill=\""
             << e.colour << "\" fill-opacity=\"0.25\"/>";
      } else {
        html << "<line x1=\"" << Coord(e.x) << "\" y1=\"" << Coord(e.y - 2) << "\" x2=\"" << Coord(e.x + 26) << "\" y2=\""
             << Coord(e.y - 2) << "\" stroke=\"" << e.colour << "\" stroke-width=\"2.5\"/>";
      }
      html << "<text class=\"legend-label\" x=\"" << Coord(e.x + 32) << "\" y=\"" << Coord(e.y + 2) << "\">"
           << HtmlEscape(e.label) << "</text>\n";
    }
    html << "</g>\n";
  }
  html << "</svg>\n<figcaption>" << HtmlEscape(plot.title) << "</figcaption>\n</figure>\n";
}

void RenderVideo(std::ostringstream& html, const ReportVideo& video, int id) {
  const std::string src = HtmlEscape(UrlPath(video.mp4_path));
  html << "<figure class=\"video\" id=\"video-" << id << "\">\n<video controls muted preload=\"metadata\" src=\"" << src
       << "\"";
  if (!video.poster_path.empty()) html << " poster=\"" << HtmlEscape(UrlPath(video.poster_path)) << "\"";
  html << ">This browser cannot play the video; <a href=\"" << src << "\">download it</a>.</video>\n"
       << "<figcaption>" << HtmlEscape(video.title) << " <a class=\"download\" href=\"" << src
       << "\" download>download MP4</a></figcaption>\n</figure>\n";
}

}  // namespace

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string RenderHtmlReport(const HtmlReport& report) {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       << "<meta name=\"generator\" content=\"GLAMR-Bench\">\n"
       << "<title>" << HtmlEscape(report.title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n"
       << "<header>\n<h1 id=\"report-title\">" << HtmlEscape(report.title) << "</h1>\n";
  if (!report.facts.empty()) {
    html << "<dl class=\"facts\" id=\"facts\">\n";
    for (const auto& [key, value] : report.facts) {
      html << "<dt>" << HtmlEscape(key) << "</dt><dd>" << HtmlEscape(value) << "</dd>\n";
    }
    html << "</dl>\n";
  }
  html << "</header>\n";
  if (!report.sections.empty()) {
    html << "<nav id=\"toc\"><ul>\n";
    for (size_t s = 0; s < report.sections.size(); ++s) {
      html << "<li><a href=\"#section-" << s << "\">" << HtmlEscape(report.sections[s].heading) << "</a></li>\n";
    }
    html << "</ul></nav>\n";
  }
  int tables = 0, plots = 0, videos = 0;
  html << "<main>\n";
  for (size_t s = 0; s < report.sections.size(); ++s) {
    const ReportSection& section = report.sections[s];
    html << "<section class=\"report-section\" id=\"section-" << s << "\">\n<h2>" << HtmlEscape(section.heading)
         << "</h2>\n";
    RenderText(html, section.text_markdownish);
    for (const MetricTable& t : section.tables) RenderTable(html, t, tables++);
    for (const ReportPlot& p : section.plots) RenderPlot(html, p, plots++);
    for (const ReportVideo& v : section.videos) RenderVideo(html, v, videos++);
    html << "</section>\n";
  }
  html << "</main>\n</body>\n</html>\n";
  return html.str();
}

void WriteHtmlReport(const HtmlReport& report, const std::string& path) { AtomicWriteFile(path, RenderHtmlReport(report)); }

}  // namespace glamr::eval
