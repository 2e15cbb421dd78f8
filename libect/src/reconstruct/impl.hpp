#pragma once
// Internal state of Reconstructor and ReconstructionWorkspace (not installed).
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

#include "ect/reconstruct/reconstructor.hpp"

namespace ect::reconstruct {

namespace detail {

using Index = Eigen::Index;
template <class T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// res (rows x cols) += alpha * lhs (rows x depth) * rhs (depth x cols), all
// column-major, on the calling thread only.
//
// Why not `res.noalias() += lhs * rhs`: with OpenMP enabled, Eigen parallelises
// a large GEMM itself over omp_get_max_threads() threads (ignoring our `threads`
// option), and its cache blocking then depends on the thread count, so results
// would change in the last bits with the environment. Calling Eigen's sequential
// GEMM kernel with a blocking space allocated once per worker makes every
// product single-threaded, allocation-free and bitwise reproducible; the column
// blocks are what we distribute over threads. (Eigen 3.4 internal API.)
template <class T>
class GemmPlan {
 public:
  GemmPlan(Index rows, Index max_cols, Index depth)
      : rows_(rows), depth_(depth), blocking_(rows, max_cols, depth, 1, true) {
    blocking_.allocateAll();
  }
  GemmPlan(const GemmPlan&) = delete;
  GemmPlan& operator=(const GemmPlan&) = delete;

  void run(const T* lhs, Index lhs_stride, const T* rhs, Index rhs_stride, T* res, Index res_stride,
           Index cols, T alpha) {
    if (cols <= 0) return;
    Eigen::internal::general_matrix_matrix_product<Index, T, Eigen::ColMajor, false, T, Eigen::ColMajor,
                                                   false, Eigen::ColMajor, 1>::run(rows_, cols, depth_, lhs,
                                                                                   lhs_stride, rhs, rhs_stride,
                                                                                   res, 1, res_stride, alpha,
                                                                                   blocking_, nullptr);
  }
  Index rows() const { return rows_; }
  Index depth() const { return depth_; }

 private:
  Index rows_;
  Index depth_;
  Eigen::internal::gemm_blocking_space<Eigen::ColMajor, T, T, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, 1,
                                       false>
      blocking_;
};

// Operators in the application precision T.
template <class T>
struct Operators {
  Mat<T> linear;  // N x M compiled operator R (linear methods)
  Mat<T> s;       // M x N forward matrix (iterative methods, residuals)
  Mat<T> back;    // N x M back-projection used in the update (S^T or D^-1 S^T)
  Mat<T> start;   // N x M start operator D^-1 S^T (empty: start from zero)
};

// Buffers of one worker thread for blocks of up to `block` frames.
template <class T>
struct ThreadBuffers {
  ThreadBuffers(Index m, Index n, Index block)
      : c(m, block), k(n, block), r(m, block), frame(block), rmin(block), cnorm(block), clamps(block),
        diverged(block), forward(std::make_unique<GemmPlan<T>>(m, block, n)),
        backward(std::make_unique<GemmPlan<T>>(n, block, m)) {}
  Mat<T> c;  // M x block: frames of the block (packed: finite frames first)
  Mat<T> k;  // N x block: current images
  Mat<T> r;  // M x block: residuals S K - Cn
  std::vector<long> frame;     // slot -> frame index
  std::vector<double> rmin;    // smallest residual norm seen
  std::vector<double> cnorm;   // ||Cn|| of the frame
  std::vector<long> clamps;    // truncations in the latest projection
  std::vector<unsigned char> diverged;
  std::unique_ptr<GemmPlan<T>> forward;   // (M x N) * (N x cols)
  std::unique_ptr<GemmPlan<T>> backward;  // (N x M) * (M x cols)
};

// Outcome of one column block, reduced in block order (deterministic).
struct BlockStats {
  long frames = 0;
  long iterations_sum = 0;
  int iterations_min = std::numeric_limits<int>::max();
  int iterations_max = 0;
  long stopped_early = 0;
  double residual_sum = 0.0;
  double residual_max = 0.0;
  double growth_max = 1.0;
  long diverged = 0;
  long clamped = 0;
  long out_of_range = 0;
};

}  // namespace detail

struct ReconstructionWorkspace::Impl {
  Eigen::Index m = 0, n = 0, block = 0;
  std::vector<std::unique_ptr<detail::ThreadBuffers<double>>> buffers64;
  std::vector<std::unique_ptr<detail::ThreadBuffers<float>>> buffers32;
  std::vector<unsigned char> finite;  // per frame of the current call
  std::vector<detail::BlockStats> blocks;
};

struct Reconstructor::Impl {
  ReconstructionOptions options;
  int m = 0;
  int n = 0;
  Eigen::VectorXd sigma;
  double sigma_max = 0.0;
  double condition = 0.0;
  double relaxation = std::numeric_limits<double>::quiet_NaN();
  double relaxation_limit = 0.0;
  double tikhonov_t = std::numeric_limits<double>::quiet_NaN();
  double ilbp_gain_limit = std::numeric_limits<double>::quiet_NaN();
  double ilbp_gain = std::numeric_limits<double>::quiet_NaN();
  double noise_gain = std::numeric_limits<double>::quiet_NaN();
  bool is_linear = false;       // K = R Cn
  bool explicit_iteration = false;
  // Iterative methods: K <- P(K + alpha * back * clip(S K - Cn)).
  double alpha = 0.0;
  double clip = std::numeric_limits<double>::infinity();
  bool project = false;
  double stop_threshold = -1.0;  // absolute ||S K - Cn|| threshold, < 0: fixed iterations
  Eigen::MatrixXd linear64;      // exposed through linear_operator()
  detail::Operators<double> ops64;
  detail::Operators<float> ops32;

  template <class T>
  const detail::Operators<T>& ops() const {
    if constexpr (std::is_same_v<T, float>)
      return ops32;
    else
      return ops64;
  }
};

}  // namespace ect::reconstruct
