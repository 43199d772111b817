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

}  // namespace jamkit::solvers::detail
