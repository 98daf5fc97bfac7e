/// \file html_report.h
/// \brief A self-contained HTML report (inline CSS, pictures as base64 data URIs, histograms as
/// inline SVG): one file a person opens in any browser, no network, no scripts.
#pragma once

#include <string>
#include <vector>

namespace cgal_vasc::pipeline {

struct Histogram {
  std::string title;
  std::string x_label;
  std::vector<double> edges;        ///< bin edges, counts.size() + 1 of them
  std::vector<double> counts;       ///< per bin
  double bad_below = -1e300;        ///< bins entirely below this are drawn in red
  double bad_above = 1e300;         ///< bins entirely above this are drawn in red
};

/// \brief Builds a histogram with `bins` equal bins over [lo, hi] (values outside are clamped).
Histogram make_histogram(const std::vector<double>& values, double lo, double hi, int bins, std::string title,
                         std::string x_label);

/// \brief Inline SVG bar chart of a histogram.
std::string histogram_svg(const Histogram& h, int width_px = 420, int height_px = 200);

struct Check_line {
  std::string name;
  bool pass = false;
  std::string detail;
};

class Html_report {
public:
  explicit Html_report(std::string title);
  void heading(const std::string& text, int level = 2);
  void paragraph(const std::string& text);
  /// \brief A table; cells are escaped. A cell "PASS"/"FAIL" is coloured.
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  /// \brief A PNG (its bytes) shown inline with a caption.
  void picture(const std::string& png_bytes, const std::string& caption);
  void svg(const std::string& svg_markup);
  /// \brief The checks as a table with a coloured pass/fail column, and a summary banner.
  void checks(const std::vector<Check_line>& lines);
  /// \brief Starts a row of side-by-side blocks (pictures, SVGs) ended by end_row().
  void begin_row();
  void end_row();
  std::string html() const;

private:
  std::string m_title;
  std::string m_body;
};

/// \brief HTML-escapes &, <, >, ".
std::string html_escape(const std::string& text);

} // namespace cgal_vasc::pipeline
