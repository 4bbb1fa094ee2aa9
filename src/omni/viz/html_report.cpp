#include "omni/viz/html_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "omni/viz/plot.hpp"

namespace omni {

namespace {

std::string escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string png_uri(const cv::Mat& bgr) {
  std::vector<unsigned char> buf;
  cv::imencode(".png", bgr, buf);
  return "data:image/png;base64," + base64(std::string(buf.begin(), buf.end()));
}

std::string figure(const cv::Mat& plot, const std::string& caption) {
  return fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                     png_uri(plot), escape(caption), escape(caption));
}

// Median and p95 of every stage but "total" and "load", slowest first.
std::string timing_plot(const RunTiming& t) {
  std::vector<std::pair<std::string, StageTiming>> stages;
  for (const auto& [name, s] : t.stages)
    if (name != "total" && name != "load") stages.emplace_back(name, s);
  std::sort(stages.begin(), stages.end(),
            [](const auto& a, const auto& b) { return a.second.median_ms > b.second.median_ms; });
  std::vector<std::string> names;
  PlotSeries median{"median", {}, plot_color(0)}, p95{"p95", {}, plot_color(1)};
  double top = 1;
  for (const auto& [name, s] : stages) {
    names.push_back(name);
    median.values.push_back(s.median_ms);
    p95.values.push_back(s.p95_ms);
    top = std::max(top, s.p95_ms);
  }
  PlotOptions o;
  o.title = "Stage times per frame";
  o.y_label = "ms";
  o.y_max = std::ceil(top * 1.1);
  std::string html = figure(bar_chart(names, {median, p95}, o), "Per-stage time per frame (ms): median and 95th percentile");
  if (const auto total = t.stages.find("total"); total != t.stages.end())
    html += fmt::format("<p>Whole frame: median {:.1f} ms, p95 {:.1f} ms, max {:.1f} ms; {:.1f} frames/s.</p>\n",
                        total->second.median_ms, total->second.p95_ms, total->second.max_ms, t.fps);
  return html;
}

const char* source_label(const std::string& s) {
  if (s == "fused") return "final list";
  if (s == "dem") return "DEM";
  if (s == "window") return "sliding window";
  if (s == "window+classifier") return "sliding window + classifier";
  return "other";
}

std::string recall_plots(const EvalReport& r) {
  std::string html;
  // Pedestrian recall by distance, one line a source.
  std::vector<double> x;
  const auto& bins = r.distance_bins_m;
  for (std::size_t i = 0; i + 1 < bins.size(); ++i) x.push_back(0.5 * (bins[i] + bins[i + 1]));
  std::vector<PlotSeries> lines;
  std::size_t k = 0;
  for (const auto& [name, s] : r.sources) {
    PlotSeries p{source_label(name), {}, plot_color(k++)};
    for (std::size_t i = 0; i < x.size() && i < s.pedestrian.by_distance.size(); ++i)
      p.values.push_back(s.pedestrian.by_distance[i].recall());
    p.values.resize(x.size(), std::numeric_limits<double>::quiet_NaN());
    lines.push_back(std::move(p));
  }
  if (!x.empty()) {
    PlotOptions o;
    o.title = "Pedestrian recall by distance";
    o.x_label = "distance from the vehicle, m";
    o.y_label = "recall";
    html += figure(line_plot(x, lines, o, bins.front(), bins.back()),
                   "Pedestrian recall by distance from the vehicle (bin centres), per source");
  }
  // Recall by GT class, one bar a source.
  std::vector<std::string> classes;
  for (const auto& [name, s] : r.sources)
    for (const auto& [cls, c] : s.all.by_class)
      if (std::find(classes.begin(), classes.end(), cls) == classes.end()) classes.push_back(cls);
  std::vector<PlotSeries> bars;
  k = 0;
  for (const auto& [name, s] : r.sources) {
    PlotSeries b{source_label(name), {}, plot_color(k++)};
    for (const std::string& cls : classes) {
      const auto it = s.all.by_class.find(cls);
      b.values.push_back(it == s.all.by_class.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.recall());
    }
    bars.push_back(std::move(b));
  }
  if (!classes.empty()) {
    PlotOptions o;
    o.title = "Recall by class";
    o.y_label = "recall";
    html += figure(bar_chart(classes, bars, o), "Recall by ground-truth class, per source (all obstacles)");
  }
  return html;
}

}  // namespace

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) | static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_report(const HtmlReportInput& in) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  h += "<title>omnistereo report: " + escape(in.title) + "</title>\n";
  h += R"(<style>
body { font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ccc; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 12px; line-height: 1.3; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.strip { display: flex; flex-wrap: wrap; gap: 8px; }
.strip figure { width: 340px; margin: 0; } .strip img { width: 100%; }
video { max-width: 100%; }
</style></head>
<body data-images="pending">
)";
  h += "<h1>omnistereo report: " + escape(in.title) + "</h1>\n<ul>\n";
  for (const std::string& f : in.facts) h += "<li>" + escape(f) + "</li>\n";
  h += "</ul>\n";

  h += "<h2>Tables</h2>\n";
  if (in.tables.empty())
    h += "<p>No ground truth given (<code>omnistereo report --gt SEQ</code> evaluates the run).</p>\n";
  else
    h += "<pre>" + escape(in.tables) + "</pre>\n";

  h += "<h2>Time per stage</h2>\n";
  h += in.timing ? timing_plot(*in.timing) : std::string("<p>No timing.json in the run.</p>\n");

  if (in.detection) {
    h += "<h2>Recall by distance and by class</h2>\n";
    h += recall_plots(*in.detection);
  }

  h += "<h2>Frames</h2>\n";
  if (in.strip_jpegs.empty()) {
    h += "<p>No overlay pictures in the run (<code>omnistereo run --viz</code> draws them).</p>\n";
  } else {
    h += "<div class=\"strip\">\n";
    for (std::size_t i = 0; i < in.strip_jpegs.size(); ++i) {
      const std::string cap = i < in.strip_captions.size() ? in.strip_captions[i] : "";
      h += fmt::format("<figure><img src=\"data:image/jpeg;base64,{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                       base64(in.strip_jpegs[i]), escape(cap), escape(cap));
    }
    h += "</div>\n";
  }

  h += "<h2>Video</h2>\n";
  if (!in.video_mp4.empty())
    h += "<video controls muted src=\"data:video/mp4;base64," + base64(in.video_mp4) + "\"></video>\n";
  if (!in.video_note.empty()) h += "<p>" + escape(in.video_note) + "</p>\n";

  // Once everything has loaded: did every image decode? A headless browser reads the attribute.
  h += R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, bad = 0;
  for (var i = 0; i < imgs.length; ++i) if (!imgs[i].complete || imgs[i].naturalWidth === 0) ++bad;
  document.body.setAttribute('data-images', (bad ? 'failed ' + bad : 'ok ' + imgs.length) + '/' + imgs.length);
});
</script>
</body></html>
)";
  return h;
}

}  // namespace omni
