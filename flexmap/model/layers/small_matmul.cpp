#include "flexmap/model/layers/small_matmul.h"

#include <Eigen/Core>

#include <ATen/Parallel.h>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_chunks.h"
#include "flexmap/model/tracing.h"

namespace flexmap::model {
namespace {

template <class T> using RowMajor = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Below this many multiply-adds in all, one thread (a parallel region costs a few us).
constexpr int64_t kParallelWork = 1 << 16;

// c[i] = op_a(a[i]) op_b(b[i]) for i in [0, g): a, b, c contiguous row-major stacks, op = transpose
// where flagged (at most one: the forward has none, each gradient one); c[i] is n x m, the stored
// a[i] is n x k (k x n when transposed), b[i] k x m (m x k).
template <class T>
void products(const T* a, const T* b, T* c, int64_t g, int64_t n, int64_t k, int64_t m, bool ta, bool tb) {
  auto run = [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      Eigen::Map<RowMajor<T>> ci(c + i * n * m, n, m);
      const T* ap = a + i * n * k;
      const T* bp = b + i * k * m;
      if (!ta && !tb) {
        ci.noalias() = Eigen::Map<const RowMajor<T>>(ap, n, k) * Eigen::Map<const RowMajor<T>>(bp, k, m);
      } else if (!ta && tb) {
        ci.noalias() = Eigen::Map<const RowMajor<T>>(ap, n, k) * Eigen::Map<const RowMajor<T>>(bp, m, k).transpose();
      } else {
        ci.noalias() = Eigen::Map<const RowMajor<T>>(ap, k, n).transpose() * Eigen::Map<const RowMajor<T>>(bp, k, m);
      }
    }
  };
  const int64_t threads = at::in_parallel_region() ? 1 : at::get_num_threads();
  if (threads <= 1 || g < 2 || g * n * k * m < kParallelWork) {
    run(0, g);
    return;
  }
  threading::parallel_chunks(g, threads, [&](int64_t begin, int64_t end, int64_t) { run(begin, end); });
}

// [G, n, m] from contiguous stacks a (G x [n, k], or [k, n] when ta) and b (G x [k, m], or [m, k]).
torch::Tensor stacked_products(const torch::Tensor& a, const torch::Tensor& b, bool ta, bool tb) {
  TORCH_INTERNAL_ASSERT(!(ta && tb), "small_matmul: at most one operand is transposed");
  const int64_t g = a.size(0);
  const int64_t n = ta ? a.size(2) : a.size(1), k = ta ? a.size(1) : a.size(2);
  const int64_t m = tb ? b.size(1) : b.size(2);
  auto c = torch::empty({g, n, m}, a.options());
  AT_DISPATCH_FLOATING_TYPES(a.scalar_type(), "small_matmul", [&] {
    products<scalar_t>(a.data_ptr<scalar_t>(), b.data_ptr<scalar_t>(), c.data_ptr<scalar_t>(), g, n, k, m, ta, tb);
  });
  return c;
}

struct SmallMatmulFunction : public torch::autograd::Function<SmallMatmulFunction> {
  // a [G, n, k], b [G, k, m], both contiguous -> [G, n, m]
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a, const torch::Tensor& b) {
    ctx->save_for_backward({a, b});
    return stacked_products(a, b, false, false);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& a = saved[0];
    const auto& b = saved[1];
    const auto g = grads[0].contiguous();  // [G, n, m]
    torch::Tensor ga, gb;
    if (ctx->needs_input_grad(0)) ga = stacked_products(g, b, false, true);  // dC b^T: [G, n, k]
    if (ctx->needs_input_grad(1)) gb = stacked_products(a, g, true, false);  // a^T dC: [G, k, m]
    return {ga, gb};
  }
};

}  // namespace

torch::Tensor small_matmul(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.dim() < 3 || a.dim() != b.dim() || a.sizes().slice(0, a.dim() - 2) != b.sizes().slice(0, b.dim() - 2) ||
      a.size(-1) != b.size(-2)) {
    throw runtime_error("small_matmul", "cannot multiply " + c10::str(a.sizes()) + " by " + c10::str(b.sizes()) +
                                            " (equal leading dims, [..., n, k] @ [..., k, m])");
  }
  const int64_t n = a.size(-2), k = a.size(-1), m = b.size(-1);
  const bool eigen = !tracing() && a.is_cpu() && b.is_cpu() && a.scalar_type() == b.scalar_type() &&
                     (a.scalar_type() == torch::kFloat32 || a.scalar_type() == torch::kFloat64) &&
                     n * k * m <= kSmallMatmulMaxWork && a.numel() > 0 && b.numel() > 0;
  if (!eigen) return torch::matmul(a, b);
  std::vector<int64_t> out_size(a.sizes().begin(), a.sizes().end() - 1);
  out_size.push_back(m);
  const auto c = SmallMatmulFunction::apply(a.reshape({-1, n, k}).contiguous(), b.reshape({-1, k, m}).contiguous());
  return c.view(out_size);
}

}  // namespace flexmap::model
