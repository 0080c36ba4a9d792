#include "fge/kernels/registry.h"

#include <memory>

#include "factories.h"
#include "fge/core/error.h"

namespace fge::kernels {
namespace {

const std::vector<std::unique_ptr<Kernel>>& registry() {
  static const std::vector<std::unique_ptr<Kernel>> kernels = [] {
    std::vector<std::unique_ptr<Kernel>> k;
    k.push_back(make_naive_kernel());  // the reference: always first
    k.push_back(make_fft_kernel());
    k.push_back(make_bitand_kernel());
    k.push_back(make_integral_kernel());
    k.push_back(make_fast_kernel());
    k.push_back(make_auto_kernel());
    return k;
  }();
  return kernels;
}

}  // namespace

const Kernel& find_kernel(std::string_view name) {
  for (const auto& k : registry())
    if (k->name() == name) return *k;
  std::string known;
  for (const auto& k : registry()) known += (known.empty() ? "" : ", ") + std::string(k->name());
  throw Error("--kernel " + std::string(name), "unknown kernel; known kernels: " + known);
}

std::vector<std::string> kernel_names() {
  std::vector<std::string> names;
  for (const auto& k : registry()) names.emplace_back(k->name());
  return names;
}

std::vector<const Kernel*> all_kernels() {
  std::vector<const Kernel*> out;
  for (const auto& k : registry()) out.push_back(k.get());
  return out;
}

}  // namespace fge::kernels
