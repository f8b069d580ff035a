// A kernel living in a plug-in, seen through the C ABI as a fixlag::RobustKernel.
// Every call goes through a noexcept trampoline: a status code other than OK,
// a non-finite value or an exception (from a plug-in that lets one escape)
// becomes NaN, which the smoother reports as a non-finite factor, and the
// first such failure is remembered for the error message.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/plugins/kernel_abi.h"

namespace fixlag::plugins {

class PluginKernel final : public RobustKernel {
 public:
  /// Takes ownership of `state` (created by descriptor->create).
  PluginKernel(const fixlag_kernel_descriptor_v1* descriptor, void* state, std::string path);
  ~PluginKernel() override;
  PluginKernel(const PluginKernel&) = delete;
  PluginKernel& operator=(const PluginKernel&) = delete;

  double rho(double e) const noexcept override;
  double derivative(double e) const noexcept override;
  double weight(double e) const noexcept override;
  std::string name() const override { return descriptor_->name; }
  /// A plug-in without FIXLAG_KERNEL_FLAG_SYMMETRIC sees the signed residual.
  bool isSigned() const override { return (descriptor_->flags & FIXLAG_KERNEL_FLAG_SYMMETRIC) == 0; }

  /// Empty while every call succeeded; else what the first failure was.
  std::string failure() const;

 private:
  using Function = int (*)(const void*, double, double*);
  double call(Function f, int which, double e) const noexcept;

  const fixlag_kernel_descriptor_v1* descriptor_;
  void* state_;
  std::string path_;
  // 0 none, else 8*function + kind (kind 1: error status, 2: non-finite, 3: threw).
  mutable std::atomic<int> first_failure_{0};
  mutable std::atomic<int> failure_status_{0};
};

}  // namespace fixlag::plugins
