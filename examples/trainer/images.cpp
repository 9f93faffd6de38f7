// The trainer's report images (see images.hpp).
//
// write_png: 8-bit RGB through libpng, with libpng's standard setjmp/longjmp error handling kept
// inside one function that holds no C++ object (so a longjmp skips no destructor); the error text
// is captured by an error callback that only copies it and longjmps back.
// violation_pair: left | kPairGap light-grey columns | right, the overlays blended at kOverlay
// (red (255, 0, 0) where emerged, blue (0, 0, 255) where vanished, magenta where both).
// stack: images top to bottom, left-aligned, on white, `gap` white rows between them.
// write_hausdorff_plot: PLplot's C API on the pngcairo device, in its own stream (plmkstrm, ended
// with plend1), under a static mutex since PLplot's state is global.
#include "images.hpp"

#include <plplot.h>
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>

namespace lol_trainer {
namespace {

constexpr int kPairGap = 4;                         // pixels between the two frames of a pair
constexpr unsigned char kGapGrey = 200;             // their colour
constexpr float kOverlay = 0.6f;                    // the overlay colour's weight
constexpr int kPlotWidth = 960, kPlotHeight = 640;  // the plot's size in pixels

// ---------------------------------------------------------------------------------------------
// libpng

struct PngError {
  char message[256];
};

extern "C" void lol_trainer_png_error(png_structp png, png_const_charp message) {
  auto* error = static_cast<PngError*>(png_get_error_ptr(png));
  if (error != nullptr) {
    std::snprintf(error->message, sizeof(error->message), "%s",
                  message != nullptr ? message : "unknown libpng error");
  }
  png_longjmp(png, 1);
}

extern "C" void lol_trainer_png_warning(png_structp, png_const_charp) {}

// Writes the image; false after a libpng error (message in `error`). Only trivially destructible
// locals live in this frame, and nothing written after setjmp is read after the longjmp.
bool png_write_rows(png_structp png, png_infop info, std::FILE* file, int width, int height,
                    png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

// ---------------------------------------------------------------------------------------------
// pixels

unsigned char to_byte(float v) {
  float u = (v + 1.0f) * 127.5f;
  if (!(u > 0.0f)) u = 0.0f;  // also NaN
  if (u > 255.0f) u = 255.0f;
  return static_cast<unsigned char>(u + 0.5f);
}

unsigned char blend(unsigned char under, unsigned char over) {
  const float v =
      (1.0f - kOverlay) * static_cast<float>(under) + kOverlay * static_cast<float>(over);
  return static_cast<unsigned char>(std::min(255.0f, v + 0.5f));
}

Image filled(int width, int height, unsigned char value) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgb.assign(static_cast<size_t>(width) * height * 3, value);
  return image;
}

void paste(Image& into, const Image& from, int x, int y) {
  for (int i = 0; i < from.height; ++i) {
    std::memcpy(&into.rgb[(static_cast<size_t>(y + i) * into.width + x) * 3],
                &from.rgb[static_cast<size_t>(i) * from.width * 3],
                static_cast<size_t>(from.width) * 3);
  }
}

void check_image(const Image& image, const char* what) {
  if (image.width < 0 || image.height < 0 ||
      image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::invalid_argument(std::string(what) + ": an image's rgb size is not width*height*3");
  }
}

// ---------------------------------------------------------------------------------------------
// PLplot

std::mutex plot_mutex;

// PLplot's text escape character is '#'.
std::string plplot_text(const std::string& text) {
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

double band_half_width(double spread) {
  return std::isfinite(spread) ? std::fabs(spread) : 0.0;
}

bool device_available(const char* name) {
  constexpr int kMaxDevices = 256;
  const char* menus[kMaxDevices] = {};
  const char* names[kMaxDevices] = {};
  const char** menu_pointer = menus;
  const char** name_pointer = names;
  int count = kMaxDevices;
  plgFileDevs(&menu_pointer, &name_pointer, &count);
  for (int i = 0; i < count && i < kMaxDevices; ++i) {
    if (names[i] != nullptr && std::strcmp(names[i], name) == 0) return true;
  }
  return false;
}

struct Rgb {
  int r, g, b;
};
constexpr Rgb kPalette[] = {{31, 119, 180},  {214, 39, 40}, {44, 160, 44},   {255, 127, 14},
                            {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127},
                            {188, 189, 34},  {23, 190, 207}};
constexpr int kPaletteSize = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));

}  // namespace

void write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::runtime_error("write_png: " + path + ": invalid image (" +
                             std::to_string(image.width) + "x" + std::to_string(image.height) +
                             ", " + std::to_string(image.rgb.size()) + " bytes)");
  }
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    throw std::runtime_error("write_png: cannot open " + path + ": " + std::strerror(errno));
  }
  PngError error{};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, lol_trainer_png_error,
                                            lol_trainer_png_warning);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    std::remove(path.c_str());
    throw std::runtime_error("write_png: " + path + ": cannot create the libpng structures");
  }
  std::vector<png_bytep> rows(static_cast<size_t>(image.height));
  for (int i = 0; i < image.height; ++i) {
    // libpng's row pointers are not const; png_write_image only reads them.
    rows[static_cast<size_t>(i)] =
        const_cast<png_bytep>(&image.rgb[static_cast<size_t>(i) * image.width * 3]);
  }
  const bool written = png_write_rows(png, info, file, image.width, image.height, rows.data());
  png_destroy_write_struct(&png, &info);
  const bool stream_ok = std::fflush(file) == 0 && !std::ferror(file);
  const bool closed = std::fclose(file) == 0;
  if (!written || !stream_ok || !closed) {
    std::remove(path.c_str());
    throw std::runtime_error(
        "write_png: " + path + ": " +
        (!written ? std::string("libpng: ") + error.message : std::string("write error")));
  }
}

Image frame_image(const float* frame, int size, int scale) {
  if (frame == nullptr || size <= 0 || scale <= 0) {
    throw std::invalid_argument("frame_image: need a frame, size > 0 and scale > 0");
  }
  Image image = filled(size * scale, size * scale, 0);
  const size_t plane = static_cast<size_t>(size) * size;
  for (int i = 0; i < size * scale; ++i) {
    for (int j = 0; j < size * scale; ++j) {
      const size_t source = static_cast<size_t>(i / scale) * size + static_cast<size_t>(j / scale);
      unsigned char* pixel = &image.rgb[(static_cast<size_t>(i) * image.width + j) * 3];
      for (int c = 0; c < 3; ++c)
        pixel[c] = to_byte(frame[c * plane + source]);
    }
  }
  return image;
}

Image violation_pair(const float* left, const float* right, int size,
                     const std::vector<unsigned char>& emerged,
                     const std::vector<unsigned char>& vanished, int scale) {
  const size_t plane = static_cast<size_t>(size > 0 ? size : 0) * (size > 0 ? size : 0);
  if (emerged.size() != plane || vanished.size() != plane) {
    throw std::invalid_argument("violation_pair: emerged and vanished must have size*size entries");
  }
  const Image left_image = frame_image(left, size, scale);
  Image right_image = frame_image(right, size, scale);
  for (int i = 0; i < right_image.height; ++i) {
    for (int j = 0; j < right_image.width; ++j) {
      const size_t source = static_cast<size_t>(i / scale) * size + static_cast<size_t>(j / scale);
      const bool e = emerged[source] != 0, v = vanished[source] != 0;
      if (!e && !v) continue;
      const unsigned char over[3] = {static_cast<unsigned char>(e ? 255 : 0), 0,
                                     static_cast<unsigned char>(v ? 255 : 0)};
      unsigned char* pixel = &right_image.rgb[(static_cast<size_t>(i) * right_image.width + j) * 3];
      for (int c = 0; c < 3; ++c)
        pixel[c] = blend(pixel[c], over[c]);
    }
  }
  Image pair = filled(2 * left_image.width + kPairGap, left_image.height, kGapGrey);
  paste(pair, left_image, 0, 0);
  paste(pair, right_image, left_image.width + kPairGap, 0);
  return pair;
}

Image stack(const std::vector<Image>& images, int gap) {
  if (gap < 0) throw std::invalid_argument("stack: gap must be >= 0");
  int width = 0;
  long long height = 0;
  for (const Image& image : images) {
    check_image(image, "stack");
    width = std::max(width, image.width);
    height += image.height;
  }
  if (images.empty()) return Image{};
  height += static_cast<long long>(gap) * static_cast<long long>(images.size() - 1);
  if (height > std::numeric_limits<int>::max()) throw std::invalid_argument("stack: too tall");
  Image out = filled(width, static_cast<int>(height), 255);
  int y = 0;
  for (const Image& image : images) {
    paste(out, image, 0, y);
    y += image.height + gap;
  }
  return out;
}

void write_hausdorff_plot(const std::string& path, const std::vector<Series>& series,
                          const std::string& title) {
  // Checks first: PLplot exits the process on some errors and prompts on stdin for a missing
  // device or an unwritable file, so none of those may reach it.
  if (series.empty()) throw std::invalid_argument("write_hausdorff_plot: no series");
  size_t horizons = 0;
  double lo = 0.0, hi = 0.0;
  for (const Series& s : series) {
    if (s.mean.empty() || s.spread.size() != s.mean.size()) {
      throw std::invalid_argument("write_hausdorff_plot: series '" + s.label +
                                  "' needs mean and spread of the same non-zero length");
    }
    horizons = std::max(horizons, s.mean.size());
    for (size_t k = 0; k < s.mean.size(); ++k) {
      if (!std::isfinite(s.mean[k])) continue;
      const double spread = band_half_width(s.spread[k]);
      lo = std::min(lo, s.mean[k] - spread);
      hi = std::max(hi, s.mean[k] + spread);
    }
  }
  if (!(hi > lo)) hi = lo + 1.0;
  hi += 0.08 * (hi - lo);  // room above the highest band

  std::lock_guard<std::mutex> lock(plot_mutex);
  {
    std::FILE* probe = std::fopen(path.c_str(), "wb");
    if (probe == nullptr) {
      throw std::runtime_error("write_hausdorff_plot: cannot open " + path + ": " +
                               std::strerror(errno));
    }
    std::fclose(probe);  // leaves an empty file: the check below sees a failed plot
  }
  if (!device_available("pngcairo")) {
    throw std::runtime_error("write_hausdorff_plot: " + path +
                             ": PLplot has no pngcairo device (is plplot-driver-cairo installed,"
                             " or PLPLOT_DRV_DIR set?)");
  }

  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev("pngcairo");
  plsfnam(path.c_str());
  plspage(0.0, 0.0, kPlotWidth, kPlotHeight, 0, 0);
  const int colors = 2 + 2 * kPaletteSize;  // background, ink, lines, bands
  plscmap0n(colors);
  plscol0a(0, 255, 255, 255, 1.0);
  plscol0a(1, 0, 0, 0, 1.0);
  for (int k = 0; k < kPaletteSize; ++k) {
    plscol0a(2 + k, kPalette[k].r, kPalette[k].g, kPalette[k].b, 1.0);
    plscol0a(2 + kPaletteSize + k, kPalette[k].r, kPalette[k].g, kPalette[k].b, 0.22);
  }
  plinit();
  pladv(0);
  plvpor(0.09, 0.97, 0.1, 0.91);
  const double x_max = static_cast<double>(std::max<size_t>(horizons, 2));
  plwind(1.0, x_max, lo, hi);
  plcol0(1);
  plwidth(1.0);
  plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
  pllab("horizon (steps)", "Hausdorff distance (px)", plplot_text(title).c_str());

  std::vector<std::string> labels;
  std::vector<const char*> label_pointers;
  std::vector<PLINT> options, text_colors, line_colors, line_styles, zeros;
  std::vector<PLFLT> line_widths, zero_widths;
  for (size_t s = 0; s < series.size(); ++s) {
    const Series& one = series[s];
    const int color = static_cast<int>(s % kPaletteSize);
    const int style = 1 + static_cast<int>((s / kPaletteSize) % 8);  // dashed once colours repeat
    // The band: a polygon over each run of finite points.
    std::vector<PLFLT> px, py;
    for (size_t k = 0; k <= one.mean.size(); ++k) {
      const bool finite = k < one.mean.size() && std::isfinite(one.mean[k]);
      if (finite) {
        px.push_back(static_cast<PLFLT>(k + 1));
        py.push_back(one.mean[k]);
        continue;
      }
      if (px.size() >= 2) {
        std::vector<PLFLT> bx, by;
        const size_t first = k - px.size();
        for (size_t q = 0; q < px.size(); ++q) {
          bx.push_back(px[q]);
          by.push_back(py[q] + band_half_width(one.spread[first + q]));
        }
        for (size_t q = px.size(); q-- > 0;) {
          bx.push_back(px[q]);
          by.push_back(py[q] - band_half_width(one.spread[first + q]));
        }
        plcol0(2 + kPaletteSize + color);
        plfill(static_cast<PLINT>(bx.size()), bx.data(), by.data());
        plcol0(2 + color);
        pllsty(style);
        plwidth(2.0);
        plline(static_cast<PLINT>(px.size()), px.data(), py.data());
        pllsty(1);
      } else if (px.size() == 1) {
        plcol0(2 + color);
        plpoin(1, px.data(), py.data(), 17);
      }
      px.clear();
      py.clear();
    }
    labels.push_back(plplot_text(one.label));
    options.push_back(PL_LEGEND_LINE);
    text_colors.push_back(1);
    line_colors.push_back(2 + color);
    line_styles.push_back(style);
    line_widths.push_back(2.0);
    zeros.push_back(0);
    zero_widths.push_back(0.0);
  }
  for (const std::string& label : labels)
    label_pointers.push_back(label.c_str());
  plcol0(1);
  pllsty(1);
  plwidth(1.0);
  PLFLT legend_width = 0.0, legend_height = 0.0;
  const PLINT n = static_cast<PLINT>(series.size());
  pllegend(&legend_width, &legend_height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE | PL_POSITION_VIEWPORT, 0.02,
           0.02, 0.08, 0, 1, 1, 0, 0, n, options.data(), 1.0, 1.0, 2.0, 0.0, text_colors.data(),
           label_pointers.data(), zeros.data(), zeros.data(), zero_widths.data(),
           zero_widths.data(), line_colors.data(), line_styles.data(), line_widths.data(),
           zeros.data(), zero_widths.data(), zeros.data(), nullptr);
  plend1();

  std::error_code code;
  const auto bytes = std::filesystem::file_size(path, code);
  if (code || bytes == 0) {
    std::remove(path.c_str());
    throw std::runtime_error("write_hausdorff_plot: PLplot wrote no " + path);
  }
}

}  // namespace lol_trainer
