#include "firmware_sim/world.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace rig::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

camera::FloorExtent extent_for(const route::RouteMap& m, const WorldLook& look) {
  const double pitch = route::kCellPitch_m;
  const double w = (m.width() - 1) * pitch + 2 * look.margin_m;
  const double h = (m.height() - 1) * pitch + 2 * look.margin_m;
  const double ppm = std::min(look.px_per_m, std::sqrt(kMaxFloorPixels / (w * h)));
  return {-look.margin_m, look.margin_m, w, h, ppm};
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_int(std::string_view s, int& out) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

bool parse_double(std::string_view s, double& out) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}

CommandResult fail(std::string message) { return {false, std::move(message)}; }

}  // namespace

double world_x(double x_cells) { return x_cells * route::kCellPitch_m; }
double world_y(double y_cells) { return -y_cells * route::kCellPitch_m; }
camera::Pose2 world_pose(route::State s) { return {world_x(s.x), world_y(s.y), route::heading_rad(s.dir)}; }

World::World(route::RouteMap map, WorldLook look)
    : model_(map), truth_(std::move(map)), look_(look),
      floor_(extent_for(model_, look), look.floor_grey) {}

bool World::has_obstacle_in(route::Cell c) const {
  for (const Obstacle& o : obstacles_)
    if (std::lround(o.x_cells) == c.x && std::lround(o.y_cells) == c.y) return true;
  return false;
}

CommandResult World::apply(std::string_view command) {
  if (auto hash = command.find_first_of("#;"); hash != std::string_view::npos)
    command = command.substr(0, hash);
  const auto w = words(command);
  if (w.empty()) return {};
  const std::string_view verb = w[0];
  const bool cell_verb = verb == "block" || verb == "unblock" || verb == "vanish" ||
                         verb == "restore" || verb == "route";
  if (cell_verb) {
    route::Cell c;
    if (w.size() != 3 || !parse_int(w[1], c.x) || !parse_int(w[2], c.y))
      return fail(std::string(verb) + ": expected two integer cell coordinates X Y");
    if (!model_.in_bounds(c))
      return fail(std::string(verb) + ": cell (" + std::to_string(c.x) + "," + std::to_string(c.y) +
                  ") outside the " + std::to_string(model_.width()) + "x" +
                  std::to_string(model_.height()) + " map");
    if (verb == "block") {
      obstacles_.push_back({static_cast<double>(c.x), static_cast<double>(c.y), look_.block_side_m});
    } else if (verb == "unblock") {
      std::erase_if(obstacles_, [&](const Obstacle& o) {
        return std::lround(o.x_cells) == c.x && std::lround(o.y_cells) == c.y;
      });
    } else if (verb == "vanish") {
      truth_.set_route(c, false);
    } else if (verb == "restore") {
      truth_.set_route(c, model_.is_route(c));
    } else {
      truth_.set_route(c, true);
    }
    ++revision_;
    return {};
  }
  if (verb == "obstacle") {
    Obstacle o;
    if (w.size() != 4 || !parse_double(w[1], o.x_cells) || !parse_double(w[2], o.y_cells) ||
        !parse_double(w[3], o.side_m) || o.side_m <= 0.0 || o.side_m > 10.0)
      return fail("obstacle: expected X Y SIDE (cells, cells, metres 0 < SIDE <= 10)");
    obstacles_.push_back(o);
    ++revision_;
    return {};
  }
  if (verb == "clear" && w.size() == 1) {
    truth_ = model_;
    obstacles_.clear();
    ++revision_;
    return {};
  }
  if (verb == "status" && w.size() == 1) return {true, status()};
  return fail("unknown command '" + std::string(verb) +
              "' (expected block, unblock, vanish, restore, route, obstacle, clear, status)");
}

CommandResult World::apply_overlay(std::string_view text, std::string_view name) {
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    ++line_no;
    CommandResult r = apply(text.substr(pos, eol - pos));
    if (!r.ok) return fail(std::string(name) + ":" + std::to_string(line_no) + ": " + r.message);
    pos = eol + 1;
  }
  return {};
}

CommandResult World::load_overlay(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot open truth overlay");
  std::ostringstream ss;
  ss << in.rdbuf();
  return apply_overlay(ss.str(), path);
}

std::string World::status() const {
  std::string out;
  for (int y = 0; y < model_.height(); ++y)
    for (int x = 0; x < model_.width(); ++x) {
      const bool m = model_.is_route({x, y}), t = truth_.is_route({x, y});
      if (m && !t) out += "vanish " + std::to_string(x) + " " + std::to_string(y) + "\n";
      if (!m && t) out += "route " + std::to_string(x) + " " + std::to_string(y) + "\n";
    }
  for (const Obstacle& o : obstacles_) {
    std::ostringstream s;
    s << "obstacle " << o.x_cells << " " << o.y_cells << " " << o.side_m << "\n";
    out += s.str();
  }
  return out;
}

const camera::Floor& World::floor() {
  if (painted_revision_ != revision_) repaint();
  return floor_;
}

void World::repaint() {
  floor_.fill(look_.floor_grey);
  for (int y = 0; y < truth_.height(); ++y)
    for (int x = 0; x < truth_.width(); ++x) {
      const route::Cell c{x, y};
      if (!truth_.is_route(c)) continue;
      const double cx = world_x(x), cy = world_y(y);
      floor_.paint_segment(cx, cy, cx, cy, look_.line_width_m, look_.line_grey);
      for (route::Dir d : {route::Dir::E, route::Dir::S}) {
        const route::Cell n = route::step(c, d);
        if (truth_.is_route(n))
          floor_.paint_segment(cx, cy, world_x(n.x), world_y(n.y), look_.line_width_m, look_.line_grey);
      }
    }
  for (const Obstacle& o : obstacles_)
    floor_.paint_square(world_x(o.x_cells), world_y(o.y_cells), o.side_m, look_.obstacle_grey);
  painted_revision_ = revision_;
  if (unbodied_) unbodied_->copy_from(floor_);
  paint_bodies();
}

void World::paint_bodies() {
  for (const Obstacle& b : bodies_)
    floor_.paint_square(world_x(b.x_cells), world_y(b.y_cells), b.side_m, look_.obstacle_grey);
}

void World::set_bodies(std::span<const Obstacle> bodies) {
  if (bodies_.empty() && bodies.empty()) return;
  if (!unbodied_) {
    unbodied_ = std::make_unique<camera::Floor>(floor_.extent(), look_.floor_grey);
    unbodied_->copy_from(floor());  // (floor() has no bodies yet)
  }
  const bool fresh = painted_revision_ == revision_;
  if (fresh)
    for (const Obstacle& b : bodies_)
      floor_.copy_square_from(*unbodied_, world_x(b.x_cells), world_y(b.y_cells), b.side_m);
  bodies_.assign(bodies.begin(), bodies.end());
  if (fresh) paint_bodies();  // (else the next floor() repaints everything)
}

}  // namespace rig::sim
