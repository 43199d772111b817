// Private to solvers/src (SuiteSparse backends only): a scoped cholmod_common and the copy of a
// CscMatrix into a cholmod_sparse. Included by the SPQR and CHOLMOD backends, never by a public
// header.
#pragma once

#include <cholmod.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers::detail {

using Long = SuiteSparse_long;

// Owns a cholmod_common for the duration of one call.
struct CholmodCommon {
  cholmod_common cc;
  CholmodCommon() {
    cholmod_l_start(&cc);
    cc.print = 0;  // SuiteSparse prints nothing; errors come back as status codes
  }
  ~CholmodCommon() { cholmod_l_finish(&cc); }
  CholmodCommon(const CholmodCommon&) = delete;
  CholmodCommon& operator=(const CholmodCommon&) = delete;
};

// An unsymmetric (stype 0) real cholmod_sparse holding a copy of c; throws on out of memory.
inline cholmod_sparse* to_cholmod(const CscMatrix& c, cholmod_common* cc) {
  cholmod_sparse* s = cholmod_l_allocate_sparse(static_cast<size_t>(c.rows), static_cast<size_t>(c.cols),
                                                static_cast<size_t>(std::max<std::int64_t>(c.nnz(), 1)),
                                                1, 1, 0, CHOLMOD_REAL, cc);
  if (!s) throw std::runtime_error("cholmod_l_allocate_sparse failed (out of memory?)");
  auto* p = static_cast<Long*>(s->p);
  auto* i = static_cast<Long*>(s->i);
  auto* x = static_cast<double*>(s->x);
  for (std::size_t k = 0; k < c.col_start.size(); ++k) p[k] = c.col_start[k];
  for (std::size_t k = 0; k < c.value.size(); ++k) {
    i[k] = c.row_index[k];
    x[k] = c.value[k];
  }
  return s;
}

// Supernode amalgamation for cholmod_super_numeric on the normal equations of a contact network.
// CHOLMOD's defaults (nrelax 4/16/48, zrelax 0.8/0.1/0.05) leave ~4,500 supernodes of a few
// columns on the N = 14,200 state, and its numeric factorization pays an OpenMP region per
// supernode; merging up to 12/48/144 columns at 80/30/10% explicit zeros halves their number
// (measured: 21% less time per range). jamkit's own supernodal backend has no such cost per
// supernode and keeps the defaults, which store fewer zeros (docs/benchmarks.md).
inline void relax_supernodes(cholmod_common* cc) {
  cc->nrelax[0] = 12, cc->nrelax[1] = 48, cc->nrelax[2] = 144;
  cc->zrelax[0] = 0.8, cc->zrelax[1] = 0.3, cc->zrelax[2] = 0.1;
}

}  // namespace jamkit::solvers::detail
