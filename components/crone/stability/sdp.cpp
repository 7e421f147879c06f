#include "crone/stability/sdp.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>

#include "common/errors.hpp"

extern "C" {
#include <csdp/declarations.h>
}

namespace crest::crone {
namespace {

std::mutex g_csdp_mutex;

const char* CsdpStatus(int code) {
  switch (code) {
    case 0:
      return "solved";
    case 1:
      return "primal infeasible";
    case 2:
      return "dual infeasible";
    case 3:
      return "partial success (reduced accuracy)";
    case 4:
      return "maximum iterations reached";
    case 5:
      return "stuck at edge of primal feasibility";
    case 6:
      return "stuck at edge of dual infeasibility";
    case 7:
      return "lack of progress";
    case 8:
      return "X, Z or O singular";
    case 9:
      return "NaN or inf detected";
    default:
      return "failure";
  }
}

template <typename T>
T* Allocate(size_t n) {
  void* p = std::calloc(n, sizeof(T));
  if (!p) throw std::bad_alloc();
  return static_cast<T*>(p);
}

// Redirects file descriptor 1 to /dev/null while alive: easy_sdp prints its progress to stdout
// whatever the caller wants (its print level comes from a param.csdp file or defaults to 1).
class SilenceStdout {
 public:
  SilenceStdout() {
    std::fflush(stdout);
    saved_ = ::dup(1);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 1);
    if (null >= 0) ::close(null);
  }
  ~SilenceStdout() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, 1);
      ::close(saved_);
    }
  }
  SilenceStdout(const SilenceStdout&) = delete;
  SilenceStdout& operator=(const SilenceStdout&) = delete;

 private:
  int saved_ = -1;
};

}  // namespace

SdpSolution SolveLmi(const std::vector<LmiBlock>& blocks, const Eigen::VectorXd& objective) {
  const int k = static_cast<int>(objective.size());
  int n = 0;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const auto& block = blocks[b];
    const Eigen::Index size = block.constant.rows();
    if (block.constant.cols() != size ||
        (block.coefficients.size() != 0 && static_cast<int>(block.coefficients.size()) != k)) {
      std::ostringstream msg;
      msg << "LMI block " << b << ": constant is " << block.constant.rows() << "x"
          << block.constant.cols() << " with " << block.coefficients.size() << " coefficients for "
          << k << " variables";
      throw InvalidSpec(msg.str());
    }
    for (const auto& f : block.coefficients) {
      if (f.size() != 0 &&
          (f.rows() != size || f.cols() != size || !f.isApprox(f.transpose(), 1e-12))) {
        std::ostringstream msg;
        msg << "LMI block " << b << ": a coefficient is not a symmetric " << size << "x" << size
            << " matrix";
        throw InvalidSpec(msg.str());
      }
    }
    n += static_cast<int>(size);
  }

  const int nblocks = static_cast<int>(blocks.size());
  struct blockmatrix C;
  C.nblocks = nblocks;
  C.blocks = Allocate<blockrec>(nblocks + 1);
  for (int b = 1; b <= nblocks; ++b) {
    const Eigen::MatrixXd& f0 = blocks[b - 1].constant;
    const int size = static_cast<int>(f0.rows());
    C.blocks[b].blockcategory = MATRIX;
    C.blocks[b].blocksize = size;
    C.blocks[b].data.mat = Allocate<double>(static_cast<size_t>(size) * size);
    for (int i = 1; i <= size; ++i)
      for (int j = 1; j <= size; ++j) C.blocks[b].data.mat[ijtok(i, j, size)] = -f0(i - 1, j - 1);
  }
  double* a = Allocate<double>(k + 1);
  for (int i = 1; i <= k; ++i) a[i] = objective(i - 1);

  struct constraintmatrix* constraints = Allocate<constraintmatrix>(k + 1);
  for (int i = 1; i <= k; ++i) {
    constraints[i].blocks = nullptr;
    // Insert in descending block order so that the list ends up ascending.
    for (int b = nblocks; b >= 1; --b) {
      const auto& coefficients = blocks[b - 1].coefficients;
      if (coefficients.empty() || coefficients[i - 1].size() == 0) continue;
      const Eigen::MatrixXd& f = coefficients[i - 1];
      const int size = static_cast<int>(f.rows());
      std::vector<std::pair<int, int>> entries;
      for (int col = 0; col < size; ++col)
        for (int row = 0; row <= col; ++row)
          if (f(row, col) != 0.0) entries.emplace_back(row, col);
      if (entries.empty()) continue;
      auto* block = Allocate<sparseblock>(1);
      block->blocknum = b;
      block->blocksize = size;
      block->constraintnum = i;
      block->next = nullptr;
      block->nextbyblock = nullptr;
      block->numentries = static_cast<int>(entries.size());
      block->entries = Allocate<double>(entries.size() + 1);
      block->iindices = Allocate<int>(entries.size() + 1);
      block->jindices = Allocate<int>(entries.size() + 1);
      for (size_t e = 0; e < entries.size(); ++e) {
        block->iindices[e + 1] = entries[e].first + 1;
        block->jindices[e + 1] = entries[e].second + 1;
        block->entries[e + 1] = f(entries[e].first, entries[e].second);
      }
      block->next = constraints[i].blocks;
      constraints[i].blocks = block;
    }
  }

  SdpSolution solution;
  struct blockmatrix X, Z;
  double* y = nullptr;
  double pobj = 0.0, dobj = 0.0;
  {
    std::lock_guard<std::mutex> lock(g_csdp_mutex);
    SilenceStdout silence;
    initsoln(n, k, C, a, constraints, &X, &y, &Z);
    solution.csdp_code = easy_sdp(n, k, C, a, constraints, 0.0, &X, &y, &Z, &pobj, &dobj);
  }
  solution.csdp_status = CsdpStatus(solution.csdp_code);
  solution.y.resize(k);
  for (int i = 1; i <= k; ++i) solution.y(i - 1) = y[i];
  // CSDP's primal is a maximisation of tr(C X); its dual value is our minimisation of c'y.
  solution.primal_objective = pobj;
  solution.dual_objective = dobj;
  free_prob(n, k, C, a, constraints, X, y, Z);
  return solution;
}

}  // namespace crest::crone
