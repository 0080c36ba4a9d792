// report.png and sweep.png, drawn with OpenCV (deterministic: the same rows give the same bytes).

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fge/core/error.h"
#include "fge/core/png.h"
#include "report_internal.h"

namespace fge::analysis::detail {
namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(220, 220, 220), kWhite(255, 255, 255);
const cv::Scalar kGraspable(170, 170, 170), kGrasping(180, 110, 30), kMultiple(235, 190, 130), kSuccess(60, 150, 40),
    kSuccessMultiple(150, 215, 140);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45, const cv::Scalar& colour = kInk) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

int text_width(const std::string& s, double scale = 0.45) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width;
}

// A 0-100 % axis with grid lines; returns the y of a value.
struct Axis {
  int top, bottom, left, right;
  int y(double percent) const {
    const double p = std::clamp(percent, 0.0, 100.0);
    return static_cast<int>(std::lround(bottom - (bottom - top) * p / 100.0));
  }
  void draw(cv::Mat& img) const {
    for (int p = 0; p <= 100; p += 20) {
      cv::line(img, {left, y(p)}, {right, y(p)}, kGrid, 1);
      const std::string label = std::to_string(p);
      text(img, label, {left - 8 - text_width(label, 0.4), y(p) + 4}, 0.4);
    }
    cv::line(img, {left, top}, {left, bottom}, kInk, 1);
    cv::line(img, {left, bottom}, {right, bottom}, kInk, 1);
  }
};

void save(const cv::Mat& img, const std::string& path) {
  png::write(path, png::view_of(img));
}

void legend(cv::Mat& img, int x, int y, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  for (const auto& [label, colour] : entries) {
    cv::rectangle(img, {x, y - 10}, {x + 12, y + 2}, colour, cv::FILLED);
    text(img, label, {x + 18, y});
    x += 30 + text_width(label);
  }
}

}  // namespace

void write_bar_chart(const std::vector<TableRow>& rows, const std::string& path) {
  const int group = 96, bar = 24, left = 56, top = 64, plot_h = 300;
  const int width = std::max(560, left + 24 + group * static_cast<int>(rows.size()));
  cv::Mat img(top + plot_h + 96, width, CV_8UC3, kWhite);
  text(img, "Bin-clearing trials (Table I form): rates in %", {left, 24}, 0.55);
  legend(img, left, 48,
         {{"graspable", kGraspable}, {"grasping", kGrasping}, {"+multiple", kMultiple}, {"success", kSuccess},
          {"+multiple", kSuccessMultiple}});
  const Axis axis{top, top + plot_h, left, width - 16};
  axis.draw(img);
  for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
    const TableRow& r = rows[i];
    const int x0 = left + 12 + group * i;
    auto column = [&](int k, double base, double stacked, const cv::Scalar& c0, const cv::Scalar& c1) {
      const int x = x0 + k * (bar + 2);
      if (base > 0) cv::rectangle(img, {x, axis.y(base)}, {x + bar, axis.y(0)}, c0, cv::FILLED);
      if (stacked > 0) cv::rectangle(img, {x, axis.y(base + stacked)}, {x + bar, axis.y(base)}, c1, cv::FILLED);
    };
    column(0, r.graspable_rate.value_or(0), 0, kGraspable, kGraspable);
    column(1, r.grasping_rate, r.multiple_rate, kGrasping, kMultiple);
    if (r.success_rate) column(2, *r.success_rate, *r.success_rate_multiple - *r.success_rate, kSuccess, kSuccessMultiple);
    else text(img, "-", {x0 + 2 * (bar + 2) + 8, axis.y(0) - 4});
    text(img, r.family, {x0, axis.bottom + 18}, 0.4);
    text(img, r.gripper, {x0, axis.bottom + 34}, 0.4);
    if (!r.variant.empty()) text(img, r.variant, {x0, axis.bottom + 50}, 0.35);
  }
  save(img, path);
}

void write_sweep(const TrialRecords& records, const std::vector<TableRow>& rows, const std::string& directory) {
  namespace fs = std::filesystem;
  const std::vector<SweepGroup> groups = sweep_groups(records, rows);
  // Settings in the order of the first group's rows (every group has the same ones).
  std::vector<std::string> settings;
  for (int r : groups.front().rows) settings.push_back(rows[r].variant);
  // Success rate where the graspable rate is known, else the grasping rate.
  auto value = [&](const TableRow& r, bool multiple) {
    if (r.success_rate) return multiple ? *r.success_rate_multiple : *r.success_rate;
    return multiple ? r.grasping_rate + r.multiple_rate : r.grasping_rate;
  };
  std::vector<double> mean(settings.size(), 0), mean_multiple(settings.size(), 0);
  std::string md = "# Sweep: success rate (multiple) against the setting\n\nMade by fge " + records.version + ": `" +
                   records.command + "`\n\nRates in % (success rate where the graspable rate was measured, else the "
                   "grasping rate); every setting ran on the same piles (the same seeds).\n\n| object | gripper |";
  std::string csv = "family,gripper,variant,attempts,success_rate,success_rate_multiple,grasping_rate,multiple_rate\n";
  for (const auto& s : settings) md += " " + s + " |";
  md += "\n|---|---|";
  for (std::size_t s = 0; s < settings.size(); ++s) md += "---:|";
  md += "\n";
  for (const SweepGroup& g : groups) {
    md += "| " + g.family + " | " + g.gripper + " |";
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const TableRow& r = rows.at(g.rows.at(s));
      if (r.variant != settings[s]) throw Error("sweep", "rows of " + g.family + "/" + g.gripper + " are not in setting order");
      md += " " + fixed(value(r, false), 1) + " (" + fixed(value(r, true), 1) + ") |";
      mean[s] += value(r, false) / groups.size();
      mean_multiple[s] += value(r, true) / groups.size();
      for (const std::string& field : {csv_field(r.family), csv_field(r.gripper), csv_field(r.variant),
                                       std::to_string(r.attempts), fixed(value(r, false), 4), fixed(value(r, true), 4),
                                       fixed(r.grasping_rate, 4)})
        csv.append(field).append(",");
      csv.append(fixed(r.multiple_rate, 4)).append("\n");
    }
    md += "\n";
  }
  md += "| mean | |";
  std::size_t best = 0;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    md += " **" + fixed(mean[s], 1) + "** (" + fixed(mean_multiple[s], 1) + ") |";
    if (mean[s] > mean[best]) best = s;
  }
  md += "\n\nBest mean success rate: " + settings[best] + " (" + fixed(mean[best], 2) + " %).\n";
  write_text(fs::path(directory) / "sweep.md", md);
  write_text(fs::path(directory) / "sweep.csv", csv);

  // Chart: one line per (family, gripper), the mean in black.
  const int left = 56, top = 40, plot_h = 300, step = 110;
  const int width = std::max(480, left + 60 + step * static_cast<int>(settings.size() - 1) + 220);
  cv::Mat img(top + plot_h + 70, width, CV_8UC3, kWhite);
  text(img, "Success rate (%) against the setting", {left, 24}, 0.55);
  const Axis axis{top, top + plot_h, left, left + 40 + step * static_cast<int>(settings.size() - 1)};
  axis.draw(img);
  auto x_of = [&](std::size_t s) { return left + 20 + step * static_cast<int>(s); };
  for (std::size_t s = 0; s < settings.size(); ++s) {
    text(img, settings[s], {x_of(s) - text_width(settings[s], 0.35) / 2, axis.bottom + 18}, 0.35);
  }
  const cv::Scalar palette[] = {{180, 110, 30}, {60, 150, 40}, {40, 60, 200}, {160, 60, 160}, {30, 160, 200},
                                {120, 120, 0},  {90, 90, 200}, {0, 120, 120}, {200, 120, 120}, {100, 100, 100}};
  int legend_y = top + 10;
  auto polyline = [&](const std::vector<double>& values, const cv::Scalar& colour, int thickness, const std::string& label) {
    for (std::size_t s = 0; s + 1 < values.size(); ++s)
      cv::line(img, {x_of(s), axis.y(values[s])}, {x_of(s + 1), axis.y(values[s + 1])}, colour, thickness, cv::LINE_AA);
    for (std::size_t s = 0; s < values.size(); ++s) cv::circle(img, {x_of(s), axis.y(values[s])}, 3, colour, cv::FILLED);
    cv::line(img, {axis.right + 20, legend_y - 4}, {axis.right + 40, legend_y - 4}, colour, thickness);
    text(img, label, {axis.right + 46, legend_y}, 0.4);
    legend_y += 18;
  };
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<double> values;
    for (int r : groups[g].rows) values.push_back(value(rows[r], false));
    polyline(values, palette[g % 10], 1, groups[g].family + " / " + groups[g].gripper);
  }
  polyline(mean, kInk, 3, "mean");
  save(img, (fs::path(directory) / "sweep.png").string());
}

}  // namespace fge::analysis::detail
