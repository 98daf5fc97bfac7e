#include <cgal_vasc/pipeline/html_report.h>

#include <cgal_vasc/io/compression.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace cgal_vasc::pipeline {

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
    case '&': out += "&amp;"; break;
    case '<': out += "&lt;"; break;
    case '>': out += "&gt;"; break;
    case '"': out += "&quot;"; break;
    default: out += c;
    }
  }
  return out;
}

Histogram make_histogram(const std::vector<double>& values, double lo, double hi, int bins, std::string title,
                         std::string x_label) {
  Histogram h;
  h.title = std::move(title);
  h.x_label = std::move(x_label);
  bins = std::max(1, bins);
  h.counts.assign(static_cast<std::size_t>(bins), 0.0);
  for (int b = 0; b <= bins; ++b)
    h.edges.push_back(lo + (hi - lo) * b / bins);
  for (double v : values) {
    if (!std::isfinite(v))
      continue;
    int b = static_cast<int>(std::floor((v - lo) / (hi - lo) * bins));
    b = std::clamp(b, 0, bins - 1);
    h.counts[static_cast<std::size_t>(b)] += 1.0;
  }
  return h;
}

std::string histogram_svg(const Histogram& h, int width, int height) {
  std::ostringstream s;
  const int left = 46, right = 10, top = 22, bottom = 34;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  double max_count = 0;
  for (double c : h.counts)
    max_count = std::max(max_count, c);
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
    << "' style='font-family:sans-serif;font-size:11px'>";
  s << "<text x='" << width / 2 << "' y='14' text-anchor='middle' font-weight='bold'>" << html_escape(h.title)
    << "</text>";
  s << "<line x1='" << left << "' y1='" << top + plot_h << "' x2='" << left + plot_w << "' y2='" << top + plot_h
    << "' stroke='#333'/>";
  const std::size_t n = h.counts.size();
  for (std::size_t b = 0; b < n; ++b) {
    const double c = h.counts[b];
    // log scale so that a few bad elements stay visible beside millions of good ones
    const double hh = max_count > 0 ? plot_h * std::log1p(c) / std::log1p(max_count) : 0.0;
    const double x = left + plot_w * b / n;
    const bool bad = h.edges[b + 1] <= h.bad_below || h.edges[b] >= h.bad_above;
    s << "<rect x='" << std::fixed << std::setprecision(1) << x << "' y='" << top + plot_h - hh << "' width='"
      << std::max(0.5, plot_w / n - 0.5) << "' height='" << hh << "' fill='" << (bad ? "#d33" : "#4a7bd0")
      << "'><title>[" << h.edges[b] << ", " << h.edges[b + 1] << "): " << std::setprecision(0) << c
      << "</title></rect>";
  }
  s << std::setprecision(3) << std::defaultfloat;
  for (int t = 0; t <= 4; ++t) {
    const double v = h.edges.front() + (h.edges.back() - h.edges.front()) * t / 4.0;
    const double x = left + plot_w * t / 4.0;
    s << "<text x='" << x << "' y='" << top + plot_h + 13 << "' text-anchor='middle'>" << v << "</text>";
  }
  s << "<text x='" << left + plot_w / 2 << "' y='" << height - 4 << "' text-anchor='middle'>"
    << html_escape(h.x_label) << "</text>";
  s << "<text x='4' y='" << top + 10 << "'>" << std::setprecision(0) << std::fixed << max_count << "</text>";
  s << "<text x='4' y='" << top + 22 << "' fill='#777'>(log)</text>";
  s << "</svg>";
  return s.str();
}

Html_report::Html_report(std::string title) : m_title(std::move(title)) {}

void Html_report::heading(const std::string& text, int level) {
  level = std::clamp(level, 1, 4);
  m_body += "<h" + std::to_string(level) + ">" + html_escape(text) + "</h" + std::to_string(level) + ">\n";
}

void Html_report::paragraph(const std::string& text) { m_body += "<p>" + html_escape(text) + "</p>\n"; }

void Html_report::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  m_body += "<table><tr>";
  for (const auto& h : header)
    m_body += "<th>" + html_escape(h) + "</th>";
  m_body += "</tr>\n";
  for (const auto& row : rows) {
    m_body += "<tr>";
    for (const auto& cell : row) {
      if (cell == "PASS")
        m_body += "<td class='pass'>PASS</td>";
      else if (cell == "FAIL")
        m_body += "<td class='fail'>FAIL</td>";
      else
        m_body += "<td>" + html_escape(cell) + "</td>";
    }
    m_body += "</tr>\n";
  }
  m_body += "</table>\n";
}

void Html_report::picture(const std::string& png_bytes, const std::string& caption) {
  m_body += "<figure><img alt='" + html_escape(caption) + "' src='data:image/png;base64," +
            io::base64_encode(png_bytes) + "'/><figcaption>" + html_escape(caption) + "</figcaption></figure>\n";
}

void Html_report::svg(const std::string& svg_markup) { m_body += "<figure>" + svg_markup + "</figure>\n"; }

void Html_report::checks(const std::vector<Check_line>& lines) {
  const auto failed = std::count_if(lines.begin(), lines.end(), [](const Check_line& c) { return !c.pass; });
  if (failed == 0)
    m_body += "<div class='banner pass'>All " + std::to_string(lines.size()) + " checks pass</div>\n";
  else
    m_body += "<div class='banner fail'>" + std::to_string(failed) + " of " + std::to_string(lines.size()) +
              " checks FAIL</div>\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& c : lines)
    rows.push_back({c.name, c.pass ? "PASS" : "FAIL", c.detail});
  table({"check", "result", "detail"}, rows);
}

void Html_report::begin_row() { m_body += "<div class='row'>\n"; }
void Html_report::end_row() { m_body += "</div>\n"; }

std::string Html_report::html() const {
  return "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>" + html_escape(m_title) +
         "</title>\n<style>body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}"
         "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;"
         "font-size:13px}th{background:#f0f0f0}td.pass{background:#d7f5d7;font-weight:bold}td.fail{background:#f8d0d0;"
         "font-weight:bold}.banner{padding:.6em 1em;font-size:1.3em;font-weight:bold;margin:.5em 0}.banner.pass{"
         "background:#d7f5d7}.banner.fail{background:#f8d0d0}figure{display:inline-block;margin:.3em;vertical-align:"
         "top}figcaption{font-size:12px;color:#555}img{max-width:100%;border:1px solid #ddd}.row{display:flex;"
         "flex-wrap:wrap;gap:.5em}</style></head><body>\n<h1>" +
         html_escape(m_title) + "</h1>\n" + m_body + "</body></html>\n";
}

} // namespace cgal_vasc::pipeline
