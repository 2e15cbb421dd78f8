// The methods x phantoms image grid of the method study (thesis Figure 3.10), drawn
// with cairo: one pixel-exact n x n image per panel (study_charts.hpp).
#include <cairo/cairo-svg.h>
#include <cairo/cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>

#include "ect/core/error.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/studies/study_charts.hpp"
#include "study_text.hpp"

namespace ect::studies {
using text::fmt;
using text::percent;

namespace {

struct GridLayout {
  int columns = 0, rows = 0;
  double panel = 96, column_width = 132, header = 48, row_label = 15, caption = 26, margin = 10;
  double width() const { return 2 * margin + columns * column_width; }
  double height() const { return 2 * margin + header + rows * (row_label + panel + caption); }
};

void draw_grid(cairo_t* cr, const StudyResult& r, const std::vector<const GridPanel*>& panels,
               const std::vector<std::string>& phantoms, const std::vector<std::string>& rows, const GridLayout& L,
               const std::string& title, const std::string& subtitle) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 12);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, L.margin, L.margin + 12);
  cairo_show_text(cr, title.c_str());
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 9);
  cairo_move_to(cr, L.margin, L.margin + 25);
  cairo_show_text(cr, subtitle.c_str());
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 10);
  for (std::size_t j = 0; j < phantoms.size(); ++j) {
    cairo_move_to(cr, L.margin + j * L.column_width, L.margin + L.header - 6);
    cairo_show_text(cr, phantoms[j].c_str());
  }
  const int n = r.grid_n;
  const double cell = L.panel / n;
  const plot::Colour bg{0.72, 0.78, 0.86, 1.0};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double y0 = L.margin + L.header + i * (L.row_label + L.panel + L.caption);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 10);
    cairo_move_to(cr, L.margin, y0 + 11);
    cairo_show_text(cr, rows[i].c_str());
    cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (std::size_t j = 0; j < phantoms.size(); ++j) {
      const GridPanel* g = panels[i * phantoms.size() + j];
      if (!g) continue;
      const double x0 = L.margin + j * L.column_width, py = y0 + L.row_label;
      // One n x n image surface per panel, scaled up without interpolation: compact in SVG
      // (one embedded PNG instead of n*n rectangles) and pixel-exact in PNG.
      cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, n, n);
      cairo_surface_flush(img);
      unsigned char* data = cairo_image_surface_get_data(img);
      const int stride = cairo_image_surface_get_stride(img);
      for (int p = 0; p < n * n; ++p) {
        const double v = g->image[p];
        const plot::Colour c = std::isfinite(v) ? plot::map_colour(plot::ColourMap::kGrey, v) : bg;
        auto byte = [](double x) { return static_cast<std::uint32_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0)); };
        auto* px = reinterpret_cast<std::uint32_t*>(data + (p / n) * stride) + (p % n);
        *px = (0xFFu << 24) | (byte(c.r) << 16) | (byte(c.g) << 8) | byte(c.b);
      }
      cairo_surface_mark_dirty(img);
      cairo_save(cr);
      cairo_translate(cr, x0, py);
      cairo_scale(cr, cell, cell);
      cairo_set_source_surface(cr, img, 0, 0);
      cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
      cairo_rectangle(cr, 0, 0, n, n);
      cairo_fill(cr);
      cairo_restore(cr);
      cairo_surface_destroy(img);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_set_font_size(cr, 9);
      const std::string caption = g->truth ? "truth (X)"
                                           : "e=" + fmt(g->relative_error, "%.2f") + " eP=" + fmt(g->truncated_error, "%.2f") +
                                                 " r=" + fmt(g->correlation, "%.2f");
      cairo_move_to(cr, x0, py + L.panel + 12);
      cairo_show_text(cr, caption.c_str());
    }
  }
}

}  // namespace

void write_grid_figure(const StudyResult& r, const std::string& case_name, double level, const std::string& stem,
                       std::vector<std::string>& written) {
  std::vector<std::string> phantoms, rows;
  for (const auto& g : r.grid)
    if (g.case_name == case_name && g.noise == level) {
      if (std::find(phantoms.begin(), phantoms.end(), g.phantom) == phantoms.end()) phantoms.push_back(g.phantom);
      if (std::find(rows.begin(), rows.end(), g.row) == rows.end()) rows.push_back(g.row);
    }
  if (phantoms.empty()) return;
  std::vector<const GridPanel*> panels(rows.size() * phantoms.size(), nullptr);
  for (const auto& g : r.grid)
    if (g.case_name == case_name && g.noise == level) {
      const auto i = std::find(rows.begin(), rows.end(), g.row) - rows.begin();
      const auto j = std::find(phantoms.begin(), phantoms.end(), g.phantom) - phantoms.begin();
      panels[static_cast<std::size_t>(i) * phantoms.size() + static_cast<std::size_t>(j)] = &g;
    }
  GridLayout L;
  L.columns = static_cast<int>(phantoms.size());
  L.rows = static_cast<int>(rows.size());
  const std::string title = case_name + ", noise " + percent(level);
  const std::string subtitle =
      "K_EN shown truncated to [0,1]: black 0 = gas, white 1 = packed bed. e = relative error of K, "
      "eP = of the truncated K, r = correlation";
  const int w = static_cast<int>(std::ceil(std::max(L.width(), 720.0))), h = static_cast<int>(std::ceil(L.height()));
  {
    cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
    cairo_t* cr = cairo_create(s);
    draw_grid(cr, r, panels, phantoms, rows, L, title, subtitle);
    cairo_destroy(cr);
    const auto st = cairo_surface_write_to_png(s, (stem + ".png.tmp").c_str());
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) throw Error(stem + ".png: cannot write (" + cairo_status_to_string(st) + ")");
  }
  {
    cairo_surface_t* s = cairo_svg_surface_create((stem + ".svg.tmp").c_str(), w, h);
    cairo_t* cr = cairo_create(s);
    draw_grid(cr, r, panels, phantoms, rows, L, title, subtitle);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    const auto st = cairo_surface_status(s);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) throw Error(stem + ".svg: cannot write (" + cairo_status_to_string(st) + ")");
  }
  // Written under temporary names and renamed: a failed run leaves no half-written figure.
  for (const char* ext : {".png", ".svg"}) {
    std::error_code ec;
    std::filesystem::rename(stem + ext + ".tmp", stem + ext, ec);
    if (ec) throw Error(stem + ext + ": cannot rename the temporary file into place (" + ec.message() + ")");
    written.push_back(stem + ext);
  }
}

}  // namespace ect::studies
