// render_learn: a picture of a learning run's experiments (issue 11) from the planner's
// journal (planning_host learn --journal; one line per primitive, "N applied|refused
// ACTION<TAB>FACTS"). One column per primitive, one row per fact that was ever true: a
// filled cell is true after that primitive. Above each column a bar says what the arm did:
// green performed, red refused by the true precondition, grey the first observation.
// The rows that change are the experiments' traces; the refusals are the failures the
// hypotheses were formed from.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/png_file.hpp"

namespace {

struct Step {
  bool applied = false, observe = false;
  std::string action;
  std::vector<std::string> facts;
};

std::vector<std::string> split_facts(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t i = text.find('('); i != std::string::npos; i = text.find('(', i + 1)) {
    const std::size_t close = text.find(')', i);
    if (close == std::string::npos) break;
    out.push_back(text.substr(i, close - i + 1));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string journal_path, out_path, title;
  CLI::App app{"", "render_learn"};
  rig::cli::configure(app,
                      "usage: render_learn --journal FILE --out PNG [--title TEXT]\n"
                      "  Draws the facts after every primitive of a learning run (planner journal).\n",
                      rig::exit_status_footer({{rig::ExitStatus::Ok, "written"}, {rig::ExitStatus::BadInput, "bad input"}}));
  app.add_option("--journal", journal_path, "the planner's journal")->type_name("FILE")->required();
  app.add_option("--out", out_path, "the PNG to write")->type_name("PNG")->required();
  app.add_option("--title", title, "a line at the top")->type_name("TEXT");
  if (const auto status = rig::cli::parse(app, argc, argv, 1)) return *status;
  std::ifstream in(journal_path);
  if (!in) {
    std::fprintf(stderr, "render_learn: cannot read %s\n", journal_path.c_str());
    return rig::code(rig::ExitStatus::BadInput);
  }
  std::vector<Step> steps;
  std::vector<std::string> rows;
  std::map<std::string, int> row_of;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::size_t sp1 = line.find(' '), sp2 = line.find(' ', sp1 + 1), tab = line.find('\t');
    if (sp1 == std::string::npos || sp2 == std::string::npos || tab == std::string::npos) {
      std::fprintf(stderr, "render_learn: %s:%d: expected \"N applied|refused ACTION<TAB>FACTS\"\n",
                   journal_path.c_str(), number);
      return rig::code(rig::ExitStatus::BadInput);
    }
    Step s;
    s.applied = line.compare(sp1 + 1, sp2 - sp1 - 1, "applied") == 0;
    s.action = line.substr(sp2 + 1, tab - sp2 - 1);
    s.observe = s.action == "observe";
    s.facts = split_facts(line.substr(tab + 1));
    for (const auto& f : s.facts)
      if (row_of.emplace(f, static_cast<int>(rows.size())).second) rows.push_back(f);
    steps.push_back(std::move(s));
  }
  if (steps.empty()) {
    std::fprintf(stderr, "render_learn: %s holds no primitive\n", journal_path.c_str());
    return rig::code(rig::ExitStatus::BadInput);
  }
  constexpr int kCell = 12, kLabel = 190, kTop = 48, kBar = 10;
  const int width = kLabel + kCell * static_cast<int>(steps.size()) + 10;
  const int height = kTop + kBar + 4 + kCell * static_cast<int>(rows.size()) + 24;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto text = [&](const std::string& t, int x, int y, double scale) {
    cv::putText(img, t, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
  };
  text(title.empty() ? journal_path : title, 6, 18, 0.5);
  int refused = 0;
  for (const auto& s : steps) refused += !s.applied && !s.observe;
  text(std::to_string(steps.size()) + " primitives, " + std::to_string(refused) +
           " refused (red); filled: the fact is true after the primitive", 6, 38, 0.4);
  for (std::size_t r = 0; r < rows.size(); ++r)
    text(rows[r], 4, kTop + kBar + 4 + kCell * static_cast<int>(r) + kCell - 2, 0.33);
  for (std::size_t c = 0; c < steps.size(); ++c) {
    const int x = kLabel + kCell * static_cast<int>(c);
    const auto& s = steps[c];
    const cv::Scalar bar = s.observe ? cv::Scalar(160, 160, 160) : s.applied ? cv::Scalar(60, 170, 60) : cv::Scalar(50, 50, 210);
    cv::rectangle(img, {x + 1, kTop}, {x + kCell - 2, kTop + kBar}, bar, cv::FILLED);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const int y = kTop + kBar + 4 + kCell * static_cast<int>(r);
      const bool on = std::find(s.facts.begin(), s.facts.end(), rows[r]) != s.facts.end();
      cv::rectangle(img, {x + 1, y + 1}, {x + kCell - 2, y + kCell - 2},
                    on ? cv::Scalar(150, 80, 30) : cv::Scalar(235, 235, 235), cv::FILLED);
    }
    if ((c + 1) % 10 == 0) text(std::to_string(c + 1), x, height - 8, 0.33);
  }
  std::string error;
  if (!rig::util::write_png(out_path, {img.data, img.total() * img.elemSize()}, img.cols, img.rows,
                            rig::util::PngColour::Bgr, &error)) {
    std::fprintf(stderr, "render_learn: %s\n", error.c_str());
    return rig::code(rig::ExitStatus::BadInput);
  }
  return rig::code(rig::ExitStatus::Ok);
}
