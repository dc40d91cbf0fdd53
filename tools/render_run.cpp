// render_run: one picture of a rig run — the map, the true blockages, each route the
// planner planned (from its trace), the trajectory the robot really drove (from the
// simulator's truth log), the failure points, the planner's S(?, y, dir) estimates and
// the history map's findings. Reads the files the demo writes; writes a PNG and, with
// --video, the run as an animation (MPEG-4 through OpenCV's videoio: the picture's map,
// plans and findings under the truth trajectory as it grows, the robot at each moment).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "route/route_cli.hpp"
#include "route/route_map.hpp"
#include "util/exit_status.hpp"
#include "util/fleet_colours.hpp"
#include "util/png_file.hpp"

namespace {

using rig::route::Cell;
using rig::route::State;

constexpr int kPxPerCell = 36;
constexpr int kMargin = 24;
constexpr int kLegendH = 120;

const char* const kDescription =
    "usage: render_run --map FILE --out PNG [--trace JSON] [--truth FILE] [--block X,Y]...\n"
    "  The picture of a run: the map, the planned routes, the driven trajectory, failures,\n"
    "  estimates and history findings.\n";
constexpr int kBadUsage = rig::code(rig::ExitStatus::BadInput);

cv::Point centre(double x_cells, double y_cells) {
  return {kMargin + static_cast<int>(std::lround((x_cells + 0.5) * kPxPerCell)),
          kMargin + static_cast<int>(std::lround((y_cells + 0.5) * kPxPerCell))};
}

State state_of(const nlohmann::json& j) {
  State s{j.at("x").get<int>(), j.at("y").get<int>(), rig::route::Dir::N};
  s.dir = *rig::route::dir_from_letter(j.at("dir").get<std::string>().at(0));
  return s;
}

struct TruthPoint {
  double t_s, x_cells, y_cells;
};
struct TruthEvent {
  TruthPoint at;
  std::string kind, action;
  bool ok;
};

bool read_truth(const std::string& path, std::vector<TruthPoint>& track,
                std::vector<TruthEvent>& events, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open truth log";
    return false;
  }
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double t, x, y, th;
    std::string kind;
    if (!(ls >> t >> x >> y >> th >> kind)) {
      error = path + ":" + std::to_string(n) + ": expected 't x_m y_m theta_rad event'";
      return false;
    }
    // World frame: cell (cx, cy) centre at (0.5 cx, -0.5 cy) [m].
    TruthPoint p{t, x / rig::route::kCellPitch_m, -y / rig::route::kCellPitch_m};
    if (kind == "tick") {
      track.push_back(p);
    } else {
      TruthEvent e{p, kind, "", true};
      unsigned id;
      std::string ok;
      ls >> id >> e.action >> ok;
      e.ok = ok != "failed";
      events.push_back(e);
    }
  }
  return true;
}

// The truth up to sim time t_s: the trajectory, the failure points, and (when `robot`)
// the robot at t_s with its time.
void draw_truth(cv::Mat& img, const std::vector<TruthPoint>& track, const std::vector<TruthEvent>& events,
                double t_s, bool robot, const cv::Scalar& kTruth = cv::Scalar(40, 40, 40)) {
  const cv::Scalar kFail(30, 30, 220), kRobot(0, 110, 230);
  std::size_t i = 1;
  for (; i < track.size() && track[i].t_s <= t_s; ++i)
    cv::line(img, centre(track[i - 1].x_cells, track[i - 1].y_cells), centre(track[i].x_cells, track[i].y_cells),
             kTruth, 2, cv::LINE_AA);
  for (const auto& e : events)
    if (e.kind == "end" && !e.ok && e.at.t_s <= t_s) cv::circle(img, centre(e.at.x_cells, e.at.y_cells), 8, kFail, 3);
  if (!robot || track.empty()) return;
  const TruthPoint& at = track[i - 1];
  cv::circle(img, centre(at.x_cells, at.y_cells), 11, kRobot, cv::FILLED, cv::LINE_AA);
  char label[32];
  std::snprintf(label, sizeof label, "t = %.1f s", at.t_s);
  cv::putText(img, label, {img.cols - 130, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0});
}

// A fleet robot's name, from its truth log's "# robot NAME" header ("" if none).
std::string truth_robot_name(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#')
    if (line.rfind("# robot ", 0) == 0) return line.substr(8);
  return "";
}

// `frames` frames evenly over the truth's time span, `fps` a second; false + error when
// OpenCV cannot write the file.
bool write_video(const std::string& path, const cv::Mat& background, const std::vector<TruthPoint>& track,
                 const std::vector<TruthEvent>& events, int frames, double fps, std::string& error) {
  cv::VideoWriter video(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, background.size());
  if (!video.isOpened()) {
    error = path + ": OpenCV cannot write an MPEG-4 video here";
    return false;
  }
  const double t0 = track.empty() ? 0 : track.front().t_s, t1 = track.empty() ? 0 : track.back().t_s;
  for (int k = 0; k < frames; ++k) {
    cv::Mat frame = background.clone();
    draw_truth(frame, track, events, t0 + (t1 - t0) * k / std::max(1, frames - 1), true);
    video.write(frame);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_path, trace_path, truth_path, out_path, title, video_path;
  std::vector<std::string> robot_truths;
  int video_frames = 60;
  std::vector<Cell> blocks;
  CLI::App app{"", "render_run"};
  rig::cli::configure(app, kDescription,
                      rig::exit_status_footer({{rig::ExitStatus::Ok, "written"}, {rig::ExitStatus::BadInput, "bad input"}}));
  app.add_option("--map", map_path, "the route map of the run")->type_name("FILE")->required();
  app.add_option("--trace", trace_path, "the planner's trace (planning_host plan|serve --trace-json)")
      ->type_name("JSON");
  app.add_option("--truth", truth_path, "the simulator's truth log (robot --truth-log)")->type_name("FILE");
  app.add_option("--robot-truth", robot_truths,
                 "a fleet robot's truth log (robot --robot ... --truth-log: truth.NAME.log), drawn in a\n"
                 "colour of its own and named (repeatable)")
      ->type_name("FILE");
  rig::cli::add_repeated(app, "--block", blocks, rig::route::cell_form(),
                         "a cell that was really blocked (drawn as the truth; repeatable)");
  app.add_option("--title", title, "a line of text on top")->type_name("TEXT");
  app.add_option("--out", out_path, "the picture to write")->type_name("PNG")->required();
  app.add_option("--video", video_path, "also the run as an animation (MPEG-4, 10 frames/s; needs --truth)")
      ->type_name("MP4");
  rig::cli::add_converted(app, "--video-frames", video_frames,
                          rig::cli::number_form<int>("N", "2..2000", [](int n) { return n >= 2 && n <= 2000; }),
                          "frames of the animation (default 60)");
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  auto loaded = rig::route::RouteMap::load(map_path);
  if (auto* e = std::get_if<rig::route::MapError>(&loaded)) {
    std::cerr << "render_run: " << e->to_string() << "\n";
    return kBadUsage;
  }
  const auto& map = std::get<rig::route::RouteMap>(loaded);

  const int w = map.width() * kPxPerCell + 2 * kMargin;
  const int h = map.height() * kPxPerCell + 2 * kMargin + kLegendH + 16 * static_cast<int>(robot_truths.size());
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(245, 245, 240));
  const cv::Scalar kRoute(170, 170, 170), kTruth(40, 40, 40), kFail(30, 30, 220),  // kTruth, kFail: draw_truth's
      kEstimate(0, 140, 255), kHistory(140, 0, 140), kDp(110, 110, 110);
  const cv::Scalar kPlans[] = {{200, 120, 30}, {60, 170, 60}, {200, 60, 200}, {30, 170, 200}};

  // The routes, and the decision points as small squares.
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x) {
      if (!map.is_route({x, y})) continue;
      for (auto d : {rig::route::Dir::E, rig::route::Dir::S})
        if (map.is_route(rig::route::step({x, y}, d)))
          cv::line(img, centre(x, y), centre(x + rig::route::dx(d), y + rig::route::dy(d)), kRoute, 6);
      if (map.is_decision_point({x, y}))
        cv::rectangle(img, centre(x, y) - cv::Point(4, 4), centre(x, y) + cv::Point(4, 4), kDp, cv::FILLED);
    }
  for (int x = 0; x < map.width(); x += 3)
    cv::putText(img, std::to_string(x), {centre(x, 0).x - 6, 14}, cv::FONT_HERSHEY_PLAIN, 0.8, kDp);
  for (int y = 0; y < map.height(); y += 3)
    cv::putText(img, std::to_string(y), {2, centre(0, y).y + 4}, cv::FONT_HERSHEY_PLAIN, 0.8, kDp);
  for (const Cell& c : blocks) {
    const cv::Point p = centre(c.x, c.y);
    cv::rectangle(img, p - cv::Point(12, 12), p + cv::Point(12, 12), kTruth, 2);
  }

  int plans = 0, failures = 0, findings = 0;
  std::string estimate_text;
  if (!trace_path.empty()) {
    std::ifstream in(trace_path);
    nlohmann::json trace;
    try {
      in >> trace;
    } catch (const std::exception& e) {
      std::cerr << "render_run: " << trace_path << ": not a JSON trace: " << e.what() << "\n";
      return kBadUsage;
    }
    // A planned route is the chain of transfers between two re-plans.
    std::vector<std::vector<State>> routes(1);
    for (const auto& ev : trace) {
      const std::string type = ev.value("type", "");
      if (type == "replan" && !routes.back().empty()) routes.emplace_back();
      if (type == "transfer") {
        if (routes.back().empty()) routes.back().push_back(state_of(ev.at("state")));
        routes.back().push_back(state_of(ev.at("target")));
      }
      if (type == "estimate") {
        const auto& est = ev.at("estimate");
        const State from = state_of(est.at("from"));
        const int lo = est.at("along").at(0).get<int>(), hi = est.at("along").at(1).get<int>();
        const cv::Point a = centre(from.x + rig::route::dx(from.dir) * lo, from.y + rig::route::dy(from.dir) * lo);
        const cv::Point b = centre(from.x + rig::route::dx(from.dir) * hi, from.y + rig::route::dy(from.dir) * hi);
        cv::line(img, a, b, kEstimate, 14);
        estimate_text = est.value("text", "");
      }
      if (type == "history") {
        const auto& cell = ev.at("finding").at("cell");
        const cv::Point p = centre(cell.at(0).get<int>(), cell.at(1).get<int>());
        cv::line(img, p - cv::Point(9, 9), p + cv::Point(9, 9), kHistory, 3);
        cv::line(img, p - cv::Point(9, -9), p + cv::Point(9, -9), kHistory, 3);
        ++findings;
      }
    }
    for (const auto& r : routes) {
      if (r.size() < 2) continue;
      const cv::Scalar colour = kPlans[plans % 4];
      const cv::Point off(4 + 4 * plans, 4 + 4 * plans);  // so overlapping plans stay visible
      for (std::size_t i = 1; i < r.size(); ++i)
        if (r[i - 1].cell() != r[i].cell())
          cv::arrowedLine(img, centre(r[i - 1].x, r[i - 1].y) + off, centre(r[i].x, r[i].y) + off,
                          colour, 2, cv::LINE_AA, 0, 0.04);
      ++plans;
    }
  }

  std::vector<TruthPoint> track;
  std::vector<TruthEvent> events;
  if (!truth_path.empty()) {
    std::string error;
    if (!read_truth(truth_path, track, events, error)) {
      std::cerr << "render_run: " << error << "\n";
      return kBadUsage;
    }
    for (const auto& e : events) failures += e.kind == "end" && !e.ok;
  }
  if (!video_path.empty() && truth_path.empty()) {
    std::cerr << "render_run: --video needs --truth (the animation follows the robot's true pose)\n";
    return kBadUsage;
  }
  int ly = map.height() * kPxPerCell + 2 * kMargin + 4;
  auto legend = [&](const cv::Scalar& c, const std::string& text) {
    cv::rectangle(img, {kMargin, ly}, {kMargin + 18, ly + 10}, c, cv::FILLED);
    cv::putText(img, text, {kMargin + 26, ly + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {20, 20, 20});
    ly += 16;
  };
  if (!title.empty()) {
    cv::putText(img, title, {kMargin, ly + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
    ly += 20;
  }
  legend(kPlans[0], "planned routes (one colour per plan, " + std::to_string(plans) + " plans)");
  legend(kTruth, "driven trajectory (simulator truth); squares: really blocked cells");
  legend(kFail, "failure points (" + std::to_string(failures) + ")");
  legend(kEstimate, "estimate S(?,y,dir): " + estimate_text);
  legend(kHistory, "history map findings (" + std::to_string(findings) + ")");
  std::string error;
  if (!video_path.empty()) {
    if (!write_video(video_path, img, track, events, video_frames, 10.0, error)) {
      std::cerr << "render_run: " << error << "\n";
      return kBadUsage;
    }
    std::cout << video_path << "\n";
  }
  draw_truth(img, track, events, track.empty() ? 0 : track.back().t_s, false);
  // The fleet's robots, each in its own colour, named at its last pose.
  for (std::size_t r = 0; r < robot_truths.size(); ++r) {
    std::vector<TruthPoint> rt;
    std::vector<TruthEvent> re;
    if (!read_truth(robot_truths[r], rt, re, error)) {
      std::cerr << "render_run: " << error << "\n";
      return kBadUsage;
    }
    const rig::util::Rgb c = rig::util::fleet_colour(r);  // (the console's too)
    const cv::Scalar colour{double(c.b), double(c.g), double(c.r)};  // OpenCV's BGR
    draw_truth(img, rt, re, rt.empty() ? 0 : rt.back().t_s, false, colour);
    std::string name = truth_robot_name(robot_truths[r]);
    if (name.empty()) name = "robot " + std::to_string(r + 1);
    int fails = 0;
    for (const auto& e : re) fails += e.kind == "end" && !e.ok;
    if (!rt.empty())
      cv::putText(img, name, centre(rt.back().x_cells, rt.back().y_cells) + cv::Point(8, -8), cv::FONT_HERSHEY_SIMPLEX,
                  0.5, colour, 2);
    legend(colour, "robot " + name + ": driven trajectory (truth), " + std::to_string(fails) + " failures");
  }
  if (!rig::util::write_png(out_path, std::span<const std::uint8_t>(img.data, img.total() * img.elemSize()),
                            img.cols, img.rows, rig::util::PngColour::Bgr, &error)) {
    std::cerr << "render_run: " << error << "\n";
    return kBadUsage;
  }
  std::cout << out_path << "\n";
  return rig::code(rig::ExitStatus::Ok);
}
