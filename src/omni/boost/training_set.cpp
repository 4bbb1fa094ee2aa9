// Quantised training samples (train.hpp, TrainingSet).
#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"

namespace omni {

TrainingSet::TrainingSet(FeatureQuantizer quantizer) : quantizer_(std::move(quantizer)) {
  OMNI_CHECK(quantizer_.num_features() >= 1) << "a fitted quantiser";
}

void TrainingSet::reserve(std::size_t rows) {
  rows_.reserve(rows * std::size_t(num_features()));
  labels_.reserve(rows);
}

void TrainingSet::add_row(const float* x, bool positive) {
  const std::size_t nf = std::size_t(num_features()), i = labels_.size();
  rows_.resize((i + 1) * nf);
  quantizer_.quantize(x, rows_.data() + i * nf);
  labels_.push_back(positive ? 1 : 0);
  if (positive)
    ++num_pos_;
  else
    neg_index_.push_back(i);
}

void TrainingSet::add_rows(const FeatureRows& rows, bool positive, ThreadPool& pool) {
  if (rows.count == 0) return;
  const std::size_t nf = std::size_t(num_features()), first = labels_.size();
  OMNI_CHECK(rows.data && rows.stride >= nf) << "rows of stride " << rows.stride;
  rows_.resize((first + rows.count) * nf);
  pool.parallel_for(
      0, rows.count,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
          quantizer_.quantize(rows.data + i * rows.stride, rows_.data() + (first + i) * nf);
      },
      pool.size() * 4);
  labels_.resize(first + rows.count, positive ? 1 : 0);
  if (positive) {
    num_pos_ += rows.count;
  } else {
    for (std::size_t i = 0; i < rows.count; ++i) neg_index_.push_back(first + i);
  }
}

void TrainingSet::truncate_negatives(std::size_t keep) {
  if (keep >= neg_index_.size()) return;
  const std::size_t nf = std::size_t(num_features());
  std::vector<bool> drop(labels_.size(), false);
  for (std::size_t j = keep; j < neg_index_.size(); ++j) drop[neg_index_[j]] = true;
  std::size_t out = 0;
  neg_index_.clear();
  for (std::size_t i = 0; i < labels_.size(); ++i) {
    if (drop[i]) continue;
    if (out != i) {
      std::copy(rows_.begin() + std::ptrdiff_t(i * nf), rows_.begin() + std::ptrdiff_t((i + 1) * nf),
                rows_.begin() + std::ptrdiff_t(out * nf));
      labels_[out] = labels_[i];
    }
    if (!labels_[out]) neg_index_.push_back(out);
    ++out;
  }
  rows_.resize(out * nf);
  labels_.resize(out);
}

}  // namespace omni
