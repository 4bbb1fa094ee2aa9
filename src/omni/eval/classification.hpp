#pragma once
// Classification evaluation (the paper's Table I; docs/evaluation.md, Classification): the final
// list's obstacles are matched to the GT objects with the detection rule (eval/detection.hpp, the
// all-obstacles row); over the true positives, each obstacle's class against its GT object's, in
// three classes (pedestrian, AGV, other = large and small obstacles), for the single-frame class
// (Obstacle::frame_class, else cls) and the final (voted) class: per class recall and precision,
// and the confusion matrix. Detection errors (misses, false positives, ignored predictions) are
// Table II's business and do not enter it.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "omni/eval/detection.hpp"

namespace omni {

enum class EvalClass { kPedestrian = 0, kAgv = 1, kOther = 2 };
inline constexpr int kEvalClasses = 3;
const char* eval_class_name(int c);  // "pedestrian", "agv", "other"
// Pedestrian and AGV as themselves, large and small obstacles as other; nullopt for structure.
std::optional<EvalClass> eval_class(ObjectClass c);

struct ClassConfusion {
  // counts[gt][predicted], over the matched true positives.
  std::array<std::array<std::int64_t, kEvalClasses>, kEvalClasses> counts{};
  std::int64_t total() const;
  // correct / GT of that class; correct / predicted as that class (NaN when the denominator is 0).
  double recall(int c) const;
  double precision(int c) const;
  double accuracy() const;  // correct / total
  ClassConfusion& operator+=(const ClassConfusion& o);
};

struct ClassificationReport {
  std::string source = "fused";
  std::int64_t frames = 0;   // frames in both GT and predictions
  std::int64_t matched = 0;  // true positives classified (= each confusion's total)
  ClassConfusion single_frame, voted;
};

// One frame: the predictions' true positives (evaluate_frame's all row) into both matrices.
void classify_frame(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                    const EvalOptions& o, ClassConfusion& single_frame, ClassConfusion& voted);

// Every frame present in both lists, the final list (`obstacles`).
ClassificationReport evaluate_classification(const std::vector<GtFrame>& gt,
                                             const std::vector<ResultFrame>& pred,
                                             const EvalOptions& o);

nlohmann::json to_json(const ClassificationReport& r);
std::string format_classification(const ClassificationReport& r);

}  // namespace omni
