// A dense matrix or vector whose storage only grows. An Eigen::MatrixXd
// frees and allocates again whenever rows·cols changes; the Bayes tree's
// clique slots and elimination scratch change shape with every clique they
// serve, so they keep their numbers here and are read and written through
// an Eigen::Map. A shape that fits the storage taken so far allocates
// nothing, which is what keeps a warm update free of heap allocation.
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

namespace fixlag::detail {

template <class Dense>
class ReusableDense {
 public:
  using View = Eigen::Map<Dense>;
  using ConstView = Eigen::Map<const Dense>;

  /// The storage as rows × cols, contents unspecified; allocates only when
  /// it needs more numbers than any shape before. May throw bad_alloc.
  View reshape(Eigen::Index rows, Eigen::Index cols) {
    const auto n = static_cast<std::size_t>(rows * cols);
    if (n > storage_.size()) storage_.resize(n);
    rows_ = rows;
    cols_ = cols;
    return view();
  }
  /// As reshape(), for a vector.
  View reshape(Eigen::Index size) { return reshape(size, 1); }

  View view() { return View(storage_.data(), rows_, cols_); }
  ConstView view() const { return ConstView(storage_.data(), rows_, cols_); }
  Eigen::Index rows() const { return rows_; }
  void swap(ReusableDense& other) noexcept {
    storage_.swap(other.storage_);
    std::swap(rows_, other.rows_);
    std::swap(cols_, other.cols_);
  }
  Eigen::Index cols() const { return cols_; }

 private:
  std::vector<double> storage_;
  Eigen::Index rows_ = 0, cols_ = 0;
};

using ReusableMatrix = ReusableDense<Eigen::MatrixXd>;
using ReusableVector = ReusableDense<Eigen::VectorXd>;

}  // namespace fixlag::detail
