#include "omni/eval/classification.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <map>

namespace omni {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
double ratio(std::int64_t a, std::int64_t b) { return b > 0 ? double(a) / double(b) : kNaN; }
std::string pct(double v) { return std::isnan(v) ? "n/a" : fmt::format("{:.1f} %", 100 * v); }
nlohmann::json num(double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); }
}  // namespace

const char* eval_class_name(int c) {
  static const char* const kNames[kEvalClasses] = {"pedestrian", "agv", "other"};
  return c >= 0 && c < kEvalClasses ? kNames[c] : "?";
}

std::optional<EvalClass> eval_class(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPedestrian: return EvalClass::kPedestrian;
    case ObjectClass::kAgv: return EvalClass::kAgv;
    case ObjectClass::kLargeObstacle:
    case ObjectClass::kSmallObstacle: return EvalClass::kOther;
    case ObjectClass::kStructure: return std::nullopt;
  }
  return std::nullopt;
}

std::int64_t ClassConfusion::total() const {
  std::int64_t n = 0;
  for (const auto& row : counts)
    for (std::int64_t v : row) n += v;
  return n;
}

double ClassConfusion::recall(int c) const {
  std::int64_t gt = 0;
  for (std::int64_t v : counts[c]) gt += v;
  return ratio(counts[c][c], gt);
}

double ClassConfusion::precision(int c) const {
  std::int64_t predicted = 0;
  for (const auto& row : counts) predicted += row[c];
  return ratio(counts[c][c], predicted);
}

double ClassConfusion::accuracy() const {
  std::int64_t correct = 0;
  for (int c = 0; c < kEvalClasses; ++c) correct += counts[c][c];
  return ratio(correct, total());
}

ClassConfusion& ClassConfusion::operator+=(const ClassConfusion& o) {
  for (int g = 0; g < kEvalClasses; ++g)
    for (int p = 0; p < kEvalClasses; ++p) counts[g][p] += o.counts[g][p];
  return *this;
}

void classify_frame(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                    const EvalOptions& o, ClassConfusion& single_frame, ClassConfusion& voted) {
  const FrameSourceResult r = evaluate_frame(preds, gt, o, true);
  for (std::size_t i = 0; i < preds.size(); ++i) {
    if (r.all_outcome[i] != Outcome::kTruePositive) continue;
    const auto g = eval_class(gt[r.match[i]].cls);
    const auto s = eval_class(single_frame_class(preds[i]));
    const auto v = eval_class(preds[i].cls);
    if (!g || !s || !v) continue;  // a structure class: never a prediction
    ++single_frame.counts[int(*g)][int(*s)];
    ++voted.counts[int(*g)][int(*v)];
  }
}

ClassificationReport evaluate_classification(const std::vector<GtFrame>& gt,
                                             const std::vector<ResultFrame>& pred,
                                             const EvalOptions& o) {
  std::map<std::int64_t, const GtFrame*> by_frame;
  for (const GtFrame& f : gt) by_frame[f.frame] = &f;
  ClassificationReport r;
  for (const ResultFrame& p : pred) {
    const auto it = by_frame.find(p.frame);
    if (it == by_frame.end()) continue;
    ++r.frames;
    classify_frame(p.obstacles, it->second->objects, o, r.single_frame, r.voted);
  }
  r.matched = r.voted.total();
  return r;
}

nlohmann::json to_json(const ClassificationReport& r) {
  const auto table = [](const ClassConfusion& c) {
    nlohmann::json classes = nlohmann::json::object(), confusion = nlohmann::json::object();
    for (int g = 0; g < kEvalClasses; ++g) {
      std::int64_t gt = 0, predicted = 0;
      nlohmann::json row = nlohmann::json::object();
      for (int p = 0; p < kEvalClasses; ++p) {
        row[eval_class_name(p)] = c.counts[g][p];
        gt += c.counts[g][p];
        predicted += c.counts[p][g];
      }
      confusion[eval_class_name(g)] = std::move(row);
      classes[eval_class_name(g)] = {{"recall", num(c.recall(g))},
                                     {"precision", num(c.precision(g))},
                                     {"gt", gt},
                                     {"predicted", predicted},
                                     {"correct", c.counts[g][g]}};
    }
    return nlohmann::json{{"classes", std::move(classes)},
                          {"confusion", std::move(confusion)},
                          {"accuracy", num(c.accuracy())}};
  };
  return {{"source", r.source},
          {"frames", r.frames},
          {"matched", r.matched},
          {"single_frame", table(r.single_frame)},
          {"voted", table(r.voted)}};
}

std::string format_classification(const ClassificationReport& r) {
  std::string out = fmt::format(
      "\nClassification (the paper's Table I): the final list's {} true positives, {} frames\n",
      r.matched, r.frames);
  out += fmt::format("{:<11}| {:>27} | {:>27}\n", "", "single frame", "after the vote");
  out += fmt::format("{:<11}| {:>9} {:>9} {:>7} | {:>9} {:>9} {:>7}\n", "CLASS", "RECALL",
                     "PRECISION", "GT", "RECALL", "PRECISION", "GT");
  out += std::string(11, '-') + "+" + std::string(29, '-') + "+" + std::string(29, '-') + "\n";
  for (int c = 0; c < kEvalClasses; ++c) {
    std::int64_t gt = 0;
    for (std::int64_t v : r.voted.counts[c]) gt += v;
    out += fmt::format("{:<11}| {:>9} {:>9} {:>7} | {:>9} {:>9} {:>7}\n", eval_class_name(c),
                       pct(r.single_frame.recall(c)), pct(r.single_frame.precision(c)), gt,
                       pct(r.voted.recall(c)), pct(r.voted.precision(c)), gt);
  }
  out += fmt::format("accuracy   | {:>9} {:>17} | {:>9}\n", pct(r.single_frame.accuracy()), "",
                     pct(r.voted.accuracy()));
  out += "Confusion (rows: GT class, columns: predicted)\n";
  out += fmt::format("{:<11}| {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9}\n", "GT \\ PRED", "ped", "agv",
                     "other", "ped", "agv", "other");
  for (int g = 0; g < kEvalClasses; ++g) {
    const auto& s = r.single_frame.counts[g];
    const auto& v = r.voted.counts[g];
    out += fmt::format("{:<11}| {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9}\n", eval_class_name(g), s[0],
                       s[1], s[2], v[0], v[1], v[2]);
  }
  return out;
}

}  // namespace omni
