#include "comap/sim/map_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "comap/core/result.hpp"
#include "comap/sim/scene_analysis.hpp"

namespace comap::sim {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw Exception(ErrorCode::kInvalidArgument, "map '" + file + "': " + what);
}

double number_field(const YAML::Node& root, const std::string& file, const char* key, std::optional<double> fallback) {
  const YAML::Node n = root[key];
  if (!n.IsDefined()) {
    if (fallback) return *fallback;
    fail(file, std::string("missing field '") + key + "'");
  }
  double v;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    fail(file, std::string("field '") + key + "' must be a number, got '" + (n.IsScalar() ? n.Scalar() : "a list") + "'");
  return v;
}

enum class PixelClass : std::uint8_t { kFree, kOccupied, kUnknown };

// Far beyond any building at 5 cm (a 500 x 500 m site), and about 200 MB with
// the pixel classes: a corrupt or hostile header cannot make the loader
// allocate gigabytes.
constexpr std::uint64_t kMaxImagePixels = 100'000'000;

struct ImageHeader {
  std::uint64_t width{0}, height{0};
  std::uint64_t data_bytes{0};  ///< pixel bytes a binary PNM must hold; 0 where unknown
};

/// Width and height from a PNM (P1..P6) or PNG header, read without decoding,
/// or nothing for another format or a header that does not parse.
std::optional<ImageHeader> read_image_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  if (in.gcount() == 8 && std::memcmp(magic, "\x89PNG\r\n\x1a\n", 8) == 0) {
    unsigned char ihdr[16];  // chunk length, "IHDR", width and height, big-endian
    if (!in.read(reinterpret_cast<char*>(ihdr), sizeof ihdr) || std::memcmp(ihdr + 4, "IHDR", 4) != 0) return {};
    auto be32 = [&](int at) {
      return std::uint64_t{ihdr[at]} << 24 | std::uint64_t{ihdr[at + 1]} << 16 | std::uint64_t{ihdr[at + 2]} << 8 |
             ihdr[at + 3];
    };
    return ImageHeader{be32(8), be32(12), 0};
  }
  if (in.gcount() < 2 || magic[0] != 'P' || magic[1] < '1' || magic[1] > '6') return {};
  const char kind = magic[1];
  in.clear();
  in.seekg(2);
  // Whitespace-separated decimal fields, '#' comments to the end of a line.
  auto next_number = [&]() -> std::optional<std::uint64_t> {
    for (int c; (c = in.peek()) != EOF;) {
      if (c == '#') in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
      else if (std::isspace(c)) in.get();
      else break;
    }
    std::string digits;
    while (std::isdigit(in.peek()) && digits.size() < 64) digits.push_back(static_cast<char>(in.get()));
    if (digits.empty()) return {};
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    return ec == std::errc{} ? v : std::numeric_limits<std::uint64_t>::max();  // beyond 64 bits: as large as can be
  };
  const auto w = next_number(), h = next_number();
  if (!w || !h) return {};
  ImageHeader header{*w, *h, 0};
  if (*w == 0 || *h == 0 || *w > kMaxImagePixels / *h) return header;  // refused by size, before any product
  if (kind == '4') header.data_bytes = (*w + 7) / 8 * *h;
  if (kind == '5' || kind == '6')
    if (const auto maxval = next_number())
      header.data_bytes = *w * *h * (kind == '6' ? 3 : 1) * (*maxval > 255 ? 2 : 1);
  return header;
}

std::string pixels_text(std::uint64_t w, std::uint64_t h) { return std::to_string(w) + " x " + std::to_string(h); }

/// The map's image, refused with its file and size where it is too large,
/// shorter than its header says, or not decodable as an 8-bit image.
cv::Mat read_image(const std::string& yaml_path, const std::string& image) {
  std::error_code ec;
  const auto file_bytes = static_cast<std::uint64_t>(fs::file_size(image, ec));
  const std::string bytes_text = std::to_string(file_bytes) + " bytes";
  const auto header = read_image_header(image);
  if (header) {
    const std::string size = pixels_text(header->width, header->height) + " pixels, " + bytes_text;
    if (header->width == 0 || header->height == 0)
      fail(yaml_path, "image '" + image + "' (" + size + ") has no pixels");
    if (header->width > kMaxImagePixels / header->height)
      fail(yaml_path, "image '" + image + "' (" + size + ") has more than the " + std::to_string(kMaxImagePixels) +
                          " pixels the loader reads (10000 x 10000)");
    if (header->data_bytes > file_bytes)
      fail(yaml_path, "image '" + image + "' (" + size + ") is truncated: its header promises " +
                          std::to_string(header->data_bytes) + " bytes of pixels");
  }
  const std::string size = header ? pixels_text(header->width, header->height) + " pixels, " + bytes_text : bytes_text;
  cv::Mat img;
  try {
    img = cv::imread(image, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(yaml_path, "image '" + image + "' (" + size + ") cannot be decoded: " + e.err);
  }
  if (img.empty() || img.depth() != CV_8U)
    fail(yaml_path, "image '" + image + "' (" + size + ") is not a readable 8-bit PGM or PNG");
  return img;
}

}  // namespace

std::string scene_name_of_map(const std::string& yaml_path) {
  const fs::path p = fs::absolute(yaml_path).lexically_normal();
  const std::string stem = p.stem().string();
  const std::string folder = p.parent_path().filename().string();
  return stem == "map" && !folder.empty() ? folder : stem;
}

std::vector<Box> boxes_from_solid_cells(const GridMap<std::uint8_t>& solid, double height) {
  const auto& g = solid.geometry();
  std::vector<Box> boxes;
  std::map<std::pair<int, int>, int> open;  // run [x0, x1) -> first row, for runs still growing
  auto close = [&](int x0, int x1, int y0, int y1) {
    boxes.push_back({g.origin.x + x0 * g.resolution, g.origin.y + y0 * g.resolution, 0.0,
                     g.origin.x + x1 * g.resolution, g.origin.y + y1 * g.resolution, height});
  };
  for (int y = 0; y <= g.height; ++y) {
    std::map<std::pair<int, int>, int> next;
    if (y < g.height) {
      for (int x = 0; x < g.width;) {
        if (!solid(x, y)) { ++x; continue; }
        int x1 = x;
        while (x1 < g.width && solid(x1, y)) ++x1;
        const auto key = std::make_pair(x, x1);
        auto it = open.find(key);
        next[key] = it != open.end() ? it->second : y;
        if (it != open.end()) open.erase(it);
        x = x1;
      }
    }
    for (const auto& [run, y0] : open) close(run.first, run.second, y0, y);
    open = std::move(next);
  }
  return boxes;
}

MapLoadOptions map_load_options(const MapConfig& map) {
  MapLoadOptions options;
  options.size_cells = map.size_cells;
  options.crop = map.crop;
  return options;
}

Scene load_ros_map(const std::string& yaml_path, const RobotConfig& robot, const MappingConfig& mapping,
                   const MapLoadOptions& options) {
  if (!fs::is_regular_file(yaml_path)) fail(yaml_path, "no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    fail(yaml_path, "invalid YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) fail(yaml_path, "expected a mapping with image, resolution and origin");

  const YAML::Node image_node = root["image"];
  if (!image_node.IsDefined() || !image_node.IsScalar() || image_node.Scalar().empty())
    fail(yaml_path, "missing field 'image'");
  fs::path image_path = image_node.Scalar();
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;

  const double res = number_field(root, yaml_path, "resolution", std::nullopt);
  if (!(res > 0)) fail(yaml_path, "field 'resolution' must be > 0, got " + format_number(res));
  const YAML::Node origin = root["origin"];
  if (!origin.IsDefined()) fail(yaml_path, "missing field 'origin'");
  std::vector<double> o;
  if (!origin.IsSequence() || origin.size() < 2 || !YAML::convert<std::vector<double>>::decode(origin, o) ||
      !std::all_of(o.begin(), o.end(), [](double v) { return std::isfinite(v); }))
    fail(yaml_path, "field 'origin' must be [x, y, yaw] in numbers");
  if (o.size() > 2 && std::abs(o[2]) > 1e-9)
    fail(yaml_path, "field 'origin' has yaw " + format_number(o[2]) + ": rotated maps are not supported");
  const double negate_value = number_field(root, yaml_path, "negate", 0.0);
  if (negate_value != 0.0 && negate_value != 1.0)
    fail(yaml_path, "field 'negate' must be 0 or 1, got " + format_number(negate_value));
  const bool negate = negate_value == 1.0;
  const double occ_th = number_field(root, yaml_path, "occupied_thresh", 0.65);
  const double free_th = number_field(root, yaml_path, "free_thresh", 0.196);
  if (occ_th < 0 || occ_th > 1 || free_th < 0 || free_th > 1 || free_th >= occ_th)
    fail(yaml_path, "thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1, got free_thresh " +
                        format_number(free_th) + ", occupied_thresh " + format_number(occ_th));
  std::string mode = "trinary";
  if (root["mode"].IsDefined()) mode = root["mode"].Scalar();
  if (mode != "trinary" && mode != "scale" && mode != "raw")
    fail(yaml_path, "field 'mode' must be trinary, scale or raw, got '" + mode + "'");

  if (!fs::is_regular_file(image_path)) fail(yaml_path, "image '" + image_path.string() + "' does not exist");
  const cv::Mat img = read_image(yaml_path, image_path.string());

  // Classify every pixel as map_server does.
  const int iw = img.cols, ih = img.rows, ch = img.channels();
  std::vector<PixelClass> cls(static_cast<std::size_t>(iw) * ih);
  for (int r = 0; r < ih; ++r) {
    const std::uint8_t* row = img.ptr<std::uint8_t>(r);
    for (int c = 0; c < iw; ++c) {
      const std::uint8_t* px = row + c * ch;
      double value = px[0];
      if (ch >= 3) value = (px[0] + px[1] + px[2]) / 3.0;
      PixelClass k;
      if (mode == "raw") {
        k = value <= 100 ? (value / 100.0 > occ_th ? PixelClass::kOccupied
                                                   : value / 100.0 < free_th ? PixelClass::kFree : PixelClass::kUnknown)
                         : PixelClass::kUnknown;
      } else {
        const double p = negate ? value / 255.0 : (255.0 - value) / 255.0;
        k = p > occ_th ? PixelClass::kOccupied : p < free_th ? PixelClass::kFree : PixelClass::kUnknown;
        if (mode == "scale" && ch == 4 && px[3] == 0) k = PixelClass::kUnknown;
      }
      cls[static_cast<std::size_t>(r) * iw + c] = k;
    }
  }

  // The known part of the image, in pixels (rows counted from the top).
  int c0 = iw, c1 = -1, r0 = ih, r1 = -1;
  for (int r = 0; r < ih; ++r)
    for (int c = 0; c < iw; ++c)
      if (cls[static_cast<std::size_t>(r) * iw + c] == PixelClass::kFree)
        c0 = std::min(c0, c), c1 = std::max(c1, c), r0 = std::min(r0, r), r1 = std::max(r1, r);
  if (c1 < 0) fail(yaml_path, "image '" + image_path.string() + "' has no free pixel");

  const double cell = options.cell_size_m;
  constexpr int kMargin = 5;
  // The largest map this load may make: map.size_cells, else the paper's
  // when cropping (what --crop has always meant), else the largest there is.
  const int side = options.size_cells > 0 ? options.size_cells : options.crop ? kPaperMapCells : kMaxMapCells;
  // World extent of the free space, padded by one cell on each side for its walls.
  double wx0 = o[0] + c0 * res - cell, wx1 = o[0] + (c1 + 1) * res + cell;
  double wy0 = o[1] + (ih - 1 - r1) * res - cell, wy1 = o[1] + (ih - r0) * res + cell;
  const double max_m = (side - 2 * kMargin) * cell;
  if (wx1 - wx0 > max_m || wy1 - wy0 > max_m) {
    if (!options.crop)
      fail(yaml_path, "free space spans " + format_number(std::round((wx1 - wx0) * 10) / 10) + " x " +
                          format_number(std::round((wy1 - wy0) * 10) / 10) + " m, more than the " +
                          format_number(max_m) + " m " +
                          (options.size_cells > 0
                               ? "a map of map.size_cells = " + std::to_string(side) +
                                     " holds; set map.size_cells to 0 to fit it, or keep its centre (--crop)"
                               : "the largest map (" + std::to_string(side) +
                                     " cells a side) holds; keep its centre with --crop (48 m, or map.size_cells)"));
    const double cx = 0.5 * (wx0 + wx1), cy = 0.5 * (wy0 + wy1);
    wx0 = std::max(wx0, cx - max_m / 2), wx1 = std::min(wx1, cx + max_m / 2);
    wy0 = std::max(wy0, cy - max_m / 2), wy1 = std::min(wy1, cy + max_m / 2);
  }

  // Cells aligned with the image's origin, so that pixel and cell borders coincide.
  // Rounding out to whole cells may add one beyond the map's side: drop it
  // (it is the padding's, not the free space's).
  const int gx0 = static_cast<int>(std::floor((wx0 - o[0]) / cell));
  const int gx1 = std::min(static_cast<int>(std::ceil((wx1 - o[0]) / cell)), gx0 + side - 2 * kMargin);
  const int gy0 = static_cast<int>(std::floor((wy0 - o[1]) / cell));
  const int gy1 = std::min(static_cast<int>(std::ceil((wy1 - o[1]) / cell)), gy0 + side - 2 * kMargin);
  Scene scene;
  scene.name = scene_name_of_map(yaml_path);
  scene.grid = GridGeometry{gx1 - gx0 + 2 * kMargin, gy1 - gy0 + 2 * kMargin, cell,
                            {o[0] + (gx0 - kMargin) * cell, o[1] + (gy0 - kMargin) * cell}};

  // Pass 1: a cell is solid when more than half of its area is occupied or
  // unknown (area sampled on a regular sub-grid), which keeps free area unbiased.
  const auto& g = scene.grid;
  auto pixel_blocked = [&](int c, int r) {
    return c < 0 || r < 0 || c >= iw || r >= ih || cls[static_cast<std::size_t>(r) * iw + c] != PixelClass::kFree;
  };
  auto pixel_col = [&](double wx) { return static_cast<int>(std::floor((wx - o[0]) / res)); };
  auto pixel_row = [&](double wy) { return ih - 1 - static_cast<int>(std::floor((wy - o[1]) / res)); };
  const int samples = std::max(2, static_cast<int>(std::ceil(2.0 * cell / res)));
  GridMap<std::uint8_t> solid(g, 1);
  for (int y = kMargin; y < g.height - kMargin; ++y)
    for (int x = kMargin; x < g.width - kMargin; ++x) {
      int blocked = 0;
      for (int sy = 0; sy < samples; ++sy)
        for (int sx = 0; sx < samples; ++sx)
          blocked += pixel_blocked(pixel_col(g.origin.x + (x + (sx + 0.5) / samples) * cell),
                                   pixel_row(g.origin.y + (y + (sy + 0.5) / samples) * cell));
      solid(x, y) = 2 * blocked > samples * samples;
    }
  // Pass 2: pass 1 drops walls thinner than half a cell. A blocked pixel none
  // of whose blocked neighbours lies in a solid cell is such a wall: make its
  // cell solid. In scan order, so that of two cells sharing a thin wall only
  // the first is made solid.
  auto cell_of = [&](int c, int r) {
    return g.world_to_cell({o[0] + (c + 0.5) * res, o[1] + (ih - 1 - r + 0.5) * res});
  };
  for (int y = kMargin; y < g.height - kMargin; ++y)
    for (int x = kMargin; x < g.width - kMargin; ++x) {
      if (solid(x, y)) continue;
      const Point2 lo = g.cell_center({x, y}) - 0.5 * Point2{cell, cell};
      const int c0 = pixel_col(lo.x + 1e-9), c1 = pixel_col(lo.x + cell - 1e-9);
      const int r0 = pixel_row(lo.y + cell - 1e-9), r1 = pixel_row(lo.y + 1e-9);
      bool thin_wall = false;
      for (int r = r0; r <= r1 && !thin_wall; ++r)
        for (int c = c0; c <= c1 && !thin_wall; ++c) {
          if (!pixel_blocked(c, r) || !(cell_of(c, r) == Cell{x, y})) continue;
          bool covered = false;
          for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
            const Cell n = cell_of(c + dc, r + dr);
            covered |= pixel_blocked(c + dc, r + dr) && !(n == Cell{x, y}) && (!g.contains(n) || solid[n]);
          }
          thin_wall = !covered;
        }
      if (thin_wall) solid(x, y) = 1;
    }
  scene.boxes = boxes_from_solid_cells(solid, options.wall_height_m);
  compute_ground_truth(scene, robot, mapping);
  return scene;
}

}  // namespace comap::sim
