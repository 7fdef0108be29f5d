#include "comap/mapping/state_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "comap/core/map_codec.hpp"

namespace comap::mapping {

namespace {
constexpr const char* kMagic = "comap-mapping-state";
constexpr int kFormat = 1;
}  // namespace

Result<void> save_state(const std::string& path, const MapperState& state) {
  const MapSnapshot snap = encode_snapshot(state.static_map);
  const GridGeometry& g = snap.geometry;
  std::ostringstream head;
  head.precision(17);
  head << kMagic << ' ' << kFormat << ' ' << state.episode << ' ' << state.step << ' ' << state.version << ' '
       << g.width << ' ' << g.height << ' ' << g.resolution << ' ' << g.origin.x << ' ' << g.origin.y << ' '
       << state.robots.size() << ' ' << snap.bytes.size() << '\n';
  for (const auto& [id, p] : state.robots)
    head << id.str().size() << ' ' << id.str() << ' ' << p.x << ' ' << p.y << ' ' << p.theta << '\n';
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << head.str();
    f.write(reinterpret_cast<const char*>(snap.bytes.data()), static_cast<std::streamsize>(snap.bytes.size()));
    if (!f.flush()) return make_error(ErrorCode::kIoError, "cannot write the mapping state '" + tmp + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return make_error(ErrorCode::kIoError, "cannot move '" + tmp + "' to '" + path + "': " + ec.message());
  return {};
}

Result<MapperState> load_state(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return make_error(ErrorCode::kNotFound, "no mapping state '" + path + "'");
  auto bad = [&](const std::string& what) {
    return make_error(ErrorCode::kParseError, "mapping state '" + path + "': " + what);
  };
  std::string line;
  if (!std::getline(f, line)) return bad("empty");
  std::istringstream head(line);
  std::string magic;
  int format = 0;
  MapperState s;
  GridGeometry g;
  std::size_t robots = 0, bytes = 0;
  if (!(head >> magic >> format) || magic != kMagic) return bad("not a comap mapping state");
  if (format != kFormat) return bad("format " + std::to_string(format) + ", this build reads " + std::to_string(kFormat));
  if (!(head >> s.episode >> s.step >> s.version >> g.width >> g.height >> g.resolution >> g.origin.x >> g.origin.y >>
        robots >> bytes))
    return bad("a malformed first line");
  if (g.width <= 0 || g.height <= 0 || g.width > 100000 || g.height > 100000 || !(g.resolution > 0) ||
      !std::isfinite(g.resolution) || !std::isfinite(g.origin.x) || !std::isfinite(g.origin.y))
    return bad("a bad map geometry");
  if (robots > 100000 || bytes > static_cast<std::size_t>(g.width) * g.height + 64)
    return bad("implausible robot or byte counts");
  for (std::size_t i = 0; i < robots; ++i) {
    if (!std::getline(f, line)) return bad("robot " + std::to_string(i) + " missing");
    std::istringstream r(line);
    std::size_t n = 0;
    if (!(r >> n) || n == 0 || n > 256 || r.get() != ' ') return bad("robot " + std::to_string(i) + ": a bad id length");
    std::string id(n, '\0');
    double x = 0, y = 0, theta = 0;
    if (!r.read(id.data(), static_cast<std::streamsize>(n)) || !(r >> x >> y >> theta))
      return bad("robot " + std::to_string(i) + ": a malformed line");
    Pose2 p;  // as saved, not wrapped again
    p.x = x, p.y = y, p.theta = theta;
    if (!p.is_finite()) return bad("robot '" + id + "' has a non-finite pose");
    s.robots[RobotId(id)] = p;
  }
  MapSnapshot snap;
  snap.geometry = g;
  snap.step = s.step;
  snap.version = s.version;
  snap.bytes.resize(bytes);
  if (!f.read(reinterpret_cast<char*>(snap.bytes.data()), static_cast<std::streamsize>(bytes)))
    return bad("the map is cut short (" + std::to_string(f.gcount()) + " of " + std::to_string(bytes) + " bytes)");
  if (f.peek() != std::char_traits<char>::eof()) return bad("bytes after the map");
  auto map = decode_snapshot(snap);
  if (!map) return bad(map.error().message);
  s.static_map = std::move(*map);
  return s;
}

}  // namespace comap::mapping
