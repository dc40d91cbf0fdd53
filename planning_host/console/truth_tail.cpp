#include "planning_host/console/truth_tail.hpp"

#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <sstream>

namespace rig::planning {

namespace {
constexpr auto kPollPeriod = std::chrono::milliseconds(100);

std::optional<WorldEdit> parse_world_edit(std::istringstream& in, const std::string& kind) {
  WorldEdit e;
  if (kind == "obstacle") {
    e.kind = WorldEdit::Kind::Obstacle;
    if (!(in >> e.x_cells >> e.y_cells >> e.side_m) || !(e.side_m > 0)) return std::nullopt;
  } else if (kind == "vanish" || kind == "route") {
    e.kind = kind == "vanish" ? WorldEdit::Kind::Vanish : WorldEdit::Kind::Route;
    if (!(in >> e.x_cells >> e.y_cells)) return std::nullopt;
  } else {
    return std::nullopt;
  }
  return e;
}

// A "world ..." line (without its first word) into `world`.
void take_world_line(std::string_view rest, std::optional<WorldOffer>& world) {
  std::istringstream in{std::string(rest)};
  std::string first;
  if (!(in >> first)) return;
  std::uint64_t revision = 0;
  const auto [end, ec] = std::from_chars(first.data(), first.data() + first.size(), revision);
  if (ec == std::errc{} && end == first.data() + first.size()) {
    world = WorldOffer{revision, {}, 0};
    return;
  }
  if (!world) return;  // edits before the revision line belong to no offer
  auto e = parse_world_edit(in, first);
  if (e && world->edits.size() < kMaxWorldEdits) world->edits.push_back(*e);
  else ++world->dropped;
}
}  // namespace

std::string_view world_edit_kind_name(WorldEdit::Kind kind) {
  switch (kind) {
    case WorldEdit::Kind::Obstacle: return "obstacle";
    case WorldEdit::Kind::Vanish: return "vanish";
    case WorldEdit::Kind::Route: return "route";
  }
  return "?";
}

std::optional<TruthPose> parse_truth_line(std::string_view line) {
  if (line.empty() || line[0] == '#') return std::nullopt;
  std::istringstream in{std::string(line)};
  TruthPose p;
  std::string event;
  if (!(in >> p.t_s >> p.x_m >> p.y_m >> p.theta_rad >> event)) return std::nullopt;
  return p;
}

TruthOffer parse_truth_text(std::string_view text) {
  TruthOffer offer;
  bool first = true;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    if (first) offer.pose = parse_truth_line(line);
    else if (line.substr(0, 6) == "world ") take_world_line(line.substr(6), offer.world);
    first = false;
  }
  return offer;
}

TruthOffer read_truth_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return {};
  std::string text(kMaxTruthFileBytes, '\0');
  text.resize(std::fread(text.data(), 1, text.size(), f));
  std::fclose(f);
  return parse_truth_text(text);
}

TruthTail::TruthTail(std::string path) : path_(std::move(path)) {
  thread_ = std::jthread([this](std::stop_token stop) {
    std::mutex m;
    std::condition_variable_any cv;
    while (!stop.stop_requested()) {
      TruthOffer offer = read_truth_file(path_);
      {
        std::lock_guard lock(mutex_);
        if (offer.pose) latest_.pose = offer.pose;
        if (offer.world) latest_.world = std::move(offer.world);
      }
      std::unique_lock lock(m);
      cv.wait_for(lock, stop, kPollPeriod, [] { return false; });
    }
  });
}

TruthTail::~TruthTail() = default;  // the jthread asks its loop to stop and joins

TruthOffer TruthTail::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

}  // namespace rig::planning
